#include "env/render/framing.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace armenv::render {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kMinHalfSize = 1e-3;  // m: a box never collapses below this

Box EmptyBox() {
  Box b;
  b.lo.fill(std::numeric_limits<double>::infinity());
  b.hi.fill(-std::numeric_limits<double>::infinity());
  return b;
}

// (box, centre, radius) => box grown to hold the sphere
void AddSphere(Box* box, const mjtNum* center, double radius) {
  for (int k = 0; k < 3; ++k) {
    box->lo[k] = std::min(box->lo[k], center[k] - radius);
    box->hi[k] = std::max(box->hi[k], center[k] + radius);
  }
}

bool IsEmpty(const Box& b) { return !(b.lo[0] <= b.hi[0]); }

bool Counted(const mjModel* m, int geom, const mjtByte* geom_groups) {
  if (m->geom_type[geom] == mjGEOM_PLANE || m->geom_type[geom] == mjGEOM_HFIELD) return false;
  if (m->geom_rgba[4 * geom + 3] == 0) return false;  // fully transparent: not drawn
  const int group = m->geom_group[geom];
  if (geom_groups && group >= 0 && group < mjNGROUP && !geom_groups[group]) return false;
  return true;
}

Box ModelStatistic(const mjModel* m) {
  Box b = EmptyBox();
  AddSphere(&b, m->stat.center, std::max(m->stat.extent, kMinHalfSize));
  return b;
}

double Norm3(const mjtNum* v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

}  // namespace

Box PoseBounds(const mjModel* m, const mjData* d, const mjtByte* geom_groups) {
  Box box = EmptyBox();
  for (int g = 0; g < m->ngeom; ++g) {
    if (Counted(m, g, geom_groups)) AddSphere(&box, d->geom_xpos + 3 * g, m->geom_rbound[g]);
  }
  return IsEmpty(box) ? ModelStatistic(m) : box;
}

Box ReachBounds(const mjModel* m, const mjData* d, double floor_z) {
  for (int j = 0; j < m->njnt; ++j) {
    if (m->jnt_type[j] == mjJNT_FREE) return PoseBounds(m, d, nullptr);
  }
  // chain length from each body's root (a child of the world) to the body's origin, m (nbody);
  // a limited slide joint adds its travel
  std::vector<double> chain(m->nbody, 0.0);
  std::vector<int> root(m->nbody, 0);
  for (int b = 1; b < m->nbody; ++b) {
    double travel = 0;
    for (int j = m->body_jntadr[b]; j >= 0 && j < m->body_jntadr[b] + m->body_jntnum[b]; ++j) {
      if (m->jnt_type[j] == mjJNT_SLIDE) {
        travel += m->jnt_limited[j]
                      ? std::max(std::fabs(m->jnt_range[2 * j]), std::fabs(m->jnt_range[2 * j + 1]))
                      : 0.0;
      }
    }
    const int parent = m->body_parentid[b];
    root[b] = parent == 0 ? b : root[parent];
    chain[b] = (parent == 0 ? 0.0 : chain[parent] + Norm3(m->body_pos + 3 * b)) + travel;
  }
  // one sphere per geom: around its root's origin (or the geom itself, on the world body)
  Box box = EmptyBox();
  for (int g = 0; g < m->ngeom; ++g) {
    if (!Counted(m, g, nullptr)) continue;
    const int b = m->geom_bodyid[g];
    if (b == 0) {
      AddSphere(&box, d->geom_xpos + 3 * g, m->geom_rbound[g]);
    } else {
      AddSphere(&box, d->xpos + 3 * root[b],
                chain[b] + Norm3(m->geom_pos + 3 * g) + m->geom_rbound[g]);
    }
  }
  if (IsEmpty(box)) return ModelStatistic(m);
  // nothing below the floor is worth framing
  if (box.hi[2] > floor_z) box.lo[2] = std::max(box.lo[2], floor_z);
  return box;
}

FreeView FitBox(const Box& box, double fovy_deg, double aspect, double azimuth_deg,
                double elevation_deg, double margin) {
  // camera axes as mjv_updateCamera builds them from azimuth and elevation
  const double az = azimuth_deg * kPi / 180.0, el = elevation_deg * kPi / 180.0;
  const double forward[3] = {std::cos(el) * std::cos(az), std::cos(el) * std::sin(az),
                             std::sin(el)};
  const double up[3] = {-std::sin(el) * std::cos(az), -std::sin(el) * std::sin(az), std::cos(el)};
  const double right[3] = {forward[1] * up[2] - forward[2] * up[1],
                           forward[2] * up[0] - forward[0] * up[2],
                           forward[0] * up[1] - forward[1] * up[0]};
  const double tan_v = std::tan(0.5 * fovy_deg * kPi / 180.0);
  const double tan_h = tan_v * aspect;

  FreeView view;
  double half[3];
  for (int k = 0; k < 3; ++k) {
    view.lookat[k] = 0.5 * (box.lo[k] + box.hi[k]);
    half[k] = std::max(0.5 * (box.hi[k] - box.lo[k]), kMinHalfSize);
  }
  // every corner c must satisfy |c·right| <= tan_h (D + c·forward), same for up
  double distance = 0;
  for (int corner = 0; corner < 8; ++corner) {
    double c[3];
    for (int k = 0; k < 3; ++k) c[k] = (corner >> k & 1) ? half[k] : -half[k];
    const double x = c[0] * right[0] + c[1] * right[1] + c[2] * right[2];
    const double y = c[0] * up[0] + c[1] * up[1] + c[2] * up[2];
    const double z = c[0] * forward[0] + c[1] * forward[1] + c[2] * forward[2];
    distance = std::max(distance, std::fabs(x) * margin / tan_h - z);
    distance = std::max(distance, std::fabs(y) * margin / tan_v - z);
  }
  view.distance = distance;
  view.azimuth = azimuth_deg;
  view.elevation = elevation_deg;
  return view;
}

}  // namespace armenv::render
