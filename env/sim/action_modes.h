// The first stage of a step's action chain: the action mode, which maps the wire action onto a
// command for the controller (docs/action_modes.md):
//
//   action (the mode's length) --mode--> command --controller--> effort --actuator--> ctrl
//
// The command is one of three kinds: joint targets for the position PID (position,
// normalized_position and the IK modes), joint efforts passed through (torque,
// normalized_torque), or a tool goal for the operational-space controller (osc_pos, osc_pose).
// Every mode is one ActionModeDef in the registry (action_modes.cc: one file section and one
// registration line each) that declares its name, wire id, length, bounds, units, what it needs
// of the model and how it makes its command; Env::Step has no per-mode branches.
//
// The Cartesian modes work on the tool site (EnvConfig::site). The delta modes' goal is the
// tool's measured pose at the start of the step plus the move (Fetch's, robosuite's and
// ManiSkill's convention: the same action from the same observation asks for the same goal,
// and a zero action holds the tool where it is). Each step:
//   ee_delta_pos  (3)  goal = tool + ee_step * a (m, world axes);
//   ee_pos        (3)  goal = the point of the workspace box that a maps onto (-1 -> low,
//                      1 -> high); values outside [-1, 1] are refused whatever the policy;
//   ee_delta_cyl  (3)  about the base's vertical axis, from the tool: radius + ee_step * a0,
//                      azimuth + ee_rot_step * a1 (a turn, the same angle at any radius: the
//                      form ppo_reach.py's client-side policy learned in; an arc length made
//                      both learners fail), height + ee_step * a2;
//   ee_delta_pose (6)  position as ee_delta_pos, orientation the tool's turned by the
//                      world-frame axis-angle ee_rot_step * a[3:6] (needs >= 6 actuated joints);
//   osc_pos / osc_pose: the same goals as ee_delta_pos / ee_delta_pose, reached by torques.
// With cartesian.hold_orientation the three position modes also hold the tool's orientation
// as it was at the first Cartesian step after a reset (or a joint-mode step): their IK solves
// for the position and that orientation (6 rows, as ee_delta_pose with a zero turn; on an arm
// of 5 joints the least squares leave out what the joints cannot turn), so a gripper that
// starts pointing down stays so (Fetch's and panda-gym's fixed gripper orientation).
// Every goal stays inside the workspace box; each IK step moves the joint targets toward it by
// at most max_lead m (max_rot_lead rad) of tool motion. The IK modes run one damped
// least-squares step
// on MuJoCo's site Jacobian at the current state (mj_jacSite over the actuated joints' dofs):
//   dq = J^T (J J^T + damping^2 I)^-1 e,  e = goal - tool (and the rotation error),
// with joint limits held: a joint whose target would leave its range is put at the limit and
// the rest of the move is solved again by the others. The IK runs on the commanded joint
// targets (the tool pose and Jacobian at them, in scratch data), not the measured joints: the
// targets move by dq each step and go to the position PID, so a tracking lag or a sag under
// load does not pull the target along (resolved-rate IK on the command, as a mocap target). With
// damping > 0 the system is positive definite, so every result is finite, at singular poses too.
// The OSC modes compute, at every substep (controller.h),
//   tau = J^T Lambda (kp e - kd J qdot) + qfrc_bias + N^T (null_kp (q0 - q) - null_kd qdot),
//   Lambda = (J M^-1 J^T + damping^2 I)^-1,  N = I - J^T Lambda J M^-1,
// with MuJoCo's mass matrix; q0 is the episode's initial posture.
// Nothing here allocates after ModeState::Resize.
#pragma once

#include <mujoco/mujoco.h>

#include <string>
#include <vector>

#include "base/mujoco/mujoco_handles.h"
#include "base/vocab/action_mode.h"
#include "env/sim/arm_physics.h"
#include "env/sim/env_config.h"

namespace armenv::sim {

// action layout for one mode: `size` values with bounds
struct ActionSpec {
  ActionMode mode = ActionMode::kTorque;
  int size = 0;
  // (size) what each value is: joint names for the joint modes, "x", "y", "z", "rx", ... for the
  // Cartesian ones
  std::vector<std::string> names;
  // (size) torque: the effort limits (+-inf when unlimited); position: the joint range, for an
  // unlimited hinge [-pi, pi] (every angle has an equivalent target there: its PID error is the
  // shortest angle), for an unlimited slide +-reach_radius; normalized and Cartesian modes:
  // [-1, 1]. Values outside are clipped (action_clipped) or rejected, as the mode's policy says.
  std::vector<double> low;
  std::vector<double> high;  // (size)
  std::string unit;          // what a value means, e.g. "rad|m", "1 = ee_step m"
};

// what a mode's command is
enum class CommandKind : int8_t {
  kJointTarget,  // (nu) position PID targets, rad or m
  kJointEffort,  // (nu) efforts, N·m or N, before the effort clamp
  kToolGoal,     // the tool goal in ModeState, for the operational-space controller
};

// the Cartesian modes' constants, resolved once from EnvConfig::cartesian and the physics
// (ResolveCartesian: ee_step defaults to 1.25/s x the reach radius x the control period)
struct CartesianConstants {
  double ee_step = 0;                    // m per control step at |a| = 1
  double ee_rot_step = 0;                // rad per control step at |a| = 1
  double ik_damping = 0;                 // m (or rad): the damped least squares' lambda
  double ik_posture = 0;                 // fraction per step toward the range middles
  double max_lead = 0;                   // m, how far the goal may be from the tool
  double max_rot_lead = 0;               // rad
  double workspace_low[3] = {0, 0, 0};   // m, world frame: ee_pos's box, and the goal's
  double workspace_high[3] = {0, 0, 0};  // m
  double base[2] = {0, 0};               // m, x and y of the base's vertical axis (ee_delta_cyl)
  // operational-space gains (EnvConfig::cartesian.osc)
  double osc_kp = 0, osc_kd = 0, osc_kp_rot = 0, osc_kd_rot = 0, null_kp = 0, null_kd = 0;
  // ee_delta_pos, ee_pos and ee_delta_cyl hold the tool's orientation at the episode's start
  bool hold_orientation = false;
};

// (config, physics) => the constants; throws std::invalid_argument naming the config key for
// a non-positive step, a negative damping or an empty workspace box
CartesianConstants ResolveCartesian(const CartesianConfig& config, const EnvConfig& env,
                                    const ArmPhysics& physics);

// a mode's per-env data: the tool goal and the solver's scratch (sized once)
struct ModeState {
  double goal_pos[3] = {0, 0, 0};      // m, world frame
  double goal_quat[4] = {1, 0, 0, 0};  // world frame
  // the IK modes' joint targets (nu): each step moves them by one damped least-squares step
  // toward the goal from where they are (not from the measured joints, so a PID's lag or sag
  // does not move the target), the tool's pose at the targets computed in `ik`
  std::vector<double> q_target;
  bool target_valid = false;       // false: the next IK step starts from the measured joints
  DataPtr ik;                      // scratch data for the kinematics at q_target
  std::vector<double> jacp, jacr;  // (3 x nv) each
  std::vector<double> jac;         // (6 x nu) the actuated columns, row-major
  std::vector<double> dq;          // (nu)
  std::vector<double> scratch;     // (max(nv, 6) x 8) for the OSC
  std::vector<double> minv_jt;     // (nv x 6) M^-1 J^T
  std::vector<uint8_t> free;       // (nu) joints still free to move in the IK
  void Resize(const mjModel* m, int nu);
};

// what a mode's Command reads
struct ModeInputs {
  const ArmPhysics* physics = nullptr;
  const ActionSpec* position = nullptr;  // the position mode's bounds (the targets' range)
  const ActionSpec* torque = nullptr;    // the torque mode's bounds
  const CartesianConstants* cartesian = nullptr;
  const mjModel* m = nullptr;
  const mjData* d = nullptr;  // the state at the start of the step (kinematics current when
                              // the mode needs_jacobian)
};

class ActionModeDef {
 public:
  virtual ~ActionModeDef() = default;
  virtual ActionMode id() const = 0;
  const char* name() const { return ActionModeName(id()); }
  virtual CommandKind command() const = 0;
  // (physics, whether the model has PID gains) => "" when the mode can run on this model, else
  // why not (the error a step in this mode gets, naming the mode and what is missing)
  virtual std::string Unavailable(const ArmPhysics& physics, bool has_gains) const = 0;
  // (physics) => the mode's action spec (length, names, bounds, unit)
  virtual ActionSpec Declare(const ArmPhysics& physics) const = 0;
  // (config) => whether a value outside the bounds is refused (true) or clipped (false)
  virtual bool Rejects(const EnvConfig& config) const = 0;
  // the name of the policy that decides Rejects, for error messages
  virtual const char* policy_name() const = 0;
  // whether Command reads the tool's pose and Jacobian (the env refreshes kinematics first)
  virtual bool needs_jacobian() const { return false; }
  // (inputs, action (size, within the bounds), state, command (nu)) => the command of this
  // step: joint targets or efforts in `command`, or the tool goal in `state`
  virtual void Command(const ModeInputs& in, const double* action, ModeState* state,
                       double* command) const = 0;
};

// () => every mode, in the spec's order (torque, position, normalized_torque,
// normalized_position, then the Cartesian ones)
const std::vector<const ActionModeDef*>& ActionModeRegistry();
// (mode) => its definition, or nullptr for a number that is no mode
const ActionModeDef* FindActionMode(ActionMode mode);
// () => "position=1, torque=2, ..." (for the unknown-mode error)
std::string KnownActionModes();

// (inputs, data after mj_step1 of a substep, state with the goal, pose?, q0 (nu) posture,
// effort (nu)) => the operational-space efforts of this substep (before the effort clamp)
void OscEffort(const ArmPhysics& physics, const CartesianConstants& c, mjData* d, bool pose,
               const double* q0, ModeState* state, double* effort);

}  // namespace armenv::sim
