// The compiled physics of an arm model: the mjModel (its timestep set to the env's), the
// actuated joints resolved once, the end-effector site, the substeps per env step and the
// reach radius. Constant once built; the part of ArmModel that Tasks and Controllers read.
#pragma once

#include <mujoco/mujoco.h>

#include <string>
#include <vector>

#include "base/mujoco/mujoco_handles.h"
#include "env/sim/pid.h"

namespace armenv::sim {

// one actuated joint, resolved once
struct ActuatedJoint {
  std::string name;          // joint (and actuator) name
  int joint_id = -1;         // mjModel joint id
  int actuator_id = -1;      // mjModel actuator id (== index in the action vector)
  int qpos_adr = -1;         // index into qpos
  int dof_adr = -1;          // index into qvel
  bool slide = false;        // slide (prismatic) joint; otherwise hinge
  bool limited = false;      // joint has a range
  double range[2] = {0, 0};  // joint range, rad or m (when limited)
  // effort limits of the actuator's ctrl, N·m or N: ctrlrange when ctrllimited, intersected
  // with forcerange / gear when forcelimited; +-inf when unlimited
  double effort_low = 0;
  double effort_high = 0;
};

// (joint, current position, target) => the position PID's error under effort_controllers'
// rules: target - position for slides, the shortest angle for unlimited hinges, the shortest
// angle that stays inside the range for limited ones (inline: Env::Step calls it per substep)
inline double JointError(const ActuatedJoint& j, double position, double target) {
  if (j.slide) return target - position;
  if (!j.limited) return ShortestAngularDistance(position, target);
  double error = 0;
  (void)ShortestAngularDistanceWithLargeLimits(position, target, j.range[0], j.range[1], &error);
  return error;
}

// one scene object (scene.h): a body on a free joint, resolved once
struct SceneBody {
  std::string name;   // the scene's name; the MJCF's body, joint and geom are object_NAME
  int body_id = -1;   // mjModel body id
  int joint_id = -1;  // its free joint
  int geom_id = -1;   // its geom
  int qpos_adr = -1;  // 7 values: position (3, m, world), orientation quaternion (4, w x y z)
  int dof_adr = -1;   // 6 values: linear velocity (3, m/s, world), angular velocity (3, rad/s,
                      // the body's frame: MuJoCo's free-joint convention)
  double radius = 0;  // a sphere about its centre that holds it, m
  // its initial pose region (SceneObject's): position in [low, high] (m, world), yaw in
  // [yaw[0], yaw[1]] (rad); the region's line in the config (0: set in code)
  double region_low[3] = {0, 0, 0}, region_high[3] = {0, 0, 0}, yaw[2] = {0, 0};
  int region_line = 0;
};

struct ArmPhysics {
  ModelPtr model;                     // compiled MJCF, opt.timestep = EnvConfig::timestep
  int substeps = 1;                   // physics substeps per env step (control_period / timestep)
  int site_id = -1;                   // end-effector site
  std::vector<ActuatedJoint> joints;  // actuated joints in actuator order (nu)
  // radius around the world origin that bounds every site position, m
  double reach_radius = 0;
  // whether every actuated joint has finite effort limits (normalized_torque is possible)
  bool effort_limited = false;
  // the gripper's driven finger, an index into `joints` (-1: no gripper): the actuated, limited
  // slide that another, unactuated joint follows by a joint equality (a URDF <mimic> through
  // urdf2mjcf). The Cartesian modes' IK leaves it out and their last value drives it (-1 closed,
  // its range's low end, .. 1 open, the high end); the joint modes treat it as any joint.
  int gripper = -1;

  // the actuated joints that are the arm's (nu, less the gripper's finger)
  int arm_joints() const { return nu() - (gripper >= 0 ? 1 : 0); }

  // the scene's objects in the config's order (empty without a scene)
  std::vector<SceneBody> objects;
  // the config the scene came from, for messages ("config" when set in code)
  std::string scene_source = "config";
  // (ngeom) whether each geom is the scene's (table, obstacles, objects), 0 or 1; empty
  // without a scene
  std::vector<char> scene_geom;

  const mjModel* mj() const { return model.get(); }
  int nu() const { return model->nu; }
};

}  // namespace armenv::sim
