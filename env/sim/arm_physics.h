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

  const mjModel* mj() const { return model.get(); }
  int nu() const { return model->nu; }
};

}  // namespace armenv::sim
