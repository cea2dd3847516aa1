// The action mode registry: one section per mode, one registration line each (the list at the
// end). See action_modes.h for what every mode does.
#include "env/sim/action_modes.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace armenv::sim {

namespace {

// ---------------------------------------------------------------------------------------------
// shared pieces

// (physics) => one entry per actuated joint, named after it
ActionSpec JointSpec(const ArmPhysics& p, ActionMode mode, const char* unit) {
  ActionSpec s;
  s.mode = mode;
  s.size = p.nu();
  s.unit = unit;
  for (const ActuatedJoint& j : p.joints) s.names.push_back(j.name);
  s.low.assign(s.size, -1.0);
  s.high.assign(s.size, 1.0);
  return s;
}

// (names, unit) => a [-1, 1] spec of one value per name
ActionSpec UnitSpec(ActionMode mode, std::vector<std::string> names, const char* unit) {
  ActionSpec s;
  s.mode = mode;
  s.size = static_cast<int>(names.size());
  s.names = std::move(names);
  s.unit = unit;
  s.low.assign(s.size, -1.0);
  s.high.assign(s.size, 1.0);
  return s;
}

// (physics, a Cartesian mode's spec) => the spec with the gripper's opening appended when the
// model has a gripper (Fetch's fourth action: -1 closed .. 1 open)
ActionSpec WithGripper(const ArmPhysics& p, ActionSpec s) {
  if (p.gripper < 0) return s;
  s.names.push_back("gripper");
  s.low.push_back(-1.0);
  s.high.push_back(1.0);
  s.unit += "; gripper -1 closed .. 1 open";
  ++s.size;
  return s;
}

// (inputs, the action's opening value in [-1, 1], state, command (nu)) => the gripper's finger
// target (its range's low end at -1, high end at 1), when the model has a gripper; `opening` is
// read only then (without a gripper the action has no such value)
void GripperCommand(const ModeInputs& in, const double* opening, ModeState* s, double* command) {
  const ArmPhysics& p = *in.physics;
  if (p.gripper < 0) return;
  const ActuatedJoint& j = p.joints[p.gripper];
  const double t = j.range[0] + 0.5 * (*opening + 1.0) * (j.range[1] - j.range[0]);
  s->q_target[p.gripper] = t;
  command[p.gripper] = t;
}

std::string NeedsGains(const char* mode) {
  return std::string(mode) +
         " mode needs PID gains: give a controllers YAML or an MJCF with armenv_pid_* numerics";
}

// position: the joint range; unlimited, one turn for a hinge and the reach radius for a slide
void PositionBounds(const ArmPhysics& p, const ActuatedJoint& j, double* low, double* high) {
  const double half = j.slide ? p.reach_radius : M_PI;
  *low = j.limited ? j.range[0] : -half;
  *high = j.limited ? j.range[1] : half;
}

// ---------------------------------------------------------------------------------------------
// torque: one effort per joint, passed through

class TorqueMode final : public ActionModeDef {
 public:
  ActionMode id() const override { return ActionMode::kTorque; }
  CommandKind command() const override { return CommandKind::kJointEffort; }
  std::string Unavailable(const ArmPhysics&, bool) const override { return ""; }
  ActionSpec Declare(const ArmPhysics& p) const override {
    ActionSpec s = JointSpec(p, id(), "N·m|N");
    for (int k = 0; k < s.size; ++k) {
      s.low[k] = p.joints[k].effort_low;
      s.high[k] = p.joints[k].effort_high;
    }
    return s;
  }
  bool Rejects(const EnvConfig& c) const override {
    return c.torque_policy == TorquePolicy::kReject;
  }
  const char* policy_name() const override { return "torque_policy"; }
  void Command(const ModeInputs& in, const double* a, ModeState*, double* command) const override {
    std::copy(a, a + in.physics->nu(), command);
  }
};

// ---------------------------------------------------------------------------------------------
// position: one PID target per joint

class PositionMode final : public ActionModeDef {
 public:
  ActionMode id() const override { return ActionMode::kPosition; }
  CommandKind command() const override { return CommandKind::kJointTarget; }
  std::string Unavailable(const ArmPhysics&, bool has_gains) const override {
    return has_gains ? "" : NeedsGains(name());
  }
  ActionSpec Declare(const ArmPhysics& p) const override {
    ActionSpec s = JointSpec(p, id(), "rad|m");
    for (int k = 0; k < s.size; ++k) PositionBounds(p, p.joints[k], &s.low[k], &s.high[k]);
    return s;
  }
  bool Rejects(const EnvConfig& c) const override {
    return c.position_policy == PositionPolicy::kReject;
  }
  const char* policy_name() const override { return "position_policy"; }
  void Command(const ModeInputs& in, const double* a, ModeState*, double* command) const override {
    std::copy(a, a + in.physics->nu(), command);
  }
};

// ---------------------------------------------------------------------------------------------
// normalized_torque / normalized_position: [-1, 1] mapped linearly onto the physical bounds

class NormalizedMode final : public ActionModeDef {
 public:
  explicit NormalizedMode(bool position) : position_(position) {}
  ActionMode id() const override {
    return position_ ? ActionMode::kNormalizedPosition : ActionMode::kNormalizedTorque;
  }
  CommandKind command() const override {
    return position_ ? CommandKind::kJointTarget : CommandKind::kJointEffort;
  }
  std::string Unavailable(const ArmPhysics& p, bool has_gains) const override {
    if (position_) return has_gains ? "" : NeedsGains(name());
    return p.effort_limited ? ""
                            : "normalized_torque mode needs a finite effort limit on every "
                              "actuator";
  }
  ActionSpec Declare(const ArmPhysics& p) const override {
    return JointSpec(p, id(), position_ ? "1 = the joint's range" : "1 = the effort limit");
  }
  bool Rejects(const EnvConfig& c) const override {
    return position_ ? c.position_policy == PositionPolicy::kReject
                     : c.torque_policy == TorquePolicy::kReject;
  }
  const char* policy_name() const override {
    return position_ ? "position_policy" : "torque_policy";
  }
  void Command(const ModeInputs& in, const double* a, ModeState*, double* command) const override {
    // -1 -> low, 1 -> high
    const ActionSpec& physical = position_ ? *in.position : *in.torque;
    for (int k = 0; k < in.physics->nu(); ++k) {
      command[k] = physical.low[k] + 0.5 * (a[k] + 1.0) * (physical.high[k] - physical.low[k]);
    }
  }

 private:
  bool position_;
};

// ---------------------------------------------------------------------------------------------
// the Cartesian modes' shared machinery: the goal, the Jacobian, the damped least squares

using Mat6 = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 6, 6>;
using Vec6 = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 6, 1>;

const double* ToolPos(const ModeInputs& in) { return in.d->site_xpos + 3 * in.physics->site_id; }

void ToolQuat(const mjData* d, int site, double quat[4]) {
  mju_mat2Quat(quat, d->site_xmat + 9 * site);
}

// (inputs, state) => state->jac (rows x nu): the site Jacobian's rows (position, then
// rotation when rows is 6) over the actuated joints' dofs
void ActuatedJacobian(const ModeInputs& in, int rows, ModeState* s) {
  const mjModel* m = in.m;
  mj_jacSite(m, in.d, s->jacp.data(), rows == 6 ? s->jacr.data() : nullptr, in.physics->site_id);
  const int nu = in.physics->nu();
  for (int k = 0; k < nu; ++k) {
    const int dof = in.physics->joints[k].dof_adr;
    if (k == in.physics->gripper) {
      // the IK runs over the arm's joints only: the gripper's finger is not one
      for (int r = 0; r < rows; ++r) s->jac[r * nu + k] = 0;
      continue;
    }
    for (int r = 0; r < 3; ++r) s->jac[r * nu + k] = s->jacp[r * m->nv + dof];
    if (rows == 6) {
      for (int r = 0; r < 3; ++r) s->jac[(3 + r) * nu + k] = s->jacr[r * m->nv + dof];
    }
  }
}

void ClampToWorkspace(const CartesianConstants& c, double* goal) {
  for (int i = 0; i < 3; ++i)
    goal[i] = std::clamp(goal[i], c.workspace_low[i], c.workspace_high[i]);
}

// (goal quaternion, tool quaternion) => the world-frame axis-angle vector that turns the tool
// onto the goal (|e| <= pi)
void RotationError(const double* goal, const double* tool, double e[3]) {
  double inv[4], q[4];
  mju_negQuat(inv, tool);
  mju_mulQuat(q, goal, inv);
  if (q[0] < 0) {
    for (double& v : q) v = -v;  // the short way round
  }
  mju_quat2Vel(e, q, 1.0);
}

// (inputs, state) => state->ik holds the kinematics at the joint targets (the measured state
// for every other dof), the targets started from the measured joints when not valid
void PrepareTargets(const ModeInputs& in, ModeState* s) {
  const ArmPhysics& p = *in.physics;
  const int nu = p.nu();
  if (!s->target_valid) {
    for (int k = 0; k < nu; ++k) s->q_target[k] = in.d->qpos[p.joints[k].qpos_adr];
    s->target_valid = true;
  }
  mjData* ik = s->ik.get();
  mju_copy(ik->qpos, in.d->qpos, in.m->nq);
  for (int k = 0; k < nu; ++k) ik->qpos[p.joints[k].qpos_adr] = s->q_target[k];
  mj_kinematics(in.m, ik);
  mj_comPos(in.m, ik);
}

// (inputs, rows (3 or 6), error (rows), state) => command (nu): the joint targets moved by one
// damped least-squares step (state->jac is the Jacobian at them), joint limits held (see
// action_modes.h)
void SolveIk(const ModeInputs& in, int rows, const double* error, ModeState* s, double* command) {
  const ArmPhysics& p = *in.physics;
  const int nu = p.nu();
  const double lambda2 = in.cartesian->ik_damping * in.cartesian->ik_damping;
  Vec6 e(rows);
  for (int r = 0; r < rows; ++r) e[r] = error[r];
  std::fill(s->free.begin(), s->free.end(), 1);
  std::fill(s->dq.begin(), s->dq.end(), 0.0);
  // the posture term z: min |J dq - e|^2 + lambda^2 |dq - z|^2, z = ik_posture x (the middle of
  // a limited arm joint's range - its target) x min(1, |e| / ee_step)^2, 0 for unlimited joints;
  // solved as dq = z + J^T (J J^T + lambda^2)^-1 (e - J z), so z acts where J leaves dq free
  // (the null space) and, damped, barely anywhere else. It scales with the move: a tool that
  // holds still (or settles the last millimetres) keeps its joints, since the PIDs' unequal lags
  // turn any null-space motion of the targets into a small motion of the tool.
  const double size = std::min(1.0, mju_norm3(error) / in.cartesian->ee_step);
  const double posture = in.cartesian->ik_posture * size * size;
  // each pass fixes at least one joint at its limit, so nu + 1 passes end it
  for (int pass = 0; pass <= nu; ++pass) {
    Mat6 a = Mat6::Identity(rows, rows) * lambda2;
    Vec6 rhs = e;
    for (int k = 0; k < nu; ++k) {
      if (!s->free[k]) continue;
      const ActuatedJoint& j = p.joints[k];
      const double z = j.limited && k != p.gripper
                           ? posture * (0.5 * (j.range[0] + j.range[1]) - s->q_target[k])
                           : 0.0;
      s->dq[k] = z;
      for (int r = 0; r < rows; ++r) {
        rhs[r] -= s->jac[r * nu + k] * z;
        for (int c = 0; c < rows; ++c) a(r, c) += s->jac[r * nu + k] * s->jac[c * nu + k];
      }
    }
    const Vec6 y = a.ldlt().solve(rhs);
    for (int k = 0; k < nu; ++k) {
      if (!s->free[k]) continue;
      double v = 0;
      for (int r = 0; r < rows; ++r) v += s->jac[r * nu + k] * y[r];
      s->dq[k] += v;
    }
    // a joint the move would take out of its range stops at the limit; the others take the rest
    bool fixed = false;
    for (int k = 0; k < nu; ++k) {
      const ActuatedJoint& j = p.joints[k];
      if (!s->free[k] || !j.limited) continue;
      const double q = s->q_target[k];
      const double target = q + s->dq[k];
      if (target > j.range[1] || target < j.range[0]) {
        const double stop = std::clamp(target, j.range[0], j.range[1]) - q;
        s->dq[k] = stop;
        s->free[k] = 0;
        for (int r = 0; r < rows; ++r) e[r] -= s->jac[r * nu + k] * stop;
        fixed = true;
      }
    }
    if (!fixed) break;
    for (int k = 0; k < nu; ++k) {
      if (s->free[k]) s->dq[k] = 0;
    }
  }
  // the targets, inside the position bounds (an unlimited hinge's wrapped into [-pi, pi])
  for (int k = 0; k < nu; ++k) {
    const ActuatedJoint& j = p.joints[k];
    double t = s->q_target[k] + s->dq[k];
    if (!std::isfinite(t)) t = in.d->qpos[j.qpos_adr];
    if (!j.limited && !j.slide) t = std::remainder(t, 2 * M_PI);
    t = std::clamp(t, in.position->low[k], in.position->high[k]);
    s->q_target[k] = t;
    command[k] = t;
  }
}

// (inputs, state, goal point, error (3)) => goal - the tool at the targets, at most max_lead long
void LeadError(const ModeInputs& in, const ModeState& s, const double* goal, double* e) {
  const double* tool = s.ik->site_xpos + 3 * in.physics->site_id;
  for (int i = 0; i < 3; ++i) e[i] = goal[i] - tool[i];
  const double n = mju_norm3(e);
  if (n > in.cartesian->max_lead) {
    for (int i = 0; i < 3; ++i) e[i] *= in.cartesian->max_lead / n;
  }
}

// (inputs, state) => the IK toward the state's position goal (3 rows)
void SolveTowardGoal(const ModeInputs& in, ModeState* s, double* command) {
  PrepareTargets(in, s);
  double e[3];
  LeadError(in, *s, s->goal_pos, e);
  ModeInputs at = in;
  at.d = s->ik.get();
  ActuatedJacobian(at, 3, s);
  SolveIk(in, 3, e, s, command);
}

// (inputs, state) => the IK toward the state's pose goal (6 rows)
void SolveTowardPose(const ModeInputs& in, ModeState* s, double* command) {
  PrepareTargets(in, s);
  double e[6], quat[4];
  LeadError(in, *s, s->goal_pos, e);
  ToolQuat(s->ik.get(), in.physics->site_id, quat);
  RotationError(s->goal_quat, quat, e + 3);
  const double n = mju_norm3(e + 3);
  if (n > in.cartesian->max_rot_lead) {
    for (int i = 3; i < 6; ++i) e[i] *= in.cartesian->max_rot_lead / n;
  }
  ModeInputs at = in;
  at.d = s->ik.get();
  ActuatedJacobian(at, 6, s);
  SolveIk(in, 6, e, s, command);
}

// (inputs, state) => the IK of a position mode: toward the position goal, with the orientation
// held when cartesian.hold_orientation (the tool's at the first step after the targets
// restarted)
void SolvePosition(const ModeInputs& in, ModeState* s, double* command) {
  if (!in.cartesian->hold_orientation) {
    SolveTowardGoal(in, s, command);
    return;
  }
  if (!s->target_valid) ToolQuat(in.d, in.physics->site_id, s->goal_quat);
  SolveTowardPose(in, s, command);
}

// (inputs, move (3) m, state) => the goal: the tool's position now plus the move, inside the
// workspace box (the convention of Fetch, robosuite and ManiSkill: a delta is relative to the
// measured pose, so the same action from the same observation always asks for the same goal)
void MoveGoal(const ModeInputs& in, const double* move, ModeState* s) {
  const double* tool = ToolPos(in);
  for (int i = 0; i < 3; ++i) s->goal_pos[i] = tool[i] + move[i];
  ClampToWorkspace(*in.cartesian, s->goal_pos);
}

// (inputs, turn (3) world-frame axis-angle rad, state) => the goal orientation: the tool's now,
// turned
void TurnGoal(const ModeInputs& in, const double* turn, ModeState* s) {
  double tool[4];
  ToolQuat(in.d, in.physics->site_id, tool);
  const double angle = mju_norm3(turn);
  if (angle > 0) {
    double axis[3] = {turn[0] / angle, turn[1] / angle, turn[2] / angle}, q[4];
    mju_axisAngle2Quat(q, axis, angle);
    mju_mulQuat(s->goal_quat, q, tool);
    mju_normalize4(s->goal_quat);
  } else {
    mju_copy4(s->goal_quat, tool);
  }
}

std::string NeedsJoints(const char* mode, const ArmPhysics& p, int joints) {
  // a gripper's finger is no arm joint
  if (p.arm_joints() >= joints) return "";
  return std::string(mode) + " mode needs at least " + std::to_string(joints) +
         " actuated joints, the model has " + std::to_string(p.arm_joints()) +
         (p.gripper >= 0 ? " besides its gripper" : "");
}

// the IK modes' base: PID targets, the position policy
class IkMode : public ActionModeDef {
 public:
  CommandKind command() const override { return CommandKind::kJointTarget; }
  std::string Unavailable(const ArmPhysics& p, bool has_gains) const override {
    if (!has_gains) return NeedsGains(name());
    return NeedsJoints(name(), p, pose() ? 6 : 1);
  }
  bool Rejects(const EnvConfig& c) const override {
    return c.position_policy == PositionPolicy::kReject;
  }
  const char* policy_name() const override { return "position_policy"; }
  bool needs_jacobian() const override { return true; }
  virtual bool pose() const { return false; }
};

// ---------------------------------------------------------------------------------------------
// ee_delta_pos: a move of the tool goal

class EeDeltaPosMode final : public IkMode {
 public:
  ActionMode id() const override { return ActionMode::kEeDeltaPos; }
  ActionSpec Declare(const ArmPhysics& p) const override {
    return WithGripper(p, UnitSpec(id(), {"dx", "dy", "dz"}, "1 = ee_step m"));
  }
  void Command(const ModeInputs& in, const double* a, ModeState* s,
               double* command) const override {
    const double step = in.cartesian->ee_step;
    const double move[3] = {step * a[0], step * a[1], step * a[2]};
    MoveGoal(in, move, s);
    SolvePosition(in, s, command);
    GripperCommand(in, a + 3, s, command);
  }
};

// ---------------------------------------------------------------------------------------------
// ee_pos: an absolute tool goal in the workspace box

class EePosMode final : public IkMode {
 public:
  ActionMode id() const override { return ActionMode::kEePos; }
  ActionSpec Declare(const ArmPhysics& p) const override {
    return WithGripper(p,
                       UnitSpec(id(), {"x", "y", "z"}, "-1..1 = workspace_low..workspace_high m"));
  }
  // an absolute target outside the box is a bug in the caller, whatever the policy
  bool Rejects(const EnvConfig&) const override { return true; }
  const char* policy_name() const override { return "ee_pos: the workspace box"; }
  void Command(const ModeInputs& in, const double* a, ModeState* s,
               double* command) const override {
    const CartesianConstants& c = *in.cartesian;
    for (int i = 0; i < 3; ++i) {
      s->goal_pos[i] =
          c.workspace_low[i] + 0.5 * (a[i] + 1.0) * (c.workspace_high[i] - c.workspace_low[i]);
    }
    // the goal itself stays where it was asked; each step moves toward it by at most max_lead
    SolvePosition(in, s, command);
    GripperCommand(in, a + 3, s, command);
  }
};

// ---------------------------------------------------------------------------------------------
// ee_delta_cyl: a move in radius, turn and height about the base's vertical axis

class EeDeltaCylMode final : public IkMode {
 public:
  ActionMode id() const override { return ActionMode::kEeDeltaCyl; }
  ActionSpec Declare(const ArmPhysics& p) const override {
    return WithGripper(
        p, UnitSpec(id(), {"dr", "dphi", "dz"},
                    "1 = ee_step m (radius, height), ee_rot_step rad (turn about the base)"));
  }
  void Command(const ModeInputs& in, const double* a, ModeState* s,
               double* command) const override {
    const CartesianConstants& c = *in.cartesian;
    const double* tool = ToolPos(in);
    const double x = tool[0] - c.base[0], y = tool[1] - c.base[1];
    const double r = std::hypot(x, y);
    const double phi = std::atan2(y, x);
    const double r_new = std::max(0.0, r + c.ee_step * a[0]);
    const double phi_new = phi + c.ee_rot_step * a[1];
    const double move[3] = {c.base[0] + r_new * std::cos(phi_new) - tool[0],
                            c.base[1] + r_new * std::sin(phi_new) - tool[1], c.ee_step * a[2]};
    MoveGoal(in, move, s);
    SolvePosition(in, s, command);
    GripperCommand(in, a + 3, s, command);
  }
};

// ---------------------------------------------------------------------------------------------
// ee_delta_pose: a move and a turn of the tool goal

class EeDeltaPoseMode final : public IkMode {
 public:
  ActionMode id() const override { return ActionMode::kEeDeltaPose; }
  bool pose() const override { return true; }
  ActionSpec Declare(const ArmPhysics& p) const override {
    return WithGripper(
        p, UnitSpec(id(), {"dx", "dy", "dz", "rx", "ry", "rz"},
                    "1 = ee_step m (dx, dy, dz), ee_rot_step rad (rx, ry, rz: axis-angle)"));
  }
  void Command(const ModeInputs& in, const double* a, ModeState* s,
               double* command) const override {
    const CartesianConstants& c = *in.cartesian;
    const double move[3] = {c.ee_step * a[0], c.ee_step * a[1], c.ee_step * a[2]};
    const double turn[3] = {c.ee_rot_step * a[3], c.ee_rot_step * a[4], c.ee_rot_step * a[5]};
    MoveGoal(in, move, s);
    TurnGoal(in, turn, s);
    SolveTowardPose(in, s, command);
    GripperCommand(in, a + 6, s, command);
  }
};

// ---------------------------------------------------------------------------------------------
// osc_pos / osc_pose: the goals of ee_delta_pos / ee_delta_pose, reached by operational-space
// torques (OscEffort, at every substep)

class OscMode final : public ActionModeDef {
 public:
  explicit OscMode(bool pose) : pose_(pose) {}
  ActionMode id() const override { return pose_ ? ActionMode::kOscPose : ActionMode::kOscPos; }
  CommandKind command() const override { return CommandKind::kToolGoal; }
  std::string Unavailable(const ArmPhysics& p, bool) const override {
    if (!p.effort_limited) {
      return std::string(name()) + " mode needs a finite effort limit on every actuator";
    }
    if (p.gripper >= 0) {
      return std::string(name()) +
             " mode does not drive a gripper (its torques leave the finger without position "
             "control): use the ee_delta modes";
    }
    return NeedsJoints(name(), p, pose_ ? 6 : 1);
  }
  ActionSpec Declare(const ArmPhysics&) const override {
    if (!pose_) return UnitSpec(id(), {"dx", "dy", "dz"}, "1 = ee_step m");
    return UnitSpec(id(), {"dx", "dy", "dz", "rx", "ry", "rz"},
                    "1 = ee_step m (dx, dy, dz), ee_rot_step rad (rx, ry, rz: axis-angle)");
  }
  bool Rejects(const EnvConfig& c) const override {
    return c.torque_policy == TorquePolicy::kReject;
  }
  const char* policy_name() const override { return "torque_policy"; }
  bool needs_jacobian() const override { return true; }
  void Command(const ModeInputs& in, const double* a, ModeState* s, double*) const override {
    const CartesianConstants& c = *in.cartesian;
    const double move[3] = {c.ee_step * a[0], c.ee_step * a[1], c.ee_step * a[2]};
    MoveGoal(in, move, s);
    if (pose_) {
      const double turn[3] = {c.ee_rot_step * a[3], c.ee_rot_step * a[4], c.ee_rot_step * a[5]};
      TurnGoal(in, turn, s);
    }
  }

 private:
  bool pose_;
};

// ---------------------------------------------------------------------------------------------
// the registry: one line per mode, in the spec's order

const TorqueMode kTorque;
const PositionMode kPosition;
const NormalizedMode kNormalizedTorque(false);
const NormalizedMode kNormalizedPosition(true);
const EeDeltaPosMode kEeDeltaPos;
const EePosMode kEePos;
const EeDeltaPoseMode kEeDeltaPose;
const EeDeltaCylMode kEeDeltaCyl;
const OscMode kOscPos(false);
const OscMode kOscPose(true);

}  // namespace

const std::vector<const ActionModeDef*>& ActionModeRegistry() {
  static const std::vector<const ActionModeDef*> modes = {
      &kTorque,     &kPosition, &kNormalizedTorque, &kNormalizedPosition,
      &kEeDeltaPos, &kEePos,    &kEeDeltaPose,      &kEeDeltaCyl,
      &kOscPos,     &kOscPose,
  };
  return modes;
}

const ActionModeDef* FindActionMode(ActionMode mode) {
  for (const ActionModeDef* def : ActionModeRegistry()) {
    if (def->id() == mode) return def;
  }
  return nullptr;
}

std::string KnownActionModes() {
  std::string out;
  for (const ActionModeDef* def : ActionModeRegistry()) {
    if (!out.empty()) out += ", ";
    out += std::string(def->name()) + "=" + std::to_string(static_cast<int>(def->id()));
  }
  return out;
}

void ModeState::Resize(const mjModel* m, int nu) {
  const int nv = m->nv;
  q_target.assign(nu, 0.0);
  target_valid = false;
  ik = MakeData(m);
  jacp.assign(3 * static_cast<size_t>(nv), 0.0);
  jacr.assign(3 * static_cast<size_t>(nv), 0.0);
  jac.assign(6 * static_cast<size_t>(nu), 0.0);
  dq.assign(nu, 0.0);
  free.assign(nu, 1);
  minv_jt.assign(6 * static_cast<size_t>(nv), 0.0);
  scratch.assign(8 * static_cast<size_t>(std::max(nv, 6)), 0.0);
}

CartesianConstants ResolveCartesian(const CartesianConfig& config, const EnvConfig& env,
                                    const ArmPhysics& physics) {
  auto bad = [](const std::string& what) {
    throw std::invalid_argument("config: cartesian." + what);
  };
  CartesianConstants c;
  // the default moves the tool as fast for its arm as Fetch's does for Fetch: 0.05 m per
  // 0.04 s step on an arm of about 1 m reach is 1.25 reach radii per second; so 1.25 x the
  // reach radius x the control period (the paper arm, 2.7 m: 0.135 m per 25 Hz step), whatever
  // the control period. The turn: 2.5 rad/s.
  c.ee_step =
      config.ee_step > 0 ? config.ee_step : 1.25 * physics.reach_radius * env.control_period;
  c.ee_rot_step = config.ee_rot_step > 0 ? config.ee_rot_step : 2.5 * env.control_period;
  if (!(config.ee_step >= 0) || !std::isfinite(config.ee_step)) bad("ee_step must be > 0");
  if (!(config.ee_rot_step >= 0) || !std::isfinite(config.ee_rot_step)) {
    bad("ee_rot_step must be > 0");
  }
  c.ik_damping = config.ik_damping;
  if (!(c.ik_damping > 0) || !std::isfinite(c.ik_damping)) bad("ik_damping must be > 0");
  c.ik_posture = config.ik_posture;
  if (!(c.ik_posture >= 0 && c.ik_posture <= 1)) bad("ik_posture must be in [0, 1]");
  c.ik_bandwidth = config.ik_bandwidth;
  if (!(c.ik_bandwidth >= 0) || !std::isfinite(c.ik_bandwidth)) bad("ik_bandwidth must be >= 0");
  c.max_lead = config.max_lead > 0 ? config.max_lead : 4 * c.ee_step;
  c.max_rot_lead = config.max_rot_lead > 0 ? config.max_rot_lead : 4 * c.ee_rot_step;
  if (!(config.max_lead >= 0) || !std::isfinite(config.max_lead)) bad("max_lead must be > 0");
  if (!(config.max_rot_lead >= 0) || !std::isfinite(config.max_rot_lead)) {
    bad("max_rot_lead must be > 0");
  }
  // the workspace: the given box, else the cube around the origin that bounds every site
  for (int i = 0; i < 3; ++i) {
    c.workspace_low[i] =
        config.workspace_low.empty() ? -physics.reach_radius : config.workspace_low[i];
    c.workspace_high[i] =
        config.workspace_high.empty() ? physics.reach_radius : config.workspace_high[i];
    if (!(c.workspace_low[i] < c.workspace_high[i]) || !std::isfinite(c.workspace_low[i]) ||
        !std::isfinite(c.workspace_high[i])) {
      bad("workspace: low must be below high on every axis (axis " + std::to_string(i) + ")");
    }
  }
  // the base's vertical axis: through the first actuated joint's anchor at qpos0
  if (!physics.joints.empty()) {
    DataPtr d = MakeData(physics.mj());
    mj_kinematics(physics.mj(), d.get());
    const double* anchor = d->xanchor + 3 * physics.joints[0].joint_id;
    c.base[0] = anchor[0];
    c.base[1] = anchor[1];
  }
  auto gain = [&](double v, const char* key) {
    if (!(v >= 0) || !std::isfinite(v)) bad(std::string(key) + " must be >= 0 and finite");
    return v;
  };
  c.osc_kp = gain(config.osc_kp, "osc_kp");
  c.osc_kp_rot = gain(config.osc_kp_rot, "osc_kp_rot");
  c.null_kp = gain(config.null_kp, "null_kp");
  // damping: critical (2 sqrt(kp)) unless given
  c.osc_kd = config.osc_kd >= 0 ? gain(config.osc_kd, "osc_kd") : 2 * std::sqrt(c.osc_kp);
  c.osc_kd_rot =
      config.osc_kd_rot >= 0 ? gain(config.osc_kd_rot, "osc_kd_rot") : 2 * std::sqrt(c.osc_kp_rot);
  c.null_kd = config.null_kd >= 0 ? gain(config.null_kd, "null_kd") : 2 * std::sqrt(c.null_kp);
  c.hold_orientation = config.hold_orientation;
  return c;
}

// the Tikhonov damping of the posture term's null-space projector, relative to the mean
// eigenvalue of J M^-1 J^T (trace / rows): mu^2 = this x that. Small enough that the projected
// posture torque leaves the task alone (a fraction mu^2 / (s + mu^2) of it reaches the task
// along an eigenvector of eigenvalue s: 2.5e-6 on the paper arm), large enough that the solve
// stays well conditioned at a singular pose, where s -> 0 and the projector passes the posture
// torque along the direction the tool cannot move in anyway (the projector
// M^-1/2 J^T Lambda_N J M^-1/2 has eigenvalues s / (s + mu^2), within [0, 1), at any pose)
constexpr double kNullProjectorDamping = 1e-6;

void OscEffort(const ArmPhysics& physics, const CartesianConstants& c, mjData* d, bool pose,
               const double* q0, ModeState* s, double* effort) {
  const mjModel* m = physics.mj();
  const int nv = m->nv, nu = physics.nu(), rows = pose ? 6 : 3;
  const int site = physics.site_id;
  // the full Jacobian (rows x nv) of the site at this substep's state (after mj_step1)
  mj_jacSite(m, d, s->jacp.data(), pose ? s->jacr.data() : nullptr, site);
  Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> jp(
      s->jacp.data(), 3, nv);
  Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> jr(
      s->jacr.data(), 3, nv);
  // the desired task acceleration: kp e - kd (J qdot)
  Vec6 f(rows);
  const double* tool = d->site_xpos + 3 * site;
  Eigen::Map<const Eigen::VectorXd> qdot(d->qvel, nv);
  for (int i = 0; i < 3; ++i) {
    f[i] = c.osc_kp * (s->goal_pos[i] - tool[i]) - c.osc_kd * jp.row(i).dot(qdot);
  }
  if (pose) {
    double quat[4], e[3];
    ToolQuat(d, site, quat);
    RotationError(s->goal_quat, quat, e);
    for (int i = 0; i < 3; ++i) f[3 + i] = c.osc_kp_rot * e[i] - c.osc_kd_rot * jr.row(i).dot(qdot);
  }
  // M^-1 J^T, column by column with MuJoCo's factorised mass matrix (mj_step1 made qLD)
  double* col = s->scratch.data();
  for (int r = 0; r < rows; ++r) {
    const double* jrow = r < 3 ? s->jacp.data() + r * nv : s->jacr.data() + (r - 3) * nv;
    mj_solveM(m, d, s->minv_jt.data() + r * nv, jrow, 1);
  }
  Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor>> minv_jt(
      s->minv_jt.data(), nv, rows);
  Mat6 inv_lambda(rows, rows);
  for (int r = 0; r < rows; ++r) {
    for (int q = 0; q < rows; ++q) {
      const double* jrow = r < 3 ? s->jacp.data() + r * nv : s->jacr.data() + (r - 3) * nv;
      inv_lambda(r, q) = Eigen::Map<const Eigen::VectorXd>(jrow, nv).dot(minv_jt.col(q));
    }
  }
  // the null-space projector's inverse first (below), from the undamped J M^-1 J^T
  const Mat6 null_inv_lambda =
      inv_lambda + Mat6::Identity(rows, rows) * (kNullProjectorDamping * inv_lambda.trace() / rows);
  inv_lambda += Mat6::Identity(rows, rows) * (c.ik_damping * c.ik_damping);
  const auto ldlt = inv_lambda.ldlt();
  const Vec6 force = ldlt.solve(f);  // Lambda f
  // tau = J^T (Lambda f) + bias + N^T tau_null, N^T = I - J^T Lambda_N J M^-1
  // the posture torque: a PD toward q0 on the actuated joints, through M (as an acceleration)
  Eigen::Map<Eigen::VectorXd> null_acc(col, nv);
  null_acc.setZero();
  for (int k = 0; k < nu; ++k) {
    const ActuatedJoint& j = physics.joints[k];
    null_acc[j.dof_adr] =
        c.null_kp * JointError(j, d->qpos[j.qpos_adr], q0[k]) - c.null_kd * d->qvel[j.dof_adr];
  }
  Eigen::Map<Eigen::VectorXd> null_tau(col + nv, nv);
  mj_mulM(m, d, null_tau.data(), null_acc.data());
  // J M^-1 tau_null, then remove its task-space part: tau_null - J^T Lambda_N (J M^-1 tau_null).
  // Lambda_N is the task-space inertia with a damping relative to J M^-1 J^T's own scale, not
  // the task's lambda^2: what the projected torque leaves of a task acceleration is
  // J M^-1 N^T tau_null = mu^2 Lambda_N J M^-1 tau_null, a fraction mu^2 / (s + mu^2) along
  // each eigenvector of J M^-1 J^T (eigenvalue s). With the task's lambda^2 = 0.0025 that was
  // 21 % along the paper arm's heaviest direction (s = 0.0094 1/kg): the posture torque pushed
  // the tool, and a 1 cm move on the second drawn arm was still 1.1 mm off after 10 steps.
  Vec6 jm(rows);
  for (int r = 0; r < rows; ++r) jm[r] = minv_jt.col(r).dot(null_tau);
  const Vec6 back = null_inv_lambda.ldlt().solve(jm);
  for (int k = 0; k < nu; ++k) {
    const int dof = physics.joints[k].dof_adr;
    double tau = d->qfrc_bias[dof] + null_tau[dof];
    for (int r = 0; r < rows; ++r) {
      const double jv = r < 3 ? s->jacp[r * nv + dof] : s->jacr[(r - 3) * nv + dof];
      tau += jv * (force[r] - back[r]);
    }
    effort[k] = std::isfinite(tau) ? tau : 0.0;
  }
}

}  // namespace armenv::sim
