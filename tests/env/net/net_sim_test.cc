// The server on the real env (SimBackend over env/sim's Batch) over memq://: the protocol
// returns exactly what the Batch computes in process, lossy transports change nothing, and the
// env's own errors come back as status codes. Runs the paper arm when its MJCF exists,
// otherwise the env tests' 5-joint arm.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "env/net/client.h"
#include "env/net/server.h"
#include "env/net/sim_backend.h"
#include "env/sim/env.h"
#include "env/sim/env_config.h"

namespace armenv::net {
namespace {

// steps of the lossy comparison
constexpr int kLossySteps = 60;
constexpr int kPatientMs = 5000;

// the committed paper arm (its MJCF numerics carry the Table 6 gains)
std::string ModelPath() { return std::string(ARMENV_SOURCE_DIR) + "/mjcf/models/paper_arm5.xml"; }

std::shared_ptr<const sim::ArmModel> Arm(int max_steps = 500) {
  sim::EnvConfig config;
  config.task.name = "reach";
  config.max_episode_steps = max_steps;
  return sim::ArmModel::Load(ModelPath(), "", config);
}

TEST(NetSim, SpecMirrorsTheArmModel) {
  auto arm = Arm();
  SimBackend backend(arm, 3);
  LcmTransport lcm{"memq://"};
  Server server(&backend, &lcm, ServerOptions{"sim"});
  Client client(&lcm, ClientOptions{"sim", kPatientMs, 3});
  const auto& spec = client.Spec();
  EXPECT_EQ(static_cast<int>(spec.joint_names.size()), arm->nu());
  EXPECT_EQ(spec.obs_dim, arm->observation_spec().size);
  ASSERT_EQ(spec.observation.fields.size(), arm->observation_spec().fields.size());
  // every declared observation field with its offset, bounds and unit
  for (size_t k = 0; k < spec.observation.fields.size(); ++k) {
    const sim::ObservationField& got = spec.observation.fields[k];
    const sim::ObservationField& want = arm->observation_spec().fields[k];
    EXPECT_EQ(got.name, want.name);
    EXPECT_EQ(got.offset, want.offset);
    EXPECT_EQ(got.unit, want.unit);
    EXPECT_EQ(got.low, want.low);
    EXPECT_EQ(got.high, want.high);
  }
  EXPECT_EQ(spec.control_timestep, arm->config().control_period);
  EXPECT_EQ(spec.task, "reach");
  for (size_t j = 0; j < spec.joint_names.size(); ++j) {
    EXPECT_EQ(spec.joint_names[j], arm->joints()[j].name);
  }
  // the model's offered modes, each with its own length, bounds and unit (torque first)
  ASSERT_EQ(spec.modes.size(), arm->offered_modes().size());
  for (size_t m = 0; m < spec.modes.size(); ++m) {
    const sim::ActionSpec& a = arm->action_spec(arm->offered_modes()[m]);
    EXPECT_EQ(spec.modes[m].id, static_cast<int8_t>(arm->offered_modes()[m]));
    EXPECT_EQ(spec.modes[m].size(), a.size);
    EXPECT_EQ(spec.modes[m].unit, a.unit);
    EXPECT_EQ(spec.modes[m].low, a.low);
    EXPECT_EQ(spec.modes[m].high, a.high);
  }
  EXPECT_EQ(spec.modes[0].name, "torque");
  // the reset options as the model declares them (its task's target, its joints')
  ASSERT_EQ(spec.reset_options.size(), arm->reset_option_spec().size());
  for (size_t k = 0; k < spec.reset_options.size(); ++k) {
    EXPECT_EQ(spec.reset_options[k].name, arm->reset_option_spec()[k].name);
    EXPECT_EQ(spec.reset_options[k].unit, arm->reset_option_spec()[k].unit);
    EXPECT_EQ(spec.reset_options[k].low, arm->reset_option_spec()[k].low);
    EXPECT_EQ(spec.reset_options[k].high, arm->reset_option_spec()[k].high);
  }
  EXPECT_EQ(spec.reset_options[0].name, "target_x");
  EXPECT_EQ(spec.ee_step, arm->cartesian().ee_step);
}

// protocol results equal the in-process Batch's, bit for bit, through lost and doubled messages
TEST(NetSim, LossyProtocolMatchesInProcessBatch) {
  auto arm = Arm(25);  // short episodes: the run crosses autoresets
  SimBackend backend(arm, 2);
  sim::Batch reference(arm, 2);
  LcmTransport lcm{"memq://"};
  FaultyTransport server_side(&lcm, 0.25, 0.25, 11, "ARMENV/");
  FaultyTransport client_side(&lcm, 0.25, 0.25, 12, "ARMENV/");
  Server server(&backend, &server_side, ServerOptions{"simlossy"});
  Client client(&client_side, ClientOptions{"simlossy", 5, 200});
  const int obs_dim = arm->observation_spec().size;
  const int nu = arm->nu();

  std::vector<int32_t> ids = {1, 0};
  armenv_msgs::batch_reply_t r = client.Reset(ids, {7, 8});
  std::vector<uint64_t> seeds = {7, 8};
  std::vector<double> ref_obs(2 * obs_dim);
  reference.Reset(ids.data(), 2, seeds.data(), nullptr, ref_obs.data());
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(r.observation[i],
              std::vector<double>(&ref_obs[i * obs_dim], &ref_obs[(i + 1) * obs_dim]));
  }
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<sim::StepResult> results(2);
  int autoresets = 0;
  for (int k = 0; k < kLossySteps; ++k) {
    std::vector<std::vector<double>> a(2, std::vector<double>(nu));
    std::vector<double> flat;
    for (auto& row : a) {
      for (double& v : row) {
        v = 2 * u(rng);
        flat.push_back(v);
      }
    }
    r = client.Step(ids, kModeTorque, a);
    reference.Step(ids.data(), 2, sim::ActionMode::kTorque, flat.data(),
                   static_cast<int>(flat.size()), results.data(), ref_obs.data());
    for (int i = 0; i < 2; ++i) {
      ASSERT_EQ(r.observation[i],
                std::vector<double>(&ref_obs[i * obs_dim], &ref_obs[(i + 1) * obs_dim]))
          << "step " << k;
      ASSERT_EQ(r.reward[i], results[i].reward);
      ASSERT_EQ(r.step_type[i], static_cast<int8_t>(results[i].step_type));
      ASSERT_EQ(r.truncated[i], results[i].truncated);
      autoresets += r.step_type[i] == kStepFirst;
    }
  }
  EXPECT_GT(autoresets, 0);
  EXPECT_EQ(server.counters().env_steps, 2 * kLossySteps);
  EXPECT_GT(client.stats().retries, 5);
  EXPECT_GT(server.counters().duplicates, 5);
}

TEST(NetSim, EnvErrorsBecomeStatusCodes) {
  auto arm = Arm();
  SimBackend backend(arm, 2);
  LcmTransport lcm{"memq://"};
  Server server(&backend, &lcm, ServerOptions{"simerr"});
  Client client(&lcm, ClientOptions{"simerr", kPatientMs, 3});
  const int nu = arm->nu();
  // step before reset
  try {
    client.Step({0}, kModeTorque, {std::vector<double>(nu, 0.0)});
    ADD_FAILURE();
  } catch (const RequestError& e) {
    EXPECT_EQ(e.status(), kStatusFailedPrecondition);
  }
  client.Reset({0, 1}, {1, 2});
  const auto before = client.Observe({0, 1});
  // a half-given target option is refused by the backend, nothing changes
  EXPECT_THROW(client.Reset({0}, {}, {{"target_x", 0.1}}), RequestError);
  EXPECT_EQ(client.Observe({0, 1}).observation, before.observation);
  // a full target is applied
  if (arm->target_size() == 3) {
    auto r = client.Reset({1}, {5}, {{"target_x", 0.1}, {"target_y", 0.0}, {"target_z", 0.3}});
    const auto* f = arm->observation_spec().Find("target");
    ASSERT_NE(f, nullptr);
    EXPECT_EQ(r.observation[0][f->offset], 0.1);
    EXPECT_EQ(r.observation[0][f->offset + 2], 0.3);
  }
  // a valid step still works
  EXPECT_EQ(
      client.Step({0, 1}, kModeTorque, {std::vector<double>(nu, 0.0), std::vector<double>(nu, 0.0)})
          .status,
      kStatusOk);
}

// the server checks only the wire; what a step asks of the envs is validated once, by Batch and
// Env: each bad request gets that layer's one error (its status, the env named once, the text
// Env gives in process) and no env moves
TEST(NetSim, StepsAreValidatedOnceByTheEnvLayer) {
  auto arm = Arm();
  SimBackend backend(arm, 2);
  LcmTransport lcm{"memq://"};
  Server server(&backend, &lcm, ServerOptions{"validate"});
  Client client(&lcm, ClientOptions{"validate", kPatientMs, 3});
  const int nu = arm->nu();
  const std::vector<double> zero(nu, 0.0);
  std::vector<double> nan_action = zero;
  nan_action[nu - 1] = std::nan("");
  client.Reset({0, 1}, {1, 2});
  const auto before = client.Observe({0, 1}).observation;
  struct Case {
    const char* what;
    std::vector<int32_t> ids;
    int8_t mode;
    std::vector<std::vector<double>> actions;
    int8_t status;
    std::string message;  // the whole text after "NAME: "
  };
  const std::string last = arm->joints()[nu - 1].name;
  const std::vector<Case> cases = {
      {"unknown env id",
       {0, 2},
       kModeTorque,
       {zero, zero},
       kStatusNotFound,
       "unknown env id 2 (the batch has envs 0..1)"},
      {"negative env id",
       {-1},
       kModeTorque,
       {zero},
       kStatusNotFound,
       "unknown env id -1 (the batch has envs 0..1)"},
      {"repeated env id",
       {1, 1},
       kModeTorque,
       {zero, zero},
       kStatusInvalidArgument,
       "env id 1 appears twice"},
      {"NaN action",
       {0, 1},
       kModeTorque,
       {zero, nan_action},
       kStatusInvalidArgument,
       "env 1: action[" + std::to_string(nu - 1) + "] (" + last + ") is not finite"},
      {"unknown mode",
       {0},
       42,
       {zero},
       kStatusInvalidArgument,
       "env 0: unknown action mode 42 (known: torque=2, position=1, normalized_torque=4, "
       "normalized_position=3, ee_delta_pos=5, ee_pos=6, ee_delta_pose=7, ee_delta_cyl=8, "
       "osc_pos=9, osc_pose=10)"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    try {
      client.Step(c.ids, c.mode, c.actions);
      ADD_FAILURE() << "accepted";
    } catch (const RequestError& e) {
      EXPECT_EQ(e.status(), c.status) << e.what();
      EXPECT_EQ(std::string(e.what()), StatusName(c.status) + ": " + c.message);
    }
    EXPECT_EQ(client.Observe({0, 1}).observation, before);
  }
  EXPECT_EQ(server.counters().env_steps, 0);
  EXPECT_EQ(server.counters().errors, static_cast<int64_t>(cases.size()));
}

TEST(NetSim, UnseededResetsDifferAndRepeat) {
  auto arm = Arm();
  auto run = [&]() {
    SimBackend backend(arm, 1, 1, 99);
    LcmTransport lcm{"memq://"};
    Server server(&backend, &lcm, ServerOptions{"seeds"});
    Client client(&lcm, ClientOptions{"seeds", kPatientMs, 3});
    auto a = client.Reset({0}).observation[0];
    auto b = client.Reset({0}).observation[0];
    return std::make_pair(a, b);
  };
  auto [a1, b1] = run();
  auto [a2, b2] = run();
  EXPECT_EQ(a1, a2);
  EXPECT_EQ(b1, b2);
  // a new target per episode
  if (arm->target_size() == 3) {
    EXPECT_NE(a1, b1);
  }
}

// a reset option outside its range (a target the arm cannot reach, a position outside the
// joint's range) is INVALID_ARGUMENT and changes nothing; before, a target of 1e200 was taken
// and every later step answered INTERNAL while physics advanced
TEST(NetSim, ResetOptionsOutsideTheirRangeAreRefusedBeforeActing) {
  auto arm = Arm();
  SimBackend backend(arm, 1);
  LcmTransport lcm{"memq://"};
  Server server(&backend, &lcm, ServerOptions{"ranges"});
  Client client(&lcm, ClientOptions{"ranges", kPatientMs, 3});
  const auto& spec = client.Spec();
  client.Reset({0}, {5});
  const auto before = client.Observe({0}).observation[0];
  const std::string joint = "q_" + arm->joints()[0].name;
  std::vector<ResetOptionValues> bad = {{{joint, 100}}, {{joint, 1e308}}, {{joint, -1e308}}};
  if (arm->target_size() == 3) {
    bad.push_back({{"target_x", 1e200}, {"target_y", 1e200}, {"target_z", 1e200}});
    bad.push_back({{"target_x", 0.1}, {"target_y", 0.1}, {"target_z", 1e3}});
  }
  for (const ResetOptionValues& options : bad) {
    SCOPED_TRACE(options[0].first + "=" + std::to_string(options.back().second));
    try {
      client.Reset({0}, {}, options);
      ADD_FAILURE() << "accepted";
    } catch (const RequestError& e) {
      EXPECT_EQ(e.status(), kStatusInvalidArgument) << e.what();
    }
    EXPECT_EQ(client.Observe({0}).observation[0], before);
  }
  EXPECT_EQ(server.counters().env_resets, 1);
  // in range: accepted, and the joint starts there
  const sim::OptionDecl* option = spec.FindResetOption(joint);
  ASSERT_NE(option, nullptr);
  const double q = 0.5 * (option->low + option->high);
  const auto r = client.Reset({0}, {}, {{joint, q}});
  EXPECT_NEAR(r.observation[0][0], q, 1e-12);
  // stepping after the refused resets is normal
  EXPECT_EQ(client.Step({0}, kModeTorque, {std::vector<double>(arm->nu(), 0.0)}).status, kStatusOk);
}

// a scene over the wire (issue 25): the objects' fields are in the spec, the reset options
// object_NAME_x/_y/_z/_yaw place them (all of every object or none), and the served
// observation is the in-process env's, bit for bit
TEST(NetSim, SceneObjectsAreServedAndPlacedByResetOptions) {
  const sim::EnvConfig config = sim::ParseEnvConfigYaml(
      "scene:\n  table: {size: [0.5, 0.8], height: 0.3, position: [0.65, 0]}\n  objects:\n"
      "    - {name: cube, shape: box, size: [0.05, 0.05, 0.05], mass: 0.1,\n"
      "       region: {low: [0.5, -0.2], high: [0.8, 0.2]}}\n",
      "scene.yaml");
  auto arm = sim::ArmModel::Load(std::string(ARMENV_SOURCE_DIR) + "/tests/testdata/env_arm5.xml",
                                 "", config);
  SimBackend backend(arm, 1);
  LcmTransport lcm{"memq://"};
  Server server(&backend, &lcm, ServerOptions{"scene"});
  Client client(&lcm, ClientOptions{"scene", kPatientMs, 3});
  const auto& spec = client.Spec();
  for (const char* option :
       {"object_cube_x", "object_cube_y", "object_cube_z", "object_cube_yaw"}) {
    EXPECT_NE(spec.FindResetOption(option), nullptr) << option;
  }
  // drawn: the in-process env with the same seed
  sim::Env reference(arm);
  reference.Reset(9);
  EXPECT_EQ(client.Reset({0}, {9}).observation[0], reference.Observe());
  // placed
  const auto r = client.Reset({0}, {9},
                              {{"object_cube_x", 0.6},
                               {"object_cube_y", -0.1},
                               {"object_cube_z", 0.4},
                               {"object_cube_yaw", 0.5}});
  const int pos = arm->observation_spec().Find("object_pos")->offset;
  const int quat = arm->observation_spec().Find("object_quat")->offset;
  EXPECT_EQ(r.observation[0][pos], 0.6);
  EXPECT_EQ(r.observation[0][pos + 1], -0.1);
  EXPECT_EQ(r.observation[0][pos + 2], 0.4);
  EXPECT_NEAR(r.observation[0][quat + 3], std::sin(0.25), 1e-15);
  // a part of an object's pose: refused
  try {
    client.Reset({0}, {}, {{"object_cube_x", 0.6}});
    ADD_FAILURE() << "accepted";
  } catch (const RequestError& e) {
    EXPECT_EQ(e.status(), kStatusInvalidArgument) << e.what();
  }
}

// an unseeded reset over the protocol continues the env's stream: the episodes of an Env reset
// with the same seed and then unseeded, whatever the server did before; before any seed env i
// draws from DeriveEnvSeed(--seed, i)
TEST(NetSim, UnseededResetsContinueTheSeededStream) {
  auto arm = Arm();
  SimBackend backend(arm, 2, 1, 40);
  LcmTransport lcm{"memq://"};
  Server server(&backend, &lcm, ServerOptions{"stream"});
  Client client(&lcm, ClientOptions{"stream", kPatientMs, 3});
  sim::Env fresh(arm);
  fresh.Reset(sim::DeriveEnvSeed(40, 1));
  EXPECT_EQ(client.Reset({1}).observation[0], fresh.Observe());
  (void)client.Reset({0});
  const std::vector<double> zero(arm->nu(), 0.0);
  (void)client.Step({0}, kModeTorque, {zero});
  std::vector<std::vector<double>> got = {client.Reset({0}, {5}).observation[0]};
  for (int k = 0; k < 2; ++k) got.push_back(client.Reset({0}).observation[0]);
  sim::Env reference(arm);
  reference.Reset(5);
  std::vector<std::vector<double>> want = {reference.Observe()};
  for (int k = 0; k < 2; ++k) {
    reference.ResetUnseeded();
    want.push_back(reference.Observe());
  }
  EXPECT_EQ(got, want);
}

// the normalized modes and action_clipped over the protocol: what the in-process Env reports
TEST(NetSim, NormalizedModesAndClippingAreServed) {
  auto arm = Arm();
  ASSERT_TRUE(arm->has_gains()) << ModelPath() << " lost its gains (no position modes)";
  SimBackend backend(arm, 1);
  LcmTransport lcm{"memq://"};
  Server server(&backend, &lcm, ServerOptions{"norm"});
  Client client(&lcm, ClientOptions{"norm", kPatientMs, 3});
  sim::Env reference(arm);
  (void)client.Reset({0}, {3});
  reference.Reset(3);
  std::vector<double> a(arm->nu(), 0.5);
  a[0] = 1.5;  // clipped to 1
  for (int k = 0; k < 3; ++k) {
    const auto r = client.Step({0}, kModeNormalizedPosition, {a});
    const sim::StepResult ref = reference.Step(sim::ActionMode::kNormalizedPosition, a);
    EXPECT_EQ(r.observation[0], reference.Observe());
    EXPECT_EQ(r.reward[0], ref.reward);
    EXPECT_EQ(r.action_clipped[0], 1);
    EXPECT_TRUE(ref.action_clipped);
  }
  a[0] = 0.0;
  EXPECT_EQ(client.Step({0}, kModeNormalizedPosition, {a}).action_clipped[0], 0);
  EXPECT_EQ(client.Observe({0}).action_clipped[0], 0);
}

// (issue 26) a goal task's goals travel in the spec, and every result's success flag is the
// env's; the served sparse reward is the goal reward of the reply's own observation fields; the
// spec hash tells the reward kinds apart
TEST(NetSim, GoalSpecAndSuccessFlagsAreServed) {
  std::vector<int64_t> hashes;
  for (const char* kind : {"sparse", "dense", "task"}) {
    SCOPED_TRACE(kind);
    sim::EnvConfig config = sim::RecommendedConfig("reach", kind);
    config.max_episode_steps = 30;  // the run crosses autoresets
    // a wide success region, half the reach radius, so both outcomes occur
    const double threshold = 0.5 * sim::ArmModel::Load(ModelPath(), "", config)->reach_radius();
    config.task.params.Set("success_threshold", threshold);
    auto arm = sim::ArmModel::Load(ModelPath(), "", config);
    SimBackend backend(arm, 1);
    LcmTransport lcm{"memq://"};
    Server server(&backend, &lcm, ServerOptions{std::string("goal") + kind});
    Client client(&lcm, ClientOptions{std::string("goal") + kind, kPatientMs, 3});
    const auto& spec = client.Spec();
    EXPECT_EQ(spec.protocol_version, 6);
    EXPECT_EQ(spec.goal_achieved_field, "ee_pos");
    EXPECT_EQ(spec.goal_desired_field, "target");
    EXPECT_EQ(spec.goal_reward, kind);
    EXPECT_EQ(spec.goal_threshold, threshold);
    EXPECT_EQ(spec.goal_terminates, std::string(kind) == "task");
    hashes.push_back(spec.spec_hash);
    const sim::GoalDecl goal = arm->task().goal();
    const int ee = arm->observation_spec().Find("ee_pos")->offset;
    const int target = arm->observation_spec().Find("target")->offset;
    sim::Env reference(arm);
    EXPECT_EQ(client.Reset({0}, {4}).success[0], 0);
    reference.Reset(4);
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-1, 1);
    std::vector<double> a(arm->nu());
    int successes = 0, failures = 0;
    for (int k = 0; k < 70; ++k) {
      for (double& v : a) v = u(rng);
      const auto r = client.Step({0}, kModeNormalizedPosition, {a});
      const sim::StepResult ref = reference.Step(sim::ActionMode::kNormalizedPosition, a);
      ASSERT_EQ(r.success[0], ref.success ? 1 : 0) << "step " << k;
      ASSERT_EQ(r.reward[0], ref.reward);
      if (r.step_type[0] == kStepFirst) {
        EXPECT_EQ(r.success[0], 0);  // an autoreset row
        continue;
      }
      const double* obs = r.observation[0].data();
      if (std::string(kind) != "task") {
        ASSERT_EQ(r.reward[0],
                  sim::GoalRewardValue(goal.reward, goal.threshold, obs + ee, obs + target, 3));
      }
      (r.success[0] ? successes : failures) += 1;
    }
    EXPECT_GT(successes, 0);
    EXPECT_GT(failures, 0);
    EXPECT_EQ(client.Observe({0}).success[0], 0);
  }
  EXPECT_NE(hashes[0], hashes[1]);
  EXPECT_NE(hashes[0], hashes[2]);
}

}  // namespace
}  // namespace armenv::net
