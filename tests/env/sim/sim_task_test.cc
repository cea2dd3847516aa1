// Tasks (reach, track from steps or a file), the env config YAML, and no allocation in step.
#include <gtest/gtest.h>

#include <unistd.h>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <new>

#include "env/sim/batch.h"
#include "env/sim/env_config.h"
#include "tests/env/sim/sim_test_util.h"

// count every operator new in this test binary (MuJoCo allocates with malloc, only in
// mj_makeData; its step uses its own preallocated stack). GCC 12 flags malloc-backed operator
// new replacements as mismatched; they are not.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
static std::atomic<long> g_allocations{0};
void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace armenv::sim {
namespace {

// reward and distance computed here and by the env agree to this, (m or rad)
constexpr double kRewardTolerance = 1e-12;

TEST(SimTask, ReachRewardIsMinusDistanceMinusControlCost) {
  EnvConfig c;
  c.task.name = "reach";
  c.task.control_cost_weight = 0.01;
  c.task.params.Set("success_threshold", 0.0);  // never succeeds here
  auto arm = testing::TestArm(c);
  Env env(arm);
  env.Reset(8);
  const ObservationSpec& spec = arm->observation_spec();
  const int ee = spec.Find("ee_pos")->offset, target = spec.Find("target")->offset;
  const int effort = spec.Find("effort")->offset;
  // the target is reachable: inside the reach radius and different per seed
  const auto obs0 = env.Observe();
  double norm = 0;
  for (int i = 0; i < 3; ++i) norm += obs0[target + i] * obs0[target + i];
  EXPECT_LE(std::sqrt(norm), arm->reach_radius());
  Env other(arm);
  other.Reset(9);
  EXPECT_NE(other.Observe()[target], obs0[target]);
  for (int k = 0; k < 5; ++k) {
    const StepResult r = env.Step(ActionMode::kTorque, {3, -4, 2, 1, 0.5});
    const auto obs = env.Observe();
    double d2 = 0, cost = 0;
    for (int i = 0; i < 3; ++i) d2 += std::pow(obs[ee + i] - obs[target + i], 2);
    for (int j = 0; j < 5; ++j) {
      const auto& aj = arm->joints()[j];
      cost += std::pow(obs[effort + j] / std::max(-aj.effort_low, aj.effort_high), 2);
    }
    EXPECT_NEAR(r.reward, -std::sqrt(d2) - 0.01 * cost, kRewardTolerance);
    EXPECT_FALSE(r.success);
  }
}

TEST(SimTask, ReachSuccessTerminatesWithDiscountZero) {
  EnvConfig c;
  c.task.name = "reach";
  auto arm = testing::TestArm(c);
  Env env(arm);
  // a target at the tool's rest position: holding still succeeds at once
  Env probe(arm);
  probe.Reset(1);
  const auto obs = probe.Observe();
  const int ee = arm->observation_spec().Find("ee_pos")->offset;
  ResetOptions o;
  o.target.assign(obs.begin() + ee, obs.begin() + ee + 3);
  env.Reset(1, o);
  const StepResult r = env.Step(ActionMode::kPosition, {0, 0, 0, 0, 0});
  EXPECT_TRUE(r.success);
  EXPECT_TRUE(r.terminated);
  EXPECT_FALSE(r.truncated);
  EXPECT_EQ(r.discount, 0.0);
  EXPECT_EQ(r.step_type, StepType::kLast);
}

TEST(SimTask, TrackFollowsStepsAndTrajectoryFiles) {
  // steps: piecewise constant, the reset position before the first step
  EnvConfig c;
  c.task.name = "track";
  c.task.params.SetNode("steps",
                        StepSequenceNode({{0.1, {0.2, 0, 0, 0, 0}}, {0.2, {0.2, 0.3, 0, 0, 0}}}));
  auto arm = testing::TestArm(c);
  std::vector<double> q0(5, 0.0), q(5);
  arm->TrackReference(0.05, q0.data(), q.data());
  EXPECT_EQ(q, q0);
  arm->TrackReference(0.15, q0.data(), q.data());
  EXPECT_EQ(q, (std::vector<double>{0.2, 0, 0, 0, 0}));
  arm->TrackReference(5.0, q0.data(), q.data());
  EXPECT_EQ(q, (std::vector<double>{0.2, 0.3, 0, 0, 0}));
  // the observation's target is the reference at the current time; reward -|q - q_ref| - cost
  Env env(arm);
  env.Reset(1);
  const int target = arm->observation_spec().Find("target")->offset;
  StepResult r;
  for (int k = 0; k < 6; ++k) r = env.Step(ActionMode::kTorque, {0, 0, 0, 0, 0});
  EXPECT_EQ(env.Observe()[target], 0.2);  // t = 0.12 s
  // a trajectory file: linear interpolation, clamped to the joint range
  const std::string path = ::testing::TempDir() + "/traj_" + std::to_string(getpid()) + ".csv";
  {
    std::ofstream f(path);
    f << "t,q1,q2,q3,q4,q5\n0,0,0,0,0,0\n1,1,10,0,0,-1\n";
  }
  EnvConfig t;
  t.task.name = "track";
  t.task.params.SetText("trajectory_file", path);
  auto file_arm = testing::TestArm(t);
  file_arm->TrackReference(0.5, q0.data(), q.data());
  EXPECT_DOUBLE_EQ(q[0], 0.5);
  EXPECT_DOUBLE_EQ(q[1], 1.0);  // 5 clamped to joint2's range [-2, 2] -> row value 2, half 1
  EXPECT_DOUBLE_EQ(q[4], -0.5);
  // bad files name the line
  {
    std::ofstream f(path);
    f << "0,0,0,0,0,0\n1,1,x,0,0,0\n";
  }
  try {
    (void)testing::TestArm(t);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(":2: "), std::string::npos) << e.what();
  }
  std::remove(path.c_str());
  // track with neither steps nor a file is an error
  EnvConfig none;
  none.task.name = "track";
  EXPECT_THROW((void)testing::TestArm(none), std::invalid_argument);
}

TEST(SimTask, EnvConfigYamlRoundTripsAndNamesBadKeys) {
  EnvConfig c;
  c.timestep = 0.0005;
  c.control_period = 0.01;
  c.max_episode_steps = 77;
  c.torque_policy = TorquePolicy::kReject;
  c.reset_noise = 0.125;
  c.divergence_reward = -10;
  c.task.name = "track";
  c.task.control_cost_weight = 0.3;
  c.task.params.SetNode(
      "steps", StepSequenceNode({{0.5, {1, 2, 3, 4, 5}}, {1.5, {0.1, 0.2, 0.3, 0.4, 0.5}}}));
  const EnvConfig r = ParseEnvConfigYaml(WriteEnvConfigYaml(c));
  EXPECT_EQ(r.timestep, c.timestep);
  EXPECT_EQ(r.control_period, c.control_period);
  EXPECT_EQ(r.max_episode_steps, 77);
  EXPECT_EQ(r.torque_policy, TorquePolicy::kReject);
  EXPECT_EQ(r.reset_noise, 0.125);
  EXPECT_EQ(r.divergence_reward, -10.0);
  EXPECT_EQ(r.task.name, "track");
  EXPECT_EQ(r.task.control_cost_weight, 0.3);
  ASSERT_EQ(StepSequenceOf(r.task).size(), 2u);
  EXPECT_EQ(StepSequenceOf(r.task)[1].q, StepSequenceOf(c.task)[1].q);
  try {
    (void)ParseEnvConfigYaml("timestep: 0.001\ntask:\n  kind: reach\n  sucess_threshold: 1\n",
                             "e.yaml");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("e.yaml:4: unknown key 'task.sucess_threshold'"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW((void)ParseEnvConfigYaml("torque_policy: maybe\n"), std::invalid_argument);
  EXPECT_THROW((void)ParseEnvConfigYaml("max_episode_steps: 1.5\n"), std::invalid_argument);
}

TEST(SimTask, StepAndBatchStepDoNotAllocate) {
  EnvConfig c;
  c.task.name = "reach";
  c.max_episode_steps = 10;  // autoresets inside the counted loop
  auto arm = testing::TestArm(c);
  Env env(arm);
  // the controller hook with a lag on one joint allocates nothing either
  ControllerParams lagged = arm->controller();
  lagged.actuator_lag.assign(arm->nu(), 0.0);
  lagged.actuator_lag[2] = 0.01;
  env.SetController(lagged);
  env.Reset(1);
  std::vector<double> action = {0.1, 0.2, 0.3, 0.4, 0.5}, obs(env.observation_size());
  StepResult r;
  Batch batch(arm, 4, 2);
  batch.ResetAll(3);
  std::vector<double> actions(4 * 5, 0.2), batch_obs(4 * env.observation_size());
  std::vector<StepResult> results(4);
  // warm up (thread start-up, lazy initialisation)
  env.Step(ActionMode::kPosition, action.data(), 5, &r);
  batch.StepAll(ActionMode::kPosition, actions.data(), results.data(), batch_obs.data());
  const long before = g_allocations.load();
  for (int k = 0; k < 30; ++k) {
    env.Step(k % 2 ? ActionMode::kTorque : ActionMode::kPosition, action.data(), 5, &r);
    env.Observe(obs.data());
    batch.StepAll(ActionMode::kPosition, actions.data(), results.data(), batch_obs.data());
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
}

TEST(SimTask, ObjectTaskStepsAndAutoresetsDoNotAllocate) {
  // push, pick_place and lift on the desk arm with their recommended config (the fitted
  // scene, ee_delta_pos holding the orientation): steps, observations and autoresets (the start
  // pose and the goal draws of StartEpisode) in the counted loop
  for (const char* task : {"push", "pick_place", "lift"}) {
    SCOPED_TRACE(task);
    EnvConfig c = RecommendedConfig(task);
    auto arm = ArmModel::Load(testing::SourcePath("mjcf/models/desk_arm6_gripper.xml"), "", c);
    Env env(arm);
    env.Reset(1);
    std::vector<double> action = {0.3, -0.2, -0.5, 0.5}, obs(env.observation_size());
    StepResult r;
    env.Step(ActionMode::kEeDeltaPos, action.data(), 4, &r);  // warm up
    const long before = g_allocations.load();
    for (int k = 0; k < 120; ++k) {  // over two autoresets
      action[3] = k % 20 < 10 ? 1.0 : -1.0;
      env.Step(ActionMode::kEeDeltaPos, action.data(), 4, &r);
      env.Observe(obs.data());
    }
    EXPECT_EQ(g_allocations.load() - before, 0);
    EXPECT_GE(env.episodes(), 3);
  }
}

TEST(SimTask, SceneStepsObservationsAndPlacementsDoNotAllocate) {
  // objects on a table with contacts, their fields observed, autoresets (placements) in the loop
  const EnvConfig c = ParseEnvConfigYaml(
      "max_episode_steps: 10\nscene:\n  table: {size: [0.5, 0.8], height: 0.3, position: "
      "[0.65, 0]}\n  objects:\n    - {name: cube, shape: box, size: [0.05, 0.05, 0.05], "
      "region: {low: [0.5, -0.2], high: [0.8, 0.2], yaw: [-1, 1]}}\n"
      "    - {name: ball, shape: sphere, size: [0.03], region: {low: [0.5, -0.2], high: [0.8, "
      "0.2]}}\n",
      "scene.yaml");
  auto arm = testing::TestArm(c, true);
  Env env(arm);
  env.Reset(1);
  std::vector<double> action = {0.1, 0.2, 0.3, 0.4, 0.5}, obs(env.observation_size());
  StepResult r;
  env.Step(ActionMode::kPosition, action.data(), 5, &r);  // warm up
  const long before = g_allocations.load();
  for (int k = 0; k < 30; ++k) {
    env.Step(ActionMode::kPosition, action.data(), 5, &r);
    env.Observe(obs.data());
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
}

TEST(SimTask, CartesianStepsDoNotAllocate) {
  // the IK and the OSC (Eigen at fixed maximum sizes, MuJoCo's Jacobian into preallocated
  // buffers), switching between them and a joint mode, autoresets in the loop
  EnvConfig c;
  c.task.name = "reach";
  c.max_episode_steps = 10;
  auto arm = testing::TestArm(c, true);
  Env env(arm);
  env.Reset(1);
  const std::vector<double> move = {0.3, -0.2, 0.4}, joints = {0.1, 0.2, 0.3, 0.4, 0.5};
  StepResult r;
  const ActionMode modes[] = {ActionMode::kEeDeltaPos, ActionMode::kEePos, ActionMode::kEeDeltaCyl,
                              ActionMode::kOscPos};
  for (ActionMode m : modes) env.Step(m, move.data(), 3, &r);  // warm up
  const long before = g_allocations.load();
  for (int k = 0; k < 40; ++k) {
    if (k % 5 == 4) {
      env.Step(ActionMode::kPosition, joints.data(), 5, &r);
    } else {
      env.Step(modes[k % 4], move.data(), 3, &r);
    }
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
}

TEST(SimTask, RandomisedStepDelayAndAutoresetDoNotAllocate) {
  // every kind of draw, the action delay and the torque-speed limit, autoresets in the loop
  EnvConfig c = ParseEnvConfigYaml(R"(randomize:
  mass: {scale: {uniform: [0.8, 1.2]}}
  com: {offset: {normal: [0, 0.01]}}
  damping: {scale: {log_uniform: [0.5, 2]}}
  frictionloss: {value: {uniform: [0, 0.1]}}
  pid_d: {scale: {uniform: [0.9, 1.1]}}
  effort_limit: {scale: {uniform: [0.8, 1]}}
  gravity: {offset: {uniform: [-0.1, 0.1]}}
  actuator_lag: {value: {uniform: [0.001, 0.01]}}
  no_load_speed: {value: {uniform: [5, 10]}}
  target_region: {scale: {uniform: [0.5, 1]}}
  action_noise: {value: {uniform: [0, 0.01]}}
  observation_noise: {qvel: {uniform: [0, 0.01]}}
actuators: {action_delay: 2}
task: {kind: reach}
max_episode_steps: 5
)");
  auto arm = testing::TestArm(c);
  Env env(arm);
  env.Reset(1);
  std::vector<double> action = {0.1, 0.2, 0.3, 0.4, 0.5}, obs(env.observation_size());
  StepResult r;
  env.Step(ActionMode::kPosition, action.data(), 5, &r);
  const long before = g_allocations.load();
  for (int k = 0; k < 30; ++k) {
    env.Step(k % 3 ? ActionMode::kTorque : ActionMode::kPosition, action.data(), 5, &r);
    env.Observe(obs.data());
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_GE(env.episodes(), 5);
}

}  // namespace
}  // namespace armenv::sim
