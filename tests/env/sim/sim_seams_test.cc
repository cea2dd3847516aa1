// The Task and Controller seams (task.h, controller.h): every built-in task conforms to the same
// properties, a task written outside env/sim plugs in through a TaskFactory, and an env's
// controller parameters change without recompiling the MJCF: new gains on one compiled model
// give the bits of a model compiled with them, and the actuator lag is the exact recurrence.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "env/sim/env.h"
#include "env/sim/task.h"
#include "mjcf/controllers/ros_controllers.h"
#include "tests/env/sim/sim_test_util.h"

namespace armenv::sim {
namespace {

// steps of each property run
constexpr int kSteps = 60;

// a task defined outside env/sim: hold the first joint at a set point given by the reset's
// target option (one value, rad), reward -|q1 - set point|, success within kHoldBand, which ends
// the episode
constexpr double kHoldBand = 0.05;  // rad
class HoldJointTask : public Task {
 public:
  const char* name() const override { return "hold_joint"; }
  int target_size() const override { return 1; }
  int target_option_size() const override { return 1; }
  std::vector<FieldDecl> ObservationFields(const ArmPhysics& physics) const override {
    const ActuatedJoint& j = physics.joints[0];
    return {{"set_point", "rad", {j.range[0]}, {j.range[1]}}};
  }
  void InitialiseEpisode(const ArmPhysics& physics, mjData*, std::mt19937_64*, const double* given,
                         double* target) const override {
    target[0] = given ? given[0] : physics.joints[0].range[1] / 2;
  }
  TaskOutcome Evaluate(const ArmPhysics& physics, const mjData* d, const double*,
                       const double* target) const override {
    TaskOutcome out;
    const double e = std::abs(d->qpos[physics.joints[0].qpos_adr] - target[0]);
    out.reward = -e;
    out.success = e < kHoldBand;
    out.terminated = out.success;
    return out;
  }
};

std::unique_ptr<const Task> MakeHoldJoint(const TaskConfig&, const ArmPhysics& physics) {
  if (!physics.joints[0].limited) throw std::invalid_argument("hold_joint: joint 0 unlimited");
  return std::make_unique<HoldJointTask>();
}

EnvConfig TaskConfigOf(const std::string& kind) {
  EnvConfig c;
  c.task.name = kind;
  c.max_episode_steps = 25;  // autoresets inside the runs
  if (kind == "track") {
    c.task.params.SetNode("steps", StepSequenceNode({{0.1, {0.2, -0.3, 0.4, 0.1, 0.0}},
                                                     {0.3, {0.0, 0.2, -0.2, 0.0, 0.5}}}));
  }
  return c;
}

// (env, seed) => snapshots of a seeded run in position mode with varying targets
std::vector<testing::Snapshot> SeededRun(Env* env, uint64_t seed) {
  std::vector<testing::Snapshot> out;
  env->Reset(seed);
  out.push_back(testing::Snap(*env));
  for (int k = 0; k < kSteps; ++k) {
    const double a = 0.3 * std::sin(0.2 * k);
    env->Step(ActionMode::kPosition, {a, -a, a / 2, 0.1, -0.1});
    out.push_back(testing::Snap(*env));
  }
  return out;
}

TEST(SimSeams, EveryBuiltInTaskConformsToItsSpec) {
  for (const std::string kind : {"none", "reach", "track"}) {
    SCOPED_TRACE(kind);
    auto arm = testing::TestArm(TaskConfigOf(kind), true);
    EXPECT_EQ(arm->task().name(), kind);
    // the task's field sits between ee_pos and time with the task's target size
    const ObservationSpec& spec = arm->observation_spec();
    const ObservationField* target = spec.Find("target");
    ASSERT_NE(target, nullptr);
    EXPECT_EQ(target->size, arm->target_size());
    EXPECT_EQ(target->offset, spec.Find("ee_pos")->offset + 3);
    EXPECT_EQ(spec.Find("time")->offset, target->offset + target->size);
    // the offsets tile the vector
    int next = 0;
    for (const ObservationField& f : spec.fields) {
      EXPECT_EQ(f.offset, next) << f.name;
      EXPECT_EQ(static_cast<int>(f.low.size()), f.size) << f.name;
      next += f.size;
    }
    EXPECT_EQ(next, spec.size);
    // same seed, same trajectory; every value finite and inside its declared bounds
    Env a(arm), b(arm);
    const auto ra = SeededRun(&a, 5), rb = SeededRun(&b, 5);
    ASSERT_EQ(ra.size(), rb.size());
    for (size_t k = 0; k < ra.size(); ++k) {
      ASSERT_TRUE(ra[k] == rb[k]) << "step " << k;
      for (const ObservationField& f : spec.fields) {
        for (int i = 0; i < f.size; ++i) {
          const double v = ra[k].obs[f.offset + i];
          ASSERT_TRUE(std::isfinite(v)) << f.name;
          ASSERT_GE(v, f.low[i]) << f.name << " step " << k;
          ASSERT_LE(v, f.high[i]) << f.name << " step " << k;
        }
      }
    }
  }
}

TEST(SimSeams, TheTaskDecidesRewardAndTermination) {
  // none: always 0 and never ends; track: minus the joint distance (plus the control cost)
  for (const std::string kind : {"none", "track"}) {
    SCOPED_TRACE(kind);
    auto arm = testing::TestArm(TaskConfigOf(kind), true);
    Env env(arm);
    env.Reset(1);
    for (int k = 0; k < 10; ++k) {
      const StepResult r = env.Step(ActionMode::kPosition, {0.1, 0.1, 0.1, 0.1, 0.1});
      EXPECT_FALSE(r.terminated);
      if (kind == "none") {
        EXPECT_EQ(r.reward, 0.0);
      } else {
        EXPECT_LT(r.reward, 0.0);
      }
    }
  }
}

TEST(SimSeams, ATaskWrittenOutsidePlugsIn) {
  EnvConfig c;
  c.max_episode_steps = 200;
  auto arm = ArmModel::FromStringsWithTask(
      testing::TestArmXml(), testing::ReadText(testing::kTestArmYaml), c, MakeHoldJoint);
  EXPECT_STREQ(arm->task().name(), "hold_joint");
  const ObservationField* set_point = arm->observation_spec().Find("set_point");
  ASSERT_NE(set_point, nullptr);
  EXPECT_EQ(set_point->size, 1);
  EXPECT_EQ(arm->observation_spec().Find("target"), nullptr);
  // a reset's target option is the task's: one value
  Env env(arm);
  ResetOptions bad;
  bad.target = {0.1, 0.2, 0.3};
  EXPECT_THROW(env.Reset(0, bad), StatusError);
  ResetOptions options;
  options.target = {0.3};
  env.Reset(0, options);
  EXPECT_EQ(env.Observe()[set_point->offset], 0.3);
  // drive joint 0 to the set point: the reward is the task's, and success ends the episode
  const int q1 = arm->joints()[0].qpos_adr;
  bool ended = false;
  for (int k = 0; k < 200 && !ended; ++k) {
    const StepResult r = env.Step(ActionMode::kPosition, {0.3, 0, 0, 0, 0});
    const double e = std::abs(env.data()->qpos[q1] - 0.3);
    EXPECT_EQ(r.reward, -e);
    EXPECT_EQ(r.terminated, e < kHoldBand);
    if (r.terminated) {
      EXPECT_EQ(r.discount, 0.0);
      EXPECT_EQ(r.step_type, StepType::kLast);
      ended = true;
    }
  }
  EXPECT_TRUE(ended) << "the PID never brought joint 0 to its set point";
  // a factory that makes nothing, or throws, is the model's error
  auto none = [](const TaskConfig&, const ArmPhysics&) { return std::unique_ptr<const Task>(); };
  EXPECT_THROW((void)ArmModel::FromStringsWithTask(testing::TestArmXml(), "", c, none),
               std::invalid_argument);
  EXPECT_THROW((void)ArmModel::FromStringsWithTask(testing::TestArmXml(), "", c, nullptr),
               std::invalid_argument);
}

TEST(SimSeams, NewGainsNeedNoRecompiledModel) {
  // the YAML with joint 2's gains changed, compiled, against the same gains set on an env of
  // the model compiled with the original YAML: the same bits
  const std::string xml = testing::TestArmXml();
  const std::string yaml = testing::ReadText(testing::kTestArmYaml);
  ControllersConfig changed = ParseControllersYaml(yaml, "yaml");
  PidGains g = changed.FindJoint(testing::TestArm()->joints()[2].name)->pid;
  g.p *= 1.7;
  g.d *= 0.6;
  g.i += 3;
  for (auto& pc : changed.position_controllers) {
    if (pc.joint == testing::TestArm()->joints()[2].name) pc.pid = g;
  }
  const EnvConfig c = TaskConfigOf("reach");
  auto compiled = ArmModel::FromStrings(xml, WriteControllersYaml(changed), c);
  auto original = ArmModel::FromStrings(xml, yaml, c);
  ASSERT_NE(original->controller().gains[2].p, g.p);
  Env reference(compiled), env(original);
  ControllerParams params = original->controller();
  params.gains[2] = g;
  env.SetController(params);
  EXPECT_EQ(env.controller().gains[2].p, g.p);
  const auto want = SeededRun(&reference, 11), got = SeededRun(&env, 11);
  for (size_t k = 0; k < want.size(); ++k) ASSERT_TRUE(want[k] == got[k]) << "step " << k;
  // the model's own parameters are untouched, and so is another env on it
  EXPECT_NE(original->controller().gains[2].p, g.p);
  Env other(original);
  EXPECT_EQ(other.controller().gains[2].p, original->controller().gains[2].p);
}

TEST(SimSeams, ActuatorLagIsTheExactRecurrence) {
  // one physics step per env step, so the hand-run loop sees every substep
  EnvConfig c;
  c.control_period = c.timestep;
  c.max_episode_steps = 1000;
  auto arm = testing::TestArm(c, true);
  const int nu = arm->nu();
  constexpr double kTau = 0.01;  // s
  constexpr int kLagged = 1;
  ControllerParams params = arm->controller();
  params.actuator_lag.assign(nu, 0.0);
  params.actuator_lag[kLagged] = kTau;
  Env env(arm);
  env.SetController(params);
  // the same loop by hand in torque mode: the PIDs, the clamp, the lag on joint kLagged
  Env hand(arm);
  env.Reset(3);
  hand.Reset(3);
  const double alpha = -std::expm1(-c.timestep / kTau);
  std::vector<PidState> pid(nu);
  std::vector<double> u(nu), target = {0.2, 0.5, -0.3, 0.1, 0.4};
  double lagged = 0;
  for (int k = 0; k < 300; ++k) {
    const mjData* d = hand.data();
    for (int a = 0; a < nu; ++a) {
      const ActuatedJoint& j = arm->joints()[a];
      const double v =
          PidUpdate(arm->controller().gains[a], JointError(j, d->qpos[j.qpos_adr], target[a]),
                    c.timestep, &pid[a]);
      u[a] = std::isfinite(v) ? std::clamp(v, j.effort_low, j.effort_high) : 0.0;
    }
    lagged = k == 0 ? u[kLagged] : lagged + alpha * (u[kLagged] - lagged);
    u[kLagged] = lagged;
    hand.Step(ActionMode::kTorque, u);
    env.Step(ActionMode::kPosition, target);
    ASSERT_EQ(std::vector<double>(env.data()->qpos, env.data()->qpos + arm->nq()),
              std::vector<double>(hand.data()->qpos, hand.data()->qpos + arm->nq()))
        << "step " << k;
    ASSERT_EQ(env.effort()[kLagged], lagged) << "step " << k;
  }
  // a reset restarts the lag at the controller's first output
  env.Reset(3);
  env.Step(ActionMode::kPosition, target);
  Env plain(arm);
  plain.Reset(3);
  plain.Step(ActionMode::kPosition, target);
  EXPECT_EQ(env.effort()[kLagged], plain.effort()[kLagged]);
}

TEST(SimSeams, BadControllerParamsChangeNothing) {
  auto arm = testing::TestArm({}, true);
  Env env(arm);
  env.Reset(2);
  const testing::Snapshot before = testing::Snap(env);
  ControllerParams few = arm->controller();
  few.gains.pop_back();
  EXPECT_THROW(env.SetController(few), std::invalid_argument);
  ControllerParams negative = arm->controller();
  negative.actuator_lag.assign(arm->nu(), 0.0);
  negative.actuator_lag[0] = -1;
  EXPECT_THROW(env.SetController(negative), std::invalid_argument);
  ControllerParams nan = arm->controller();
  nan.gains[3].d = std::nan("");
  try {
    env.SetController(nan);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(arm->joints()[3].name), std::string::npos) << e.what();
  }
  EXPECT_TRUE(testing::Snap(env) == before);
  EXPECT_EQ(env.controller().gains[3].d, arm->controller().gains[3].d);
}

}  // namespace
}  // namespace armenv::sim
