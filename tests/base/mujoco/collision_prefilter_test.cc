// The collision prefilter (base/mujoco/collision_prefilter.h): it never skips a pair MuJoCo's
// own collider finds in contact, it wraps only the general convex entries and restores them
// exactly, and with it on the paper arm's trajectories and contacts are MuJoCo's to the bit.
#include "base/mujoco/collision_prefilter.h"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "base/mujoco/mujoco_handles.h"

namespace armenv {
namespace {

namespace fs = std::filesystem;

// random configurations of the shapes model, and env-length trajectories of the arm
constexpr int kShapeSamples = 4000;
constexpr int kArmSteps = 6000;
constexpr int kArmHoldSteps = 150;  // physics steps each random torque is held
// contact margins tried on the shapes (0: MuJoCo's default)
constexpr double kMargins[] = {0.0, 0.02};

// one free body per primitive type with a collision function, sized like arm links
std::string ShapesModel(double margin) {
  std::ostringstream x;
  x << "<mujoco><option gravity=\"0 0 0\"/><size nconmax=\"500\"/><default><geom margin=\""
    << margin << "\"/></default><worldbody>";
  const char* geoms[] = {
      "type=\"sphere\" size=\"0.12\"",           "type=\"capsule\" size=\"0.1 0.3\"",
      "type=\"ellipsoid\" size=\"0.1 0.2 0.3\"", "type=\"cylinder\" size=\"0.15 0.4\"",
      "type=\"cylinder\" size=\"0.2 0.1\"",      "type=\"box\" size=\"0.5 0.5 0.5\"",
      "type=\"box\" size=\"0.05 0.3 0.1\""};
  int k = 0;
  for (const char* g : geoms) {
    x << "<body><freejoint/><geom name=\"g" << k++ << "\" " << g << "/></body>";
  }
  x << "</worldbody></mujoco>";
  return x.str();
}

std::string ReadFile(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// restores the prefilter's state at the end of a test
struct PrefilterRestore {
  bool was = CollisionPrefilterOn();
  ~PrefilterRestore() { SetCollisionPrefilter(was); }
};

TEST(CollisionPrefilter, InitMujocoTurnsItOn) {
  InitMujoco();
  EXPECT_TRUE(CollisionPrefilterOn());
}

TEST(CollisionPrefilter, WrapsOnlyTheConvexEntriesAndRestoresThemExactly) {
  InitMujoco();
  PrefilterRestore restore;
  SetCollisionPrefilter(false);
  mjfCollision original[mjNGEOMTYPES][mjNGEOMTYPES];
  std::memcpy(original, mjCOLLISIONFUNC, sizeof(original));
  const mjfCollision convex = original[mjGEOM_CYLINDER][mjGEOM_CYLINDER];
  ASSERT_NE(convex, nullptr);
  SetCollisionPrefilter(true);
  int wrapped = 0;
  for (int t1 = 0; t1 < mjNGEOMTYPES; ++t1) {
    for (int t2 = t1; t2 < mjNGEOMTYPES; ++t2) {
      const bool primitive = t1 >= mjGEOM_SPHERE && t2 <= mjGEOM_BOX;
      if (primitive && original[t1][t2] == convex) {
        EXPECT_NE(mjCOLLISIONFUNC[t1][t2], original[t1][t2]) << t1 << "-" << t2;
        ++wrapped;
      } else {
        // closed forms (box-box, capsule-capsule, ...), planes, height fields, meshes
        EXPECT_EQ(mjCOLLISIONFUNC[t1][t2], original[t1][t2]) << t1 << "-" << t2;
      }
    }
  }
  // cylinder-cylinder and cylinder-box at least
  EXPECT_GE(wrapped, 2);
  EXPECT_NE(mjCOLLISIONFUNC[mjGEOM_CYLINDER][mjGEOM_BOX], original[mjGEOM_CYLINDER][mjGEOM_BOX]);
  SetCollisionPrefilter(false);
  EXPECT_EQ(std::memcmp(original, mjCOLLISIONFUNC, sizeof(original)), 0);
}

TEST(CollisionPrefilter, SeparatedBoxesNeverHideAContact) {
  InitMujoco();
  PrefilterRestore restore;
  SetCollisionPrefilter(false);  // mjCOLLISIONFUNC holds MuJoCo's own colliders
  for (double margin : kMargins) {
    ModelPtr m = LoadModelString(ShapesModel(margin));
    DataPtr d = MakeData(m.get());
    std::mt19937_64 rng(20261218);
    std::uniform_real_distribution<double> pos(-0.7, 0.7), unit(-1, 1);
    long calls = 0, contacts = 0, separated = 0;
    mjContact con[mjMAXCONPAIR];
    for (int s = 0; s < kShapeSamples; ++s) {
      // every body somewhere in a 1.4 m cube, oriented at random
      for (int b = 0; b < m->njnt; ++b) {
        mjtNum* q = d->qpos + m->jnt_qposadr[b];
        for (int i = 0; i < 3; ++i) q[i] = pos(rng);
        for (int i = 3; i < 7; ++i) q[i] = unit(rng);
        mju_normalize4(q + 3);
      }
      mj_kinematics(m.get(), d.get());
      for (int g1 = 0; g1 < m->ngeom; ++g1) {
        for (int g2 = g1 + 1; g2 < m->ngeom; ++g2) {
          // MuJoCo orders a pair by type before it looks up the collider
          int a = g1, b = g2;
          if (m->geom_type[a] > m->geom_type[b]) std::swap(a, b);
          const mjfCollision f = mjCOLLISIONFUNC[m->geom_type[a]][m->geom_type[b]];
          if (!f) continue;
          const int n = f(m.get(), d.get(), con, a, b, margin);
          const bool apart = GeomBoxesSeparated(m.get(), d.get(), a, b, margin);
          ++calls;
          contacts += n > 0;
          separated += apart;
          EXPECT_FALSE(apart && n > 0)
              << "sample " << s << ", margin " << margin << ": geoms " << a << " and " << b
              << " are in contact (dist " << con[0].dist << ") but their boxes were called apart";
        }
      }
    }
    // the property has teeth only if both outcomes occur often
    EXPECT_GT(contacts, calls / 20) << "margin " << margin;
    EXPECT_GT(separated, calls / 5) << "margin " << margin;
  }
}

// (model, data, prefilter on?) => qpos and qvel after every step of the same random-torque run,
// and the contacts found along it
std::vector<double> ArmRun(const mjModel* m, bool prefilter, long* contacts, long* skipped) {
  SetCollisionPrefilter(prefilter);
  DataPtr d = MakeData(m);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> unit(0, 1);
  std::vector<double> out;
  *contacts = 0;
  *skipped = 0;
  for (int s = 0; s < kArmSteps; ++s) {
    if (s % kArmHoldSteps == 0) {
      for (int k = 0; k < m->nu; ++k) {
        const double lo = m->actuator_ctrlrange[2 * k], hi = m->actuator_ctrlrange[2 * k + 1];
        d->ctrl[k] = lo + (hi - lo) * unit(rng);
      }
    }
    mj_step(m, d.get());
    *contacts += d->ncon;
    // pairs of collision geoms whose bounding spheres overlap (MuJoCo's own filter passes them)
    // and whose boxes are apart: the calls the prefilter skips
    for (int g1 = 0; g1 < m->ngeom; ++g1) {
      for (int g2 = g1 + 1; g2 < m->ngeom; ++g2) {
        if (!m->geom_contype[g1] || !m->geom_contype[g2]) continue;
        if (m->geom_bodyid[g1] == m->geom_bodyid[g2]) continue;
        const double r = m->geom_rbound[g1] + m->geom_rbound[g2];
        double dist2 = 0;
        for (int i = 0; i < 3; ++i) {
          const double x = d->geom_xpos[3 * g1 + i] - d->geom_xpos[3 * g2 + i];
          dist2 += x * x;
        }
        *skipped += dist2 <= r * r && GeomBoxesSeparated(m, d.get(), g1, g2, 0);
      }
    }
    out.insert(out.end(), d->qpos, d->qpos + m->nq);
    out.insert(out.end(), d->qvel, d->qvel + m->nv);
  }
  return out;
}

// the paper arm as committed (pruned, explicit pairs) and without its <contact> section
// (MuJoCo's dynamic pipeline over every body pair)
class ArmTrajectory : public ::testing::TestWithParam<bool> {};

TEST_P(ArmTrajectory, IsTheSameToTheBitWithAndWithoutThePrefilter) {
  InitMujoco();
  PrefilterRestore restore;
  std::string xml = ReadFile(fs::path(ARMENV_SOURCE_DIR) / "mjcf" / "models" / "paper_arm5.xml");
  ASSERT_NE(xml.find("<contact>"), std::string::npos);
  if (!GetParam()) {
    xml.erase(xml.find("<contact>"), xml.find("</contact>") + 10 - xml.find("<contact>"));
    xml.erase(xml.find(" collision=\"predefined\""), 23);
  }
  ModelPtr m = LoadModelString(xml);
  ASSERT_EQ(m->npair > 0, GetParam());
  long contacts_on = 0, contacts_off = 0, skipped = 0, skipped_off = 0;
  const std::vector<double> on = ArmRun(m.get(), true, &contacts_on, &skipped);
  const std::vector<double> off = ArmRun(m.get(), false, &contacts_off, &skipped_off);
  ASSERT_EQ(on.size(), off.size());
  EXPECT_EQ(std::memcmp(on.data(), off.data(), on.size() * sizeof(double)), 0);
  EXPECT_EQ(contacts_on, contacts_off);
  // the run touches, and passes by: both branches of the prefilter were taken
  EXPECT_GT(contacts_on, 0);
  EXPECT_GT(skipped, kArmSteps / 10);
}

INSTANTIATE_TEST_SUITE_P(CollisionPrefilter, ArmTrajectory, ::testing::Bool());

}  // namespace
}  // namespace armenv
