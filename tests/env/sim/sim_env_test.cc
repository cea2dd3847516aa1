// Env: lifecycle, bad actions, PID behaviour, episodes, divergence, determinism, spec bounds.
#include "env/sim/env.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "mjcf/controllers/ros_controllers.h"
#include "tests/env/sim/sim_test_util.h"

namespace armenv::sim {
namespace {

using testing::Snap;
using testing::TestArm;
using testing::TestArmXml;

// a set point counts as held when every joint is this close and this slow, rad and rad/s
constexpr double kHoldPositionTolerance = 2e-3;
constexpr double kHoldVelocityTolerance = 1e-2;

std::vector<double> Zeros(int n) { return std::vector<double>(n, 0.0); }

TEST(SimArmModel, ResolvesJointsSubstepsAndGainSources) {
  auto arm = TestArm();
  EXPECT_EQ(arm->nu(), 5);
  EXPECT_EQ(arm->substeps(), 20);
  EXPECT_EQ(arm->mj()->opt.timestep, 0.001);  // the config's timestep replaces the MJCF's
  EXPECT_EQ(arm->gains_source(), "MJCF numerics");
  EXPECT_EQ(arm->joints()[1].name, "joint2");
  EXPECT_EQ(arm->controller().gains[1].p, 600.0);
  EXPECT_EQ(arm->joints()[1].effort_high, 80.0);
  EXPECT_TRUE(arm->controller().gains[3].antiwindup);
  EXPECT_FALSE(arm->joints()[4].limited);
  // the YAML overrides the numerics
  auto yaml = TestArm({}, true);
  EXPECT_EQ(yaml->controller().gains[1].p, 500.0);
  EXPECT_EQ(yaml->controller().gains[1].i_clamp_max, 50.0);
  EXPECT_NE(yaml->gains_source().find("env_arm5_controllers.yaml"), std::string::npos);
  EXPECT_NE(yaml->model_hash(), arm->model_hash());
  // no numerics and no YAML: no gains
  const std::string xml = TestArmXml("armenv_pid_", "other_pid_");
  auto none = ArmModel::FromStrings(xml, "", {});
  EXPECT_FALSE(none->has_gains());
  // observation layout
  const ObservationSpec& spec = arm->observation_spec();
  EXPECT_EQ(spec.Find("qpos")->offset, 0);
  EXPECT_EQ(spec.Find("qvel")->offset, 5);
  EXPECT_EQ(spec.Find("ee_pos")->size, 3);
  EXPECT_EQ(spec.Find("target")->size, 0);
  EXPECT_EQ(spec.size, 5 + 5 + 5 + 5 + 3 + 0 + 1 + 1);
}

TEST(SimArmModel, ConfigAndModelErrorsAreClear) {
  EnvConfig c;
  c.timestep = 0.003;
  try {
    (void)TestArm(c);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("not a whole number of timesteps"), std::string::npos);
  }
  c = EnvConfig();
  c.site = "gripper";
  EXPECT_THROW((void)TestArm(c), std::invalid_argument);
  // a controllers YAML naming a joint the model lacks
  const std::string yaml = testing::ReadText(testing::kTestArmYaml);
  std::string bad = yaml;
  bad.replace(bad.find("joint: joint3"), 13, "joint: joint9");
  try {
    (void)ArmModel::FromStrings(TestArmXml(), bad, {}, "arm.xml", "ctl.yaml");
    FAIL();
  } catch (const ControllersError& e) {
    EXPECT_NE(std::string(e.what()).find("ctl.yaml:13: joint3_position_controller: unknown "
                                         "joint 'joint9'"),
              std::string::npos)
        << e.what();
  }
  // a position actuator is not a motor
  EXPECT_THROW((void)ArmModel::FromStrings(TestArmXml("<motor name=\"joint5\" joint=\"joint5\"",
                                                      "<position name=\"joint5\" joint=\"joint5\""),
                                           "", {}),
               std::invalid_argument);
}

TEST(SimEnv, StepBeforeResetIsAFailedPrecondition) {
  Env env(TestArm());
  const auto before = Snap(env);
  // observe works and shows qpos0
  EXPECT_EQ(env.Observe()[0], 0.0);
  try {
    (void)env.Step(ActionMode::kTorque, Zeros(5));
    FAIL();
  } catch (const StatusError& e) {
    EXPECT_EQ(e.code(), StatusCode::kFailedPrecondition);
  }
  EXPECT_TRUE(before == Snap(env));
  env.Reset(1);
  EXPECT_NO_THROW((void)env.Step(ActionMode::kTorque, Zeros(5)));
}

TEST(SimEnv, BadActionsAreRejectedAndChangeNothing) {
  Env env(TestArm());
  env.Reset(7);
  for (int k = 0; k < 3; ++k) (void)env.Step(ActionMode::kPosition, {0.3, -0.2, 0.1, 0.4, 1.0});
  const auto before = Snap(env);
  const std::vector<std::vector<double>> bad = {{NAN, 0, 0, 0, 0},       {0, 0, INFINITY, 0, 0},
                                                {0, 0, 0, 0, -INFINITY}, {0, 0, 0, 0},
                                                {0, 0, 0, 0, 0, 0},      {}};
  for (ActionMode mode : {ActionMode::kTorque, ActionMode::kPosition}) {
    for (const auto& a : bad) {
      try {
        (void)env.Step(mode, a);
        ADD_FAILURE() << "accepted a bad action of length " << a.size();
      } catch (const StatusError& e) {
        EXPECT_EQ(e.code(), StatusCode::kInvalidArgument);
      }
      EXPECT_TRUE(before == Snap(env));
    }
  }
  // torque policy reject: out-of-range torques are errors too
  EnvConfig c;
  c.torque_policy = TorquePolicy::kReject;
  Env strict(TestArm(c));
  strict.Reset(7);
  const auto strict_before = Snap(strict);
  EXPECT_THROW((void)strict.Step(ActionMode::kTorque, {41, 0, 0, 0, 0}), StatusError);
  EXPECT_TRUE(strict_before == Snap(strict));
  EXPECT_NO_THROW((void)strict.Step(ActionMode::kTorque, {40, -80, 0, 0, 5}));
  // position mode without gains
  Env none(ArmModel::FromStrings(TestArmXml("armenv_pid_", "other_pid_"), "", {}));
  none.Reset(1);
  try {
    (void)none.Step(ActionMode::kPosition, Zeros(5));
    FAIL();
  } catch (const StatusError& e) {
    EXPECT_EQ(e.code(), StatusCode::kFailedPrecondition);
  }
  // the next valid request succeeds
  EXPECT_NO_THROW((void)env.Step(ActionMode::kTorque, Zeros(5)));
  // reset options of the wrong size change nothing either
  const auto before_reset = Snap(env);
  ResetOptions o;
  o.qpos = {1, 2};
  EXPECT_THROW(env.Reset(3, o), StatusError);
  EXPECT_TRUE(before_reset == Snap(env));
}

TEST(SimEnv, TorqueIsClippedToTheEffortLimits) {
  Env env(TestArm());
  env.Reset(1);
  (void)env.Step(ActionMode::kTorque, {1e6, -1e6, 30, -1e9, 1e9});
  const double* u = env.effort();
  EXPECT_EQ(u[0], 40.0);
  EXPECT_EQ(u[1], -80.0);
  EXPECT_EQ(u[2], 30.0);
  EXPECT_EQ(u[3], -20.0);
  EXPECT_EQ(u[4], 5.0);
  for (int k = 0; k < 5; ++k) EXPECT_EQ(env.data()->ctrl[k], u[k]);
}

TEST(SimEnv, PidHoldsASetPointUnderGravity) {
  // the YAML gains have integral clamps that cover the gravity torques
  // (antiwindup on), so the error vanishes; the arm starts at rest at the set point
  Env env(TestArm({}, true));
  const std::vector<double> target = {0.5, 0.6, -0.4, 0.3, 1.0};
  ResetOptions start;
  start.qpos = target;
  env.Reset(1, start);
  StepResult r;
  for (int k = 0; k < 300; ++k) r = env.Step(ActionMode::kPosition, target);
  const mjData* d = env.data();
  for (int k = 0; k < 5; ++k) {
    EXPECT_NEAR(d->qpos[k], target[k], kHoldPositionTolerance) << "joint " << k + 1;
    EXPECT_NEAR(d->qvel[k], 0.0, kHoldVelocityTolerance) << "joint " << k + 1;
  }
  // gravity is really loading the shoulder: its held effort is not zero
  EXPECT_GT(std::abs(env.effort()[1]), 1.0);
  // and the integral term carries it (i_error * i equals the held effort minus the P term)
  const auto& s = env.pid_states()[1];
  const auto& g = env.model().controller().gains[1];
  EXPECT_NEAR(g.i * s.i_error + g.p * s.p_error, env.effort()[1], 0.05 * std::abs(env.effort()[1]));
}

TEST(SimEnv, PositionModeEffortNeverExceedsLimits) {
  Env env(TestArm());
  env.Reset(3);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-10, 10);
  const auto& joints = env.model().joints();
  for (int k = 0; k < 100; ++k) {
    // wild targets far outside the ranges (they are clamped) and large jumps
    (void)env.Step(ActionMode::kPosition, {u(rng), u(rng), u(rng), u(rng), u(rng)});
    for (int j = 0; j < 5; ++j) {
      EXPECT_GE(env.effort()[j], joints[j].effort_low);
      EXPECT_LE(env.effort()[j], joints[j].effort_high);
    }
  }
}

TEST(SimEnv, ControllerUpdateMatchesAHandComputationInsideTheEnv) {
  // one env step = 20 substeps; with one substep, the applied effort is exactly the PID of the
  // state before the step: p*e + clamp(i*dt*e) + d*e/dt, clamped to the effort limit
  EnvConfig c;
  c.control_period = c.timestep;
  Env env(TestArm(c, true));
  env.Reset(1);
  const double target = 0.01;
  (void)env.Step(ActionMode::kPosition, {0, 0, 0, target, 0});
  const PidGains& g = env.model().controller().gains[3];  // p 90, i 40, d 4, clamp 8, antiwindup
  const double e = target, dt = c.timestep;
  const double i_error = std::clamp(dt * e, -8 / 40.0, 8 / 40.0);
  const double expected = std::clamp(g.p * e + g.i * i_error + g.d * e / dt, -20.0, 20.0);
  EXPECT_NEAR(env.effort()[3], expected, 1e-12);
  EXPECT_EQ(env.data()->ctrl[3], env.effort()[3]);
}

TEST(SimEnv, EpisodesTruncateAndAutoreset) {
  EnvConfig c;
  c.max_episode_steps = 3;
  Env env(TestArm(c));
  env.Reset(11);
  const auto fresh = env.Observe();
  StepResult r = env.Step(ActionMode::kTorque, {1, 1, 1, 1, 1});
  EXPECT_EQ(r.step_type, StepType::kMid);
  EXPECT_EQ(r.discount, 1.0);
  r = env.Step(ActionMode::kTorque, {1, 1, 1, 1, 1});
  EXPECT_EQ(r.step_type, StepType::kMid);
  r = env.Step(ActionMode::kTorque, {1, 1, 1, 1, 1});
  EXPECT_EQ(r.step_type, StepType::kLast);
  EXPECT_TRUE(r.truncated);
  EXPECT_FALSE(r.terminated);
  EXPECT_EQ(r.discount, 1.0);
  EXPECT_TRUE(env.episode_over());
  // the next step is the reset: FIRST, reward 0, the action ignored
  r = env.Step(ActionMode::kTorque, {5, 5, 5, 5, 5});
  EXPECT_EQ(r.step_type, StepType::kFirst);
  EXPECT_EQ(r.reward, 0.0);
  EXPECT_EQ(env.episode_step(), 0);
  EXPECT_EQ(env.episodes(), 2);
  EXPECT_EQ(env.Observe(), fresh);  // no reset noise: the same initial state
  // an invalid action is still rejected at an autoreset
  (void)env.Step(ActionMode::kTorque, Zeros(5));
  (void)env.Step(ActionMode::kTorque, Zeros(5));
  (void)env.Step(ActionMode::kTorque, Zeros(5));
  EXPECT_THROW((void)env.Step(ActionMode::kTorque, {NAN, 0, 0, 0, 0}), StatusError);
  EXPECT_TRUE(env.episode_over());
}

// (env, steps, seed) => observations of `steps` random torque + position steps from a reset
std::vector<std::vector<double>> Rollout(Env* env, uint64_t seed, int steps) {
  std::vector<std::vector<double>> out;
  env->Reset(seed);
  std::mt19937_64 rng(seed + 99);
  std::uniform_real_distribution<double> u(-1, 1);
  out.push_back(env->Observe());
  for (int k = 0; k < steps; ++k) {
    const ActionMode mode = k % 3 == 2 ? ActionMode::kTorque : ActionMode::kPosition;
    const double scale = mode == ActionMode::kTorque ? 30 : 1.5;
    std::vector<double> a(5);
    for (double& x : a) x = scale * u(rng);
    (void)env->Step(mode, a);
    out.push_back(env->Observe());
  }
  return out;
}

TEST(SimEnv, SameSeedSameTrajectory) {
  EnvConfig c;
  c.reset_noise = 0.3;
  auto arm = TestArm(c);
  Env a(arm), b(arm);
  const auto ta = Rollout(&a, 42, 60);
  const auto tb = Rollout(&b, 42, 60);
  EXPECT_EQ(ta, tb);
  // a different seed gives a different start
  Env e(arm);
  EXPECT_NE(Rollout(&e, 43, 1)[0], ta[0]);
}

// mj_kinematics after a step runs only when positions are read: observing every step, or only
// at the end, gives bit-identical observations, equal to an eager mj_kinematics on the state
TEST(SimEnv, LazyKinematicsObservationsAreBitIdentical) {
  EnvConfig c;
  c.reset_noise = 0.3;
  auto arm = TestArm(c);
  Env every(arm), last(arm);
  every.Reset(5);
  last.Reset(5);
  std::vector<double> action(arm->nu(), 0.0);
  for (int k = 0; k < 30; ++k) {
    for (int i = 0; i < arm->nu(); ++i) action[i] = 0.2 * std::sin(0.3 * k + i);
    every.Step(ActionMode::kPosition, action);
    last.Step(ActionMode::kPosition, action);
    (void)every.Observe();
  }
  const std::vector<double> o = last.Observe();
  EXPECT_EQ(every.Observe(), o);
  // an eager refresh of the same state on fresh data
  DataPtr d = MakeData(arm->mj());
  std::copy(last.data()->qpos, last.data()->qpos + arm->nq(), d->qpos);
  mj_kinematics(arm->mj(), d.get());
  const ObservationField* ee = arm->observation_spec().Find("ee_pos");
  ASSERT_NE(ee, nullptr);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(o[ee->offset + i], d->site_xpos[3 * arm->site_id() + i]);
  }
}

TEST(SimEnv, DivergenceIsFlaggedAndTheNextResetIsFresh) {
  // no effort limits: a huge torque blows the physics up (1e9: bad qacc; 1e30: MuJoCo refuses
  // the ctrl itself)
  const std::string xml =
      TestArmXml("ctrlrange=\"-40 40\" ctrllimited=\"true\"", "ctrllimited=\"false\"");
  auto arm = ArmModel::FromStrings(xml, "", {});
  Env env(arm);
  for (double huge : {1e9, 1e30}) {
    env.Reset(5);
    (void)env.Step(ActionMode::kTorque, {1, 0, 0, 0, 0});
    const StepResult r = env.Step(ActionMode::kTorque, {huge, 0, 0, 0, 0});
    EXPECT_TRUE(r.diverged) << huge;
    EXPECT_TRUE(r.truncated);
    EXPECT_EQ(r.step_type, StepType::kLast);
    EXPECT_TRUE(std::isfinite(r.reward));
    for (double v : env.Observe()) EXPECT_TRUE(std::isfinite(v));
  }
  // a reset after divergence is bit-identical to a fresh env's reset, and so is what follows
  Env fresh(arm);
  env.Reset(9);
  fresh.Reset(9);
  EXPECT_TRUE(Snap(env) == Snap(fresh));
  EXPECT_EQ(Rollout(&env, 9, 30), Rollout(&fresh, 9, 30));
}

TEST(SimEnv, HundredTimesTimestepIsFlagged) {
  // 0.1 s physics steps under stiff PID gains and no effort limits: unstable
  EnvConfig c;
  c.timestep = 0.1;
  c.control_period = 0.1;
  const std::string xml =
      TestArmXml("ctrlrange=\"-80 80\" ctrllimited=\"true\"", "ctrllimited=\"false\"");
  auto arm = ArmModel::FromStrings(xml, "", c);
  Env env(arm);
  env.Reset(5);
  bool diverged = false;
  for (int k = 0; k < 200 && !diverged; ++k) {
    const StepResult r = env.Step(ActionMode::kPosition, {1, 1.5, -1, 1, 2});
    diverged = r.diverged;
    EXPECT_TRUE(std::isfinite(r.reward));
  }
  EXPECT_TRUE(diverged);
  for (double v : env.Observe()) EXPECT_TRUE(std::isfinite(v));
  Env fresh(arm);
  env.Reset(2);
  fresh.Reset(2);
  EXPECT_TRUE(Snap(env) == Snap(fresh));
}

TEST(SimEnv, RandomPolicyObservationsStayInsideTheSpec) {
  for (const char* kind : {"none", "reach"}) {
    EnvConfig c;
    c.task.name = kind;
    c.max_episode_steps = 40;
    c.reset_noise = 0.5;
    auto arm = TestArm(c);
    Env env(arm);
    env.Reset(123);
    std::mt19937_64 rng(77);
    std::uniform_real_distribution<double> u(0, 1);
    const ObservationSpec& spec = arm->observation_spec();
    std::vector<double> obs(spec.size);
    for (int k = 0; k < 200; ++k) {
      const ActionMode mode = (k / 40) % 2 ? ActionMode::kTorque : ActionMode::kPosition;
      const ActionSpec& as = arm->action_spec(mode);
      std::vector<double> a(as.size);
      for (int j = 0; j < as.size; ++j) {
        const double lo = std::isfinite(as.low[j]) ? as.low[j] : -M_PI;
        const double hi = std::isfinite(as.high[j]) ? as.high[j] : M_PI;
        a[j] = lo + (hi - lo) * u(rng);
      }
      const StepResult r = env.Step(mode, a);
      EXPECT_TRUE(std::isfinite(r.reward));
      env.Observe(obs.data());
      for (const auto& f : spec.fields) {
        for (int i = 0; i < f.size; ++i) {
          const double v = obs[f.offset + i];
          EXPECT_TRUE(std::isfinite(v)) << f.name << "[" << i << "]";
          EXPECT_GE(v, f.low[i]) << f.name << "[" << i << "] step " << k;
          EXPECT_LE(v, f.high[i]) << f.name << "[" << i << "] step " << k;
        }
      }
    }
  }
}

}  // namespace
}  // namespace armenv::sim
