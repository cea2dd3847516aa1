// Helpers shared by the converter tests: test data and corpus paths, loading and running an
// MJCF, and the comparison against MuJoCo's own URDF import (the independent reference).
#pragma once

#include <mujoco/mujoco.h>

#include <string>
#include <vector>

#include "base/mujoco/mujoco_handles.h"

namespace armenv::convert::testing {

// relative tolerance of the physics comparison with MuJoCo's own URDF import
inline constexpr double kPhysicsRelTol = 1e-9;
// MuJoCo 2.2 diagonalises a full inertia tensor iteratively and only to about 1e-7 relative
// (measured here on branching_tree.urdf); where its importer must do that (products of
// inertia, rotated geometry inertias), its inertias and mass matrix are compared to this
inline constexpr double kMujocoEigRelTol = 1e-6;
// our own inertias are exact: compared with the closed form R·I·Rᵀ to this
inline constexpr double kExactInertiaRelTol = 1e-12;
// joint axes: both sides are normalised by MuJoCo; allow a few ulps
inline constexpr double kAxisTol = 1e-12;
// passive steps every converted model must run without a warning
inline constexpr int kPassiveSteps = 1000;

// (name) => absolute path of tests/testdata/name
std::string TestData(const std::string& name);

// () => the URDF corpus folder (ARMENV_URDF_CORPUS, or ../shared/urdf_corpus relative to the
// source tree or its parent), or "" when absent
std::string CorpusDir();

// () => whether the comma-decimal locale de_DE.UTF-8 can be used; when the system lacks it,
// it is generated with localedef under the build folder and LOCPATH is set for this process
// (`locpath` gets that folder, or "" for the system's)
bool EnsureCommaLocale(std::string* locpath);

// (MJCF text) => compiled model; also makes data and runs kPassiveSteps passive steps,
// failing the current test (with MuJoCo's warning text) on any warning
ModelPtr LoadAndRun(const std::string& mjcf);

// what the comparison checks
struct CompareOptions {
  bool per_body = true;  // compare each jointed body's mass/inertia (needs the same fusing)
  int poses = 5;         // random poses for mj_fullM
  double inertia_tol = kPhysicsRelTol;      // relative, per-body inertia tensors
  double mass_matrix_tol = kPhysicsRelTol;  // relative to the largest entry, mj_fullM
  // joints whose range is not compared: MuJoCo's importer applies <limit> lower/upper to
  // continuous joints, which URDF says have no position limits
  std::vector<std::string> continuous_with_limits;
};

// (reference model from MuJoCo's URDF import, our model) => gtest failures for every
// difference: moving mass, per-body mass/COM/inertia, ranges, axes, mj_fullM at random poses,
// joints matched by name
void ExpectSamePhysics(const mjModel* reference, const mjModel* ours, const CompareOptions& opt);

}  // namespace armenv::convert::testing
