#include "base/mujoco/collision_prefilter.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <mutex>

namespace armenv {

namespace {

// rounding allowance of the separation test, relative to the sizes and distance involved: the
// test must never call a touching pair separated because of the last bits of a product
constexpr double kRelativeSlack = 1e-9;

// MuJoCo's own table, as it was before the prefilter first touched it (geom type x geom type)
mjfCollision g_original[mjNGEOMTYPES][mjNGEOMTYPES];
// MuJoCo 2.2's general convex collider (mjc_Convex), read from the cylinder-cylinder entry
mjfCollision g_convex = nullptr;
std::once_flag g_saved;
std::mutex g_mutex;
std::atomic<bool> g_on{false};

bool IsPrimitive(int type) {
  return type == mjGEOM_SPHERE || type == mjGEOM_CAPSULE || type == mjGEOM_ELLIPSOID ||
         type == mjGEOM_CYLINDER || type == mjGEOM_BOX;
}

// (model, geom) => half extents of the geom's box in its own frame (3); false for other types
bool HalfExtents(const mjModel* m, int g, double h[3]) {
  const mjtNum* s = m->geom_size + 3 * g;
  switch (m->geom_type[g]) {
    case mjGEOM_SPHERE:
      h[0] = h[1] = h[2] = s[0];
      return true;
    case mjGEOM_CAPSULE:
      h[0] = h[1] = s[0];
      h[2] = s[1] + s[0];
      return true;
    case mjGEOM_CYLINDER:
      h[0] = h[1] = s[0];
      h[2] = s[1];
      return true;
    case mjGEOM_ELLIPSOID:
    case mjGEOM_BOX:
      h[0] = s[0];
      h[1] = s[1];
      h[2] = s[2];
      return true;
    default:
      return false;
  }
}

// the wrapped entry: MuJoCo's convex collider, entered only when the boxes may overlap
int PrefilteredConvex(const mjModel* m, const mjData* d, mjContact* con, int g1, int g2,
                      mjtNum margin) {
  if (GeomBoxesSeparated(m, d, g1, g2, margin)) return 0;
  return g_convex(m, d, con, g1, g2, margin);
}

}  // namespace

bool GeomBoxesSeparated(const mjModel* m, const mjData* d, int g1, int g2, mjtNum margin) {
  double a[3], b[3];
  if (!HalfExtents(m, g1, a) || !HalfExtents(m, g2, b)) return false;
  // axes of each box are the columns of its geom_xmat (row-major 3x3)
  const mjtNum* A = d->geom_xmat + 9 * g1;
  const mjtNum* B = d->geom_xmat + 9 * g2;
  const mjtNum* pa = d->geom_xpos + 3 * g1;
  const mjtNum* pb = d->geom_xpos + 3 * g2;
  const double t[3] = {pb[0] - pa[0], pb[1] - pa[1], pb[2] - pa[2]};
  // r[i][j] = A axis i . B axis j; ta = t in A's frame
  double r[3][3], abs_r[3][3], ta[3];
  for (int i = 0; i < 3; ++i) {
    ta[i] = t[0] * A[i] + t[1] * A[3 + i] + t[2] * A[6 + i];
    for (int j = 0; j < 3; ++j) {
      r[i][j] = A[i] * B[j] + A[3 + i] * B[3 + j] + A[6 + i] * B[6 + j];
      abs_r[i][j] = std::fabs(r[i][j]);
    }
  }
  // allowed gap: the margin of both geoms (however the narrow phase shares it), and rounding
  const double scale =
      std::fabs(t[0]) + std::fabs(t[1]) + std::fabs(t[2]) + a[0] + a[1] + a[2] + b[0] + b[1] + b[2];
  const double slack = std::max(0.0, 2 * margin) + kRelativeSlack * scale;
  // A's face normals
  for (int i = 0; i < 3; ++i) {
    const double rb = b[0] * abs_r[i][0] + b[1] * abs_r[i][1] + b[2] * abs_r[i][2];
    if (std::fabs(ta[i]) > a[i] + rb + slack) return true;
  }
  // B's face normals
  for (int j = 0; j < 3; ++j) {
    const double ra = a[0] * abs_r[0][j] + a[1] * abs_r[1][j] + a[2] * abs_r[2][j];
    const double tb = ta[0] * r[0][j] + ta[1] * r[1][j] + ta[2] * r[2][j];
    if (std::fabs(tb) > ra + b[j] + slack) return true;
  }
  // NaN positions or sizes fail every comparison above: never separated
  return false;
}

void SetCollisionPrefilter(bool on) {
  std::lock_guard<std::mutex> lock(g_mutex);
  std::call_once(g_saved, [] {
    std::copy(&mjCOLLISIONFUNC[0][0], &mjCOLLISIONFUNC[0][0] + mjNGEOMTYPES * mjNGEOMTYPES,
              &g_original[0][0]);
    g_convex = g_original[mjGEOM_CYLINDER][mjGEOM_CYLINDER];
  });
  for (int t1 = 0; t1 < mjNGEOMTYPES; ++t1) {
    for (int t2 = t1; t2 < mjNGEOMTYPES; ++t2) {
      const bool wrap = on && g_convex != nullptr && IsPrimitive(t1) && IsPrimitive(t2) &&
                        g_original[t1][t2] == g_convex;
      mjCOLLISIONFUNC[t1][t2] = wrap ? PrefilteredConvex : g_original[t1][t2];
    }
  }
  g_on = on;
}

bool CollisionPrefilterOn() { return g_on; }

}  // namespace armenv
