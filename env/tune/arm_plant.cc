#include "env/tune/arm_plant.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <stdexcept>

#include "base/io/text_io.h"
#include "base/mujoco/mujoco_handles.h"
#include "env/sim/env.h"
#include "env/sim/pid.h"

namespace armenv::tune {
namespace {

// an open-loop record stops this close to a joint's range (rad or m)
constexpr double kRangeMargin = 0.05;

sim::EnvConfig ExperimentConfig(const sim::EnvConfig& in) {
  sim::EnvConfig c = in;
  c.control_period = c.timestep;  // one env step = one physics step: records at physics rate
  c.max_episode_steps = INT_MAX;
  c.torque_policy = sim::TorquePolicy::kClip;
  c.reset_noise = 0;
  c.task = sim::TaskConfig{};
  // an action delay is counted in control steps: the same time at one physics step per step
  c.actuators.action_delay *= static_cast<int>(std::llround(in.control_period / in.timestep));
  return c;
}

}  // namespace

LoopGains ToLoopGains(const PidGains& g) {
  LoopGains l;
  l.p = g.p;
  l.i = g.i;
  l.d = g.d;
  l.i_clamp = std::max(std::abs(g.i_clamp_min), std::abs(g.i_clamp_max));
  l.antiwindup = g.antiwindup;
  return l;
}

PidGains ToPidGains(const LoopGains& g) {
  PidGains p;
  p.p = g.p;
  p.i = g.i;
  p.d = g.d;
  p.i_clamp_min = -std::abs(g.i_clamp);
  p.i_clamp_max = std::abs(g.i_clamp);
  p.antiwindup = g.antiwindup;
  p.has_i_clamp = true;
  return p;
}

ArmPlant::ArmPlant(std::string mjcf_xml, std::string mjcf_name, ControllersConfig controllers,
                   const sim::EnvConfig& config, const std::string& joint, ArmPlantOptions options)
    : mjcf_xml_(std::move(mjcf_xml)),
      mjcf_name_(std::move(mjcf_name)),
      controllers_(std::move(controllers)),
      config_(ExperimentConfig(config)),
      joint_(joint),
      options_(std::move(options)) {
  if (!(options_.actuator_lag >= 0) || !std::isfinite(options_.actuator_lag)) {
    throw std::invalid_argument("actuator lag: expected a finite time constant >= 0 s, got " +
                                FormatDouble(options_.actuator_lag));
  }
  base_ = sim::ArmModel::FromStrings(mjcf_xml_, WriteControllersYaml(controllers_), config_,
                                     mjcf_name_, "controllers");
  const auto& joints = base_->joints();
  for (size_t k = 0; k < joints.size(); ++k) {
    if (joints[k].name == joint) index_ = static_cast<int>(k);
  }
  if (index_ < 0) {
    throw std::invalid_argument(mjcf_name_ + ": joint '" + joint +
                                "' is not an actuated joint of the model");
  }
  for (size_t c = 0; c < controllers_.position_controllers.size(); ++c) {
    if (controllers_.position_controllers[c].joint == joint) controller_ = static_cast<int>(c);
  }
  if (controller_ < 0) {
    throw std::invalid_argument(mjcf_name_ + ": joint '" + joint + "' has no controller");
  }

  // operating point
  const mjModel* m = base_->mj();
  if (options_.operating_point.empty()) {
    qpos_op_.assign(m->qpos0, m->qpos0 + m->nq);
  } else if (static_cast<int>(options_.operating_point.size()) != m->nq) {
    throw std::invalid_argument("operating point: expected " + std::to_string(m->nq) +
                                " values (nq), got " +
                                std::to_string(options_.operating_point.size()));
  } else {
    qpos_op_ = options_.operating_point;
  }
  for (double q : qpos_op_) {
    if (!std::isfinite(q)) throw std::invalid_argument("operating point: non-finite value");
  }

  // the ctrl that holds the operating point at rest: bias (gravity) minus passive forces
  DataPtr d = MakeData(m);
  std::copy(qpos_op_.begin(), qpos_op_.end(), d->qpos);
  mj_forward(m, d.get());
  hold_.resize(joints.size());
  for (size_t k = 0; k < joints.size(); ++k) {
    const int dof = joints[k].dof_adr;
    const double gear = m->actuator_gear[6 * joints[k].actuator_id];
    hold_[k] = (d->qfrc_bias[dof] - d->qfrc_passive[dof]) / (gear != 0 ? gear : 1);
  }
}

double ArmPlant::OperatingPoint() const { return qpos_op_[base_->joints()[index_].qpos_adr]; }

double ArmPlant::EffortLimit() const {
  const sim::ActuatedJoint& j = base_->joints()[index_];
  return std::min(std::abs(j.effort_low), std::abs(j.effort_high));
}

const PidGains& ArmPlant::start_gains() const {
  return controllers_.position_controllers[controller_].pid;
}

ControllersConfig ArmPlant::WithGains(const PidGains& gains) const {
  ControllersConfig c = controllers_;
  c.position_controllers[controller_].pid = gains;
  c.warnings.clear();
  return c;
}

Response ArmPlant::ClosedLoopStep(const LoopGains& gains, double amplitude, double duration) {
  if (!std::isfinite(amplitude) || !(duration > 0) || !std::isfinite(duration)) {
    throw std::invalid_argument(Name() +
                                ": closed-loop step needs a finite amplitude and a "
                                "positive duration");
  }
  // the experiment's gains on the compiled starting model (no recompiling): the tested joint's
  // gains, behind its actuator lag when there is one; the held joints keep their starting gains
  sim::Env env(base_);
  sim::ControllerParams controller = base_->controller();
  controller.gains[index_] = ToPidGains(gains);
  if (options_.actuator_lag > 0) {
    controller.actuator_lag.assign(base_->nu(), 0.0);
    controller.actuator_lag[index_] = options_.actuator_lag;
  }
  env.SetController(std::move(controller));
  sim::ResetOptions reset;
  reset.qpos = qpos_op_;
  env.Reset(options_.reset_seed, reset);
  const auto& joints = base_->joints();
  const int nu = base_->nu();
  std::vector<double> target(nu);
  for (int k = 0; k < nu; ++k) target[k] = qpos_op_[joints[k].qpos_adr];
  const sim::ActuatedJoint& j = joints[index_];
  const mjData* d = env.data();
  const double dt = config_.timestep;

  // one physics step in position mode: the env's PIDs (and the lag) on every substep
  sim::StepResult step;
  auto advance = [&]() { env.Step(sim::ActionMode::kPosition, target.data(), nu, &step); };

  // settle on the operating point
  Response r;
  const int settle = static_cast<int>(std::llround(options_.settle_time / dt));
  for (int k = 0; k < settle; ++k) {
    advance();
    if (step.diverged) {
      r.diverged = true;
      r.note = "diverged while settling on the operating point";
      return r;
    }
  }

  // the step, clamped to the joint range as the env does
  double goal = target[index_] + amplitude;
  if (j.limited) goal = std::clamp(goal, j.range[0], j.range[1]);
  target[index_] = goal;
  const int samples = static_cast<int>(std::floor(duration / dt + 1e-9));
  r.time.reserve(samples + 1);
  for (int k = 0;; ++k) {
    r.time.push_back(k * dt);
    r.command.push_back(goal);
    r.output.push_back(d->qpos[j.qpos_adr]);
    r.control.push_back(env.effort()[index_]);
    if (k == samples) break;
    advance();
    if (step.diverged) {
      r.diverged = true;
      r.note = "the simulation diverged";
      break;
    }
  }
  return r;
}

Response ArmPlant::OpenLoopStep(double du, double duration) {
  if (!std::isfinite(du) || !(duration > 0) || !std::isfinite(duration)) {
    throw std::invalid_argument(Name() +
                                ": open-loop step needs a finite step and a positive "
                                "duration");
  }
  // the tested joint's actuator lag is the env's (sim::Controller), started at the hold torque
  sim::Env env(base_);
  if (options_.actuator_lag > 0) {
    sim::ControllerParams controller = base_->controller();
    controller.actuator_lag.assign(base_->nu(), 0.0);
    controller.actuator_lag[index_] = options_.actuator_lag;
    env.SetController(std::move(controller));
  }
  sim::ResetOptions reset;
  reset.qpos = qpos_op_;
  env.Reset(options_.reset_seed, reset);
  env.StartActuators(hold_);
  const auto& joints = base_->joints();
  const auto& gains = base_->controller().gains;
  const int nu = base_->nu();
  const mjData* d = env.data();
  const double dt = config_.timestep;
  std::vector<sim::PidState> pid(nu);
  std::vector<double> u(nu);
  const sim::ActuatedJoint& j = joints[index_];
  const double q_op = qpos_op_[j.qpos_adr];

  Response r;
  sim::StepResult step;
  const int samples = static_cast<int>(std::floor(duration / dt + 1e-9));
  for (int k = 0;; ++k) {
    const double q = d->qpos[j.qpos_adr];
    r.time.push_back(k * dt);
    r.command.push_back(du);
    r.output.push_back(q);
    r.control.push_back(k == 0 ? hold_[index_] : env.effort()[index_]);
    if (k == samples) break;
    // leave the record before the joint goes too far
    if (std::abs(q - q_op) > options_.max_excursion ||
        (j.limited && (q < j.range[0] + kRangeMargin || q > j.range[1] - kRangeMargin))) {
      r.note = "stopped at t = " + FormatDouble(k * dt) + " s: the joint moved " +
               FormatDouble(q - q_op) + " from the operating point";
      break;
    }
    // hold torques, the held joints' PIDs, the tested joint's step and inner damping
    for (int a = 0; a < nu; ++a) {
      const sim::ActuatedJoint& ja = joints[a];
      const double qa = d->qpos[ja.qpos_adr];
      const double target = qpos_op_[ja.qpos_adr];
      if (a == index_) {
        // through the env's actuator lag when there is one (after the env's clamp)
        u[a] = hold_[a] + du - options_.inner_damping * d->qvel[ja.dof_adr];
      } else {
        const double error =
            !ja.slide && !ja.limited ? sim::ShortestAngularDistance(qa, target) : target - qa;
        u[a] = hold_[a] + sim::PidUpdate(gains[a], error, dt, &pid[a]);
      }
    }
    env.Step(sim::ActionMode::kTorque, u.data(), nu, &step);
    if (step.diverged) {
      r.diverged = true;
      r.note = "the simulation diverged";
      break;
    }
  }
  return r;
}

}  // namespace armenv::tune

namespace armenv::tune {

ControllersConfig StartingControllers(const std::string& mjcf_path,
                                      const std::string& controllers_path) {
  sim::EnvConfig probe;
  auto arm = sim::ArmModel::Load(mjcf_path, controllers_path, probe);
  if (!controllers_path.empty()) {
    ControllersConfig c = LoadControllersFile(controllers_path);
    return c;
  }
  ControllersConfig c;
  c.source = mjcf_path;
  const mjModel* m = arm->mj();
  double rate = 50;
  const int id = mj_name2id(m, mjOBJ_NUMERIC, "armenv_publish_rate");
  if (id >= 0 && m->numeric_size[id] >= 1) rate = m->numeric_data[m->numeric_adr[id]];
  c.joint_state_controllers.push_back({"joint_state_controller", rate, 0});
  for (size_t k = 0; k < arm->joints().size(); ++k) {
    const sim::ActuatedJoint& j = arm->joints()[k];
    if (!arm->has_gains()) {
      throw std::invalid_argument(mjcf_path + ": joint '" + j.name +
                                  "' has no PID gains (no armenv_pid_" + j.name +
                                  " numeric); give --controllers");
    }
    JointPositionControllerConfig pc;
    pc.name = "joint" + std::to_string(k + 1) + "_position_controller";
    pc.joint = j.name;
    pc.pid = arm->controller().gains[k];
    c.position_controllers.push_back(pc);
  }
  return c;
}

}  // namespace armenv::tune
