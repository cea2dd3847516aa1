// URDF (stage 1 output) -> MJCF intermediate representation (stage 2), with every policy a
// named option. This is where URDF's conventions become MuJoCo's: frames, rotated inertias,
// joint limits and dynamics, mimic joints, geometry and meshes, actuators and sensors.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "mjcf/controllers/ros_controllers.h"
#include "mjcf/convert/mjcf_ir.h"
#include "mjcf/convert/urdf_reader.h"

namespace armenv::convert {

enum class ActuatorPolicy { kMotor, kPosition, kNone };

// shapes of the collision geoms: as in the URDF, or every collision cylinder a capsule of the
// same radius and cylindrical half-length (its caps reach one radius past each end)
enum class CollisionShapes { kUrdf, kCapsule };

// the most configurations pruning samples (each a collision check of a few microseconds: at
// most seconds, never hours)
inline constexpr int kMaxPruneSamples = 1000000;

// self-collision pruning (collision_pass.h), run on the finished model
struct PruneOptions {
  bool enabled = false;
  int samples = 10000;  // random configurations within the joint limits, besides qpos0 (at most
                        // kMaxPruneSamples)
  uint64_t seed = 1;    // the sampler's seed: the same seed gives the same excludes
  // also write every kept pair's geom pairs as explicit <contact><pair>s and set MuJoCo's
  // collision="predefined", so MuJoCo tests only those and skips its broadphase (whose fixed
  // cost, ~1.5 us a step on the paper arm, stays even when every pair is excluded). Geoms added
  // to the model later collide with nothing unless paired.
  bool explicit_pairs = false;
};

// a gripper's contacts (docs/env.md "Grasp physics"). A gripper is a slide joint with another slide
// joint mimicking it (urdf2mjcf's reading of a parallel jaw); the collision geoms of the links
// they move are its pads. Their contact parameters and the model's solver options are the
// grasp's (measured by sim_grasp_test on the shipped gripper models):
// - priority 1: a pad's contact with an object takes the pad's parameters (MuJoCo's rule),
//   whatever the object's own;
// - condim 4: the pads resist the cube's turning about their normal (torsional friction), so a
//   cube gripped off its centre of mass does not swing in the jaw;
// - friction 1 (rubber pads on wood or plastic), torsional `torsional` m (a contact patch of
//   about that radius), rolling MuJoCo's 0.0001 m;
// - solref `timeconst` s (0: twice the timestep, the stiffest MuJoCo's refsafe keeps) and a
//   hard solimp, so a pad squeezing with the full grip force sinks well under 1 mm;
// - the elliptic friction cone with `impratio` (frictional constraints that much harder than the
//   normal ones: MuJoCo's remedy for a grasped object's slip) and `noslip_iterations` of
//   MuJoCo's noslip solver after the main one (it removes the soft constraints' residual slip).
// Models without a gripper are written as before.
struct GripOptions {
  bool enabled = true;
  GeomContact pads{4, {1, 0.005, 0.0001}, 0, {0.95, 0.99, 0.001}, 1};
  std::string cone = "elliptic";
  double impratio = 10;
  int noslip_iterations = 0;
};

struct ConvertOptions {
  // fixed joints: false keeps each child link as its own body; true fuses it into its parent
  bool fuse_fixed = false;
  // a moving link with no <inertial>: false is an error naming the link; true computes one
  // from its collision geometry (box, cylinder, sphere) at `geometry_density`
  bool inertia_from_geometry = false;
  double geometry_density = 1000;  // kg/m³
  // lower bounds on every body's mass (kg) and principal moments of inertia (kg·m²), as MuJoCo's
  // compiler offers with boundmass/boundinertia; 0 = off. With both set, a moving link with no
  // <inertial> and no geometry (bullet3's widowx) gets this mass and inertia instead of an error.
  double bound_mass = 0;
  double bound_inertia = 0;
  // drop <visual> geometry (collision geometry is always kept)
  bool discard_visuals = false;
  ActuatorPolicy actuators = ActuatorPolicy::kMotor;
  double position_kp = 100;  // position servo gain, N·m/rad or N/m (ActuatorPolicy::kPosition)
  bool sensors = true;       // jointpos, jointvel per joint; actuatorfrc per actuator
  // `package://` roots; ROS_PACKAGE_PATH is appended when use_ros_package_path
  std::vector<std::string> package_paths;
  bool use_ros_package_path = true;
  // when set, mesh files are written relative to this folder (the output file's); else absolute
  std::string mesh_base_directory;
  SimOptions sim;
  bool floating_base = false;              // a free joint on the root link
  std::string name_prefix;                 // prepended to every MJCF name
  bool exclude_adjacent_contacts = false;  // <exclude> for each parent/child body pair
  // time constant of the mimic joints' equality constraints (MJCF solref, damping ratio 1), s;
  // 0 = twice sim.timestep, the stiffest MuJoCo's refsafe allows, with a harder solimp (0.98,
  // 0.99): a gripper's mimic finger then lags its driven finger by at most 3e-5 m under the full
  // grip force, against 2 mm with MuJoCo's defaults (the shipped gripper models,
  // gripper_mjcf_test); < 0 = MuJoCo's defaults (no solref or solimp written)
  double mimic_timeconst = 0;
  // ros_control gains, recorded as custom numerics `armenv_pid_JOINT` (p i d i_clamp_min
  // i_clamp_max antiwindup) and `armenv_publish_rate`; every controller's joint must be an
  // actuated joint of the URDF
  std::optional<ControllersConfig> controllers;
  std::string model_name;  // empty: the URDF's robot name
  std::string banner;      // XML comment on top, e.g. "generated by urdf2mjcf ..., do not edit"
  CollisionShapes collision_shapes = CollisionShapes::kUrdf;
  PruneOptions prune;
  GripOptions grip;
};

// (parsed URDF, options) => MJCF model. Throws ConvertError naming the file, line and
// element for anything that cannot become a valid MuJoCo model. `warnings` (optional) gets
// one line per lossy but accepted choice (an actuator without an effort limit, ...).
[[nodiscard]] MjcfModel BuildMjcfModel(const ParsedUrdf& urdf, const ConvertOptions& options,
                                       std::vector<std::string>* warnings = nullptr);

}  // namespace armenv::convert
