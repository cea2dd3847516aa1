// What `armenv model table` reports about a spec, as data: per-link mass properties in both
// conventions, comparisons with published reference rows (the paper's Table 5) including why a
// row disagrees with its own shapes, and the worst static gravity torque against effort limits.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "mjcf/model/spec.h"

namespace armenv::model {

// one link's properties, all in its DH frame's axes
struct LinkInertiaRow {
  std::string name;
  MassProperties props;            // mass, com, inertia about the com (URDF convention)
  Eigen::Matrix3d inertia_origin;  // about the DH frame origin (the paper's Table 5 convention)
};

// (spec) => one row per link
std::vector<LinkInertiaRow> LinkInertiaTable(const RobotSpec& spec);

// what a uniform cylinder with a row's mass and density would have to be
struct CylinderFit {
  bool possible = false;         // a cylinder of that density reproduces the row's moments
  double radius = 0;             // from the axial moment ½ m r², m
  double height = 0;             // from the volume m / ρ, m
  double axial = 0;              // the row's axial moment, kg·m²
  double transverse_centre = 0;  // m (3r² + h²) / 12, kg·m²
  double transverse_end = 0;     // the same about an end face, kg·m²
  double printed_transverse = 0;
};

// (mass, density, printed principal moments (3), decimals) => the best cylinder reading of the
// row: the moment that differs from the other two is taken as axial (all three tried if none).
CylinderFit FitUniformCylinder(double mass, double density, const Eigen::Vector3d& printed,
                               int decimals);

// a link's comparison with its reference row
struct ReferenceCheck {
  std::string link;
  ReferenceRow row;
  double mass = 0;            // ours, kg
  Eigen::Vector3d moments;    // ours, principal moments in the row's convention, ascending
  Eigen::Vector3d printed;    // the row's diagonal, ascending
  bool mass_matches = false;  // within half a unit of the last printed decimal
  bool inertia_matches = false;
  std::vector<std::string> findings;  // the row's inconsistencies, in words (empty when none)
};

// (spec) => one check per link that has a reference row
std::vector<ReferenceCheck> CheckReferences(const RobotSpec& spec);

// static gravity load of one joint
struct GravityLoad {
  std::string joint;
  double effort_limit = 0;  // N·m or N
  double worst = 0;         // max |τ_gravity| over the sampled poses
  Eigen::VectorXd worst_q;  // where it was found (n)
};

// (spec, random poses within the joint limits, seed) => per joint the largest static gravity
// torque τ = −Σ_j m_j J_v(c_j)ᵀ g over q = 0 and the sampled poses.
std::vector<GravityLoad> WorstGravityLoads(const RobotSpec& spec, int samples = 4000,
                                           unsigned seed = 1);

// (spec, q (n)) => static gravity torques at q (n)
Eigen::VectorXd GravityTorques(const RobotSpec& spec, const Eigen::VectorXd& q);

}  // namespace armenv::model
