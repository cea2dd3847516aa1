// Batch: bit-identical results for any thread count, batch size and order; all-or-nothing
// validation of requests.
#include "env/sim/batch.h"

#include <gtest/gtest.h>

#include <random>

#include "tests/env/sim/sim_test_util.h"

namespace armenv::sim {
namespace {

using testing::Snap;
using testing::Snapshot;

std::shared_ptr<const ArmModel> NoisyReachArm() {
  EnvConfig c;
  c.reset_noise = 0.4;
  c.max_episode_steps = 7;  // several autoresets inside the runs below
  c.task.name = "reach";
  return testing::TestArm(c);
}

// (step k, env id) => a deterministic action, position on even steps, torque on odd ones
std::vector<double> ActionFor(int k, int id, ActionMode* mode) {
  *mode = k % 2 ? ActionMode::kTorque : ActionMode::kPosition;
  std::mt19937_64 rng(1000 * k + id);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<double> a(5);
  for (double& x : a) x = (*mode == ActionMode::kTorque ? 25 : 1.2) * u(rng);
  return a;
}

struct Trace {
  std::vector<double> obs;
  std::vector<double> rewards;
  std::vector<int> flags;
  bool operator==(const Trace& o) const {
    return obs == o.obs && rewards == o.rewards && flags == o.flags;
  }
};

void Record(const StepResult& r, const double* obs, int obs_size, Trace* t) {
  t->obs.insert(t->obs.end(), obs, obs + obs_size);
  t->rewards.push_back(r.reward);
  t->rewards.push_back(r.discount);
  t->flags.push_back(static_cast<int>(r.step_type) | r.terminated << 2 | r.truncated << 3 |
                     r.diverged << 4 | r.success << 5);
}

// (threads, envs, steps, seed) => per-env traces of a batch run
std::vector<Trace> RunBatch(int threads, int num_envs, int steps, uint64_t seed) {
  Batch batch(NoisyReachArm(), num_envs, threads);
  batch.ResetAll(seed);
  const int obs_size = batch.observation_size();
  std::vector<Trace> traces(num_envs);
  std::vector<double> actions(num_envs * 5), obs(num_envs * obs_size);
  std::vector<StepResult> results(num_envs);
  for (int k = 0; k < steps; ++k) {
    ActionMode mode = ActionMode::kTorque;
    for (int i = 0; i < num_envs; ++i) {
      const auto a = ActionFor(k, i, &mode);
      std::copy(a.begin(), a.end(), actions.begin() + 5 * i);
    }
    batch.StepAll(mode, actions.data(), results.data(), obs.data());
    for (int i = 0; i < num_envs; ++i) Record(results[i], &obs[i * obs_size], obs_size, &traces[i]);
  }
  return traces;
}

TEST(SimBatch, OneThreadAndTwoThreadsAreBitIdentical) {
  const auto one = RunBatch(1, 6, 25, 2024);
  const auto two = RunBatch(2, 6, 25, 2024);
  ASSERT_EQ(one.size(), two.size());
  for (size_t i = 0; i < one.size(); ++i) EXPECT_TRUE(one[i] == two[i]) << "env " << i;
  // seeds really differ between envs
  EXPECT_FALSE(one[0] == one[1]);
}

TEST(SimBatch, BatchEqualsSingleEnvsAndAnyBatchSize) {
  const int steps = 25;
  const auto batch = RunBatch(2, 5, steps, 77);
  auto arm = NoisyReachArm();
  for (int i = 0; i < 5; ++i) {
    Env env(arm);
    env.Reset(DeriveEnvSeed(77, i));
    Trace t;
    for (int k = 0; k < steps; ++k) {
      ActionMode mode;
      const auto a = ActionFor(k, i, &mode);
      const StepResult r = env.Step(mode, a);
      const auto obs = env.Observe();
      Record(r, obs.data(), env.observation_size(), &t);
    }
    EXPECT_TRUE(t == batch[i]) << "env " << i;
  }
  // a bigger batch: its first envs are the same envs
  const auto bigger = RunBatch(2, 8, steps, 77);
  for (int i = 0; i < 5; ++i) EXPECT_TRUE(bigger[i] == batch[i]) << "env " << i;
}

TEST(SimBatch, OrderAndSplitOfRequestsDoNotMatter) {
  const int steps = 12;
  const auto reference = RunBatch(1, 4, steps, 5);
  Batch batch(NoisyReachArm(), 4, 2);
  batch.ResetAll(5);
  const int obs_size = batch.observation_size();
  std::vector<Trace> traces(4);
  for (int k = 0; k < steps; ++k) {
    // reversed order, in two requests: {3, 1} then {2, 0}
    for (const std::vector<int>& ids : {std::vector<int>{3, 1}, std::vector<int>{2, 0}}) {
      std::vector<double> actions;
      ActionMode mode;
      for (int id : ids) {
        const auto a = ActionFor(k, id, &mode);
        actions.insert(actions.end(), a.begin(), a.end());
      }
      std::vector<StepResult> results(ids.size());
      std::vector<double> obs(ids.size() * obs_size);
      batch.Step(ids.data(), static_cast<int>(ids.size()), mode, actions.data(),
                 static_cast<int>(actions.size()), results.data(), obs.data());
      for (size_t r = 0; r < ids.size(); ++r) {
        Record(results[r], &obs[r * obs_size], obs_size, &traces[ids[r]]);
      }
    }
  }
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(traces[i] == reference[i]) << "env " << i;
}

std::vector<Snapshot> SnapAll(const Batch& b) {
  std::vector<Snapshot> s;
  for (int i = 0; i < b.num_envs(); ++i) s.push_back(Snap(b.env(i)));
  return s;
}

TEST(SimBatch, BadRequestsChangeNothing) {
  Batch batch(NoisyReachArm(), 4, 2);
  // env 3 is never reset
  const int first3[] = {0, 1, 2};
  const uint64_t seeds[] = {1, 2, 3};
  batch.Reset(first3, 3, seeds, nullptr, nullptr);
  std::vector<double> good(4 * 5, 0.1);
  std::vector<StepResult> results(4);
  const auto before = SnapAll(batch);
  auto expect_code = [&](StatusCode code, auto&& fn) {
    try {
      fn();
      ADD_FAILURE() << "request accepted";
    } catch (const StatusError& e) {
      EXPECT_EQ(e.code(), code) << e.what();
    }
    EXPECT_TRUE(before == SnapAll(batch));
  };
  const int unknown[] = {0, 9};
  expect_code(StatusCode::kNotFound, [&] {
    batch.Step(unknown, 2, ActionMode::kTorque, good.data(), 10, results.data(), nullptr);
  });
  const int negative[] = {-1};
  expect_code(StatusCode::kNotFound, [&] {
    batch.Step(negative, 1, ActionMode::kTorque, good.data(), 5, results.data(), nullptr);
  });
  const int twice[] = {1, 2, 1};
  expect_code(StatusCode::kInvalidArgument, [&] {
    batch.Step(twice, 3, ActionMode::kTorque, good.data(), 15, results.data(), nullptr);
  });
  // wrong length
  expect_code(StatusCode::kInvalidArgument, [&] {
    batch.Step(first3, 3, ActionMode::kTorque, good.data(), 14, results.data(), nullptr);
  });
  // NaN in the last env's action: the first two are not stepped either
  std::vector<double> bad = good;
  bad[2 * 5 + 3] = NAN;
  expect_code(StatusCode::kInvalidArgument, [&] {
    batch.Step(first3, 3, ActionMode::kPosition, bad.data(), 15, results.data(), nullptr);
  });
  // one env never reset
  const int all[] = {0, 1, 2, 3};
  expect_code(StatusCode::kFailedPrecondition, [&] {
    batch.Step(all, 4, ActionMode::kTorque, good.data(), 20, results.data(), nullptr);
  });
  // reset options wrong for one env: nobody is reset
  std::vector<ResetOptions> options(3);
  options[2].qpos = {1, 2, 3};
  expect_code(StatusCode::kInvalidArgument,
              [&] { batch.Reset(first3, 3, seeds, options.data(), nullptr); });
  // observe with a bad id
  std::vector<double> obs(4 * batch.observation_size());
  expect_code(StatusCode::kNotFound, [&] { batch.Observe(unknown, 2, obs.data()); });
  // and the next valid request works
  EXPECT_NO_THROW(
      batch.Step(first3, 3, ActionMode::kTorque, good.data(), 15, results.data(), obs.data()));
  EXPECT_EQ(batch.env(0).episode_step(), 1);
}

}  // namespace
}  // namespace armenv::sim
