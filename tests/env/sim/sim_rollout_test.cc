// Rollouts: the HDF5 layout read back through the HDF5 C API, identical data for any --envs and
// --threads, and the step sequence settling under the PID; shards merged equal to one process
// in every format; replayed actions reproduce the observations bit for bit; policy processes;
// camera images (chunked, gzip, the reach target drawn).
#include "env/sim/rollout.h"

#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "env/render/renderer.h"
#include "env/sim/dataset.h"
#include "env/sim/policy_process.h"
#include "tests/env/sim/sim_test_util.h"

namespace armenv::sim {
namespace {

// a joint has settled on its step when it is this close to the final reference, rad
constexpr double kSettleTolerance = 5e-3;

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "/" + name + "_" + std::to_string(getpid()) + ".h5";
}

// (file, dataset path) => its values as doubles and its dims
std::vector<double> ReadDoubles(hid_t file, const std::string& path, std::vector<hsize_t>* dims) {
  hid_t set = H5Dopen2(file, path.c_str(), H5P_DEFAULT);
  EXPECT_GE(set, 0) << path;
  if (set < 0) return {};
  hid_t space = H5Dget_space(set);
  const int rank = H5Sget_simple_extent_ndims(space);
  dims->assign(rank, 0);
  H5Sget_simple_extent_dims(space, dims->data(), nullptr);
  hsize_t n = 1;
  for (hsize_t d : *dims) n *= d;
  std::vector<double> v(n);
  if (n > 0) {
    EXPECT_GE(H5Dread(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), 0);
  }
  H5Sclose(space);
  H5Dclose(set);
  return v;
}

uint64_t ReadSeedAttribute(hid_t file, const std::string& object) {
  uint64_t seed = 0;
  hid_t attr = H5Aopen_by_name(file, object.c_str(), "seed", H5P_DEFAULT, H5P_DEFAULT);
  EXPECT_GE(attr, 0);
  EXPECT_GE(H5Aread(attr, H5T_NATIVE_UINT64, &seed), 0);
  H5Aclose(attr);
  return seed;
}

RolloutOptions Options(int envs, int threads, RolloutPolicy policy, const std::string& out) {
  RolloutOptions o;
  o.envs = envs;
  o.threads = threads;
  o.episodes = 5;
  o.policy = policy;
  o.seed = 31;
  o.out = out;
  return o;
}

TEST(SimRollout, LayoutAndSameDataForAnyEnvsAndThreads) {
  EnvConfig c;
  c.max_episode_steps = 20;
  c.reset_noise = 0.2;
  c.task.kind = TaskKind::kReach;
  auto arm = testing::TestArm(c);
  const std::string a = TempPath("rollout_a"), b = TempPath("rollout_b");
  const RolloutSummary sa = RunRollout(arm, Options(1, 1, RolloutPolicy::kRandom, a));
  const RolloutSummary sb = RunRollout(arm, Options(3, 2, RolloutPolicy::kRandom, b));
  EXPECT_EQ(sa.episodes, 5);
  EXPECT_EQ(sa.env_steps, sb.env_steps);
  EXPECT_EQ(sa.physics_steps, sa.env_steps * 20);
  hid_t fa = H5Fopen(a.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  hid_t fb = H5Fopen(b.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(fa, 0);
  ASSERT_GE(fb, 0);
  EXPECT_EQ(ReadSeedAttribute(fa, "/"), 31u);
  for (int e = 0; e < 5; ++e) {
    char group[32];
    std::snprintf(group, sizeof(group), "/episode_%06d", e);
    EXPECT_EQ(ReadSeedAttribute(fa, group), DeriveEnvSeed(31, e));
    for (const char* name :
         {"observations", "actions", "rewards", "terminated", "truncated", "diverged"}) {
      std::vector<hsize_t> da, db;
      const auto va = ReadDoubles(fa, std::string(group) + "/" + name, &da);
      const auto vb = ReadDoubles(fb, std::string(group) + "/" + name, &db);
      EXPECT_EQ(va, vb) << group << "/" << name;
      EXPECT_EQ(da, db);
      ASSERT_FALSE(da.empty());
      // T steps (observations T+1)
      const hsize_t steps = std::string(name) == "observations" ? da[0] - 1 : da[0];
      EXPECT_GE(steps, 1u);
      EXPECT_LE(steps, 20u);
      if (std::string(name) == "observations") {
        EXPECT_EQ(da[1], static_cast<hsize_t>(arm->observation_spec().size));
      }
      if (std::string(name) == "actions") {
        EXPECT_EQ(da[1], 5u);
      }
    }
  }
  H5Fclose(fa);
  H5Fclose(fb);
  std::remove(a.c_str());
  std::remove(b.c_str());
}

TEST(SimRollout, StepSequenceSettlesOnEveryJoint) {
  EnvConfig probe;
  auto base = testing::TestArm(probe);
  EnvConfig c;
  c.task.kind = TaskKind::kTrack;
  c.task.steps = DefaultStepSequence(*base);
  c.max_episode_steps = 500;  // 10 s; the last step is at 6.5 s
  auto arm = testing::TestArm(c);
  Env env(arm);
  env.Reset(1);
  const ObservationField* target = arm->observation_spec().Find("target");
  std::vector<double> obs = env.Observe(), action(5);
  StepResult r;
  do {
    std::copy(obs.begin() + target->offset, obs.begin() + target->offset + 5, action.begin());
    r = env.Step(ActionMode::kPosition, action);
    obs = env.Observe();
  } while (r.step_type != StepType::kLast);
  EXPECT_FALSE(r.diverged);
  const std::vector<double>& final_q = c.task.steps.back().q;
  for (int k = 0; k < 5; ++k) {
    EXPECT_NEAR(obs[k], final_q[k], kSettleTolerance) << "joint " << k + 1;
    EXPECT_NEAR(obs[5 + k], 0.0, 10 * kSettleTolerance) << "joint " << k + 1;
  }
  // joint 4 moves first, as in the paper's Chart 4
  EXPECT_EQ(c.task.steps[0].q[3], 0.5);
  EXPECT_EQ(c.task.steps[0].q[0], 0.0);
}

TEST(SimRollout, BadOptionsAreErrors) {
  auto arm = testing::TestArm();
  // pid-steps needs the track task
  EXPECT_THROW((void)RunRollout(arm, Options(1, 1, RolloutPolicy::kPidSteps, "")),
               std::invalid_argument);
  EXPECT_THROW((void)RunRollout(arm, Options(0, 1, RolloutPolicy::kZero, "")),
               std::invalid_argument);
  EXPECT_THROW((void)RunRollout(arm, Options(1, 1, RolloutPolicy::kZero, "/nonexistent/x.h5")),
               std::runtime_error);
}

// (file) => every dataset's raw bytes (read in its file type), by path
std::map<std::string, std::vector<uint8_t>> AllDatasets(const std::string& path) {
  std::map<std::string, std::vector<uint8_t>> out;
  hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  EXPECT_GE(file, 0) << path;
  if (file < 0) return out;
  auto visit = [](hid_t obj, const char* name, const H5O_info_t* info, void* data) -> herr_t {
    if (info->type != H5O_TYPE_DATASET) return 0;
    auto* m = static_cast<std::map<std::string, std::vector<uint8_t>>*>(data);
    hid_t set = H5Dopen2(obj, name, H5P_DEFAULT);
    hid_t type = H5Dget_type(set);
    hid_t space = H5Dget_space(set);
    std::vector<uint8_t> bytes(H5Sget_simple_extent_npoints(space) * H5Tget_size(type));
    if (!bytes.empty()) H5Dread(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, bytes.data());
    (*m)[name] = std::move(bytes);
    H5Sclose(space);
    H5Tclose(type);
    H5Dclose(set);
    return 0;
  };
  H5Ovisit2(file, H5_INDEX_NAME, H5_ITER_INC, visit, &out, H5O_INFO_BASIC);
  H5Fclose(file);
  return out;
}

std::string OutPath(DatasetFormat format, const std::string& name) {
  std::string p = TempPath(name);
  if (format == DatasetFormat::kMinari) p = p.substr(0, p.size() - 3);
  return p;
}

void RemoveDataset(const std::string& path) { std::filesystem::remove_all(path); }

EnvConfig ReachConfig() {
  EnvConfig c;
  c.max_episode_steps = 12;
  c.reset_noise = 0.2;
  c.task.kind = TaskKind::kReach;
  return c;
}

TEST(SimRollout, ThreeShardsMergedEqualOneProcessInEveryFormat) {
  auto arm = testing::TestArm(ReachConfig());
  for (DatasetFormat format :
       {DatasetFormat::kArmenv, DatasetFormat::kRobomimic, DatasetFormat::kMinari}) {
    SCOPED_TRACE(DatasetFormatName(format));
    RolloutOptions o = Options(2, 1, RolloutPolicy::kRandom, OutPath(format, "whole"));
    o.episodes = 7;
    o.format = format;
    (void)RunRollout(arm, o);
    std::vector<std::string> shards;
    for (int i = 0; i < 3; ++i) {
      RolloutOptions s = o;
      s.out = OutPath(format, "shard" + std::to_string(i));
      s.shard_index = i;
      s.shard_count = 3;
      s.envs = 1 + i;  // any envs per shard
      const RolloutSummary summary = RunRollout(arm, s);
      EXPECT_EQ(summary.episodes, i == 0 ? 3 : 2);
      shards.push_back(s.out);
    }
    const std::string merged = OutPath(format, "merged");
    EXPECT_EQ(MergeDatasets(merged, {shards[2], shards[0], shards[1]}), 7);
    const auto a = AllDatasets(DatasetHdf5Path(format, o.out));
    const auto b = AllDatasets(DatasetHdf5Path(format, merged));
    EXPECT_GE(a.size(), 7u * 5);
    ASSERT_EQ(a.size(), b.size());
    for (const auto& [name, bytes] : a) {
      ASSERT_TRUE(b.count(name)) << name;
      EXPECT_TRUE(b.at(name) == bytes) << name;
    }
    // a missing shard, or one given twice, is an error naming the problem
    EXPECT_THROW(MergeDatasets(OutPath(format, "bad"), {shards[0], shards[1]}),
                 std::invalid_argument);
    EXPECT_THROW(MergeDatasets(OutPath(format, "bad"), {shards[0], shards[1], shards[1]}),
                 std::invalid_argument);
    for (const auto& p : shards) RemoveDataset(p);
    RemoveDataset(o.out);
    RemoveDataset(merged);
    RemoveDataset(OutPath(format, "bad"));
  }
}

TEST(SimRollout, ReplayedActionsReproduceObservationsBitForBit) {
  auto arm = testing::TestArm(ReachConfig(), true);
  for (DatasetFormat format : {DatasetFormat::kArmenv, DatasetFormat::kMinari}) {
    SCOPED_TRACE(DatasetFormatName(format));
    RolloutOptions o = Options(2, 2, RolloutPolicy::kRandom, OutPath(format, "recorded"));
    o.format = format;
    (void)RunRollout(arm, o);
    RolloutOptions r = Options(3, 1, RolloutPolicy::kExternal, TempPath("replayed"));
    r.external = std::make_shared<ActionFilePolicy>(o.out, arm->nu());
    EXPECT_EQ(r.external->mode(), ActionMode::kTorque);
    (void)RunRollout(arm, r);
    hid_t fa = H5Fopen(DatasetHdf5Path(format, o.out).c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    hid_t fb = H5Fopen(r.out.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    ASSERT_GE(fa, 0);
    ASSERT_GE(fb, 0);
    for (int e = 0; e < 5; ++e) {
      char a[32], b[32];
      std::snprintf(a, sizeof(a),
                    format == DatasetFormat::kMinari ? "/episode_%d" : "/episode_%06d", e);
      std::snprintf(b, sizeof(b), "/episode_%06d", e);
      std::vector<hsize_t> da, db;
      const auto oa = ReadDoubles(fa, std::string(a) + "/observations", &da);
      const auto ob = ReadDoubles(fb, std::string(b) + "/observations", &db);
      EXPECT_EQ(oa, ob) << "episode " << e;
      EXPECT_EQ(da, db);
      EXPECT_EQ(ReadDoubles(fa, std::string(a) + "/actions", &da),
                ReadDoubles(fb, std::string(b) + "/actions", &db));
    }
    H5Fclose(fa);
    H5Fclose(fb);
    // a longer episode than was recorded: an error, not made-up actions
    EnvConfig longer = ReachConfig();
    longer.max_episode_steps = 30;
    longer.task.success_threshold = 0;
    RolloutOptions l = Options(1, 1, RolloutPolicy::kExternal, "");
    l.external = std::make_shared<ActionFilePolicy>(o.out, arm->nu());
    EXPECT_THROW((void)RunRollout(testing::TestArm(longer, true), l), std::runtime_error);
    RemoveDataset(o.out);
    std::remove(r.out.c_str());
  }
  EXPECT_THROW(ActionFilePolicy("/nonexistent/a.h5", 5), std::invalid_argument);
}

// the policy process needs Debian's python3 with numpy
bool HavePython() { return std::system("/usr/bin/python3 -c 'import numpy' >/dev/null 2>&1") == 0; }

TEST(SimRollout, PolicyProcessActsThroughThePipe) {
  if (!HavePython()) GTEST_SKIP() << "/usr/bin/python3 with numpy missing";
  auto arm = testing::TestArm(ReachConfig(), true);
  const std::string policies = testing::SourcePath("scripts/agents/rollout_policies.py");
  // damped: torque = -gain * qvel of the observation it was given
  RolloutOptions o = Options(2, 1, RolloutPolicy::kExternal, TempPath("damped"));
  o.external = std::make_shared<PolicyProcess>(policies + ":damped", "3", *arm, o.seed);
  EXPECT_EQ(o.external->mode(), ActionMode::kTorque);
  (void)RunRollout(arm, o);
  hid_t f = H5Fopen(o.out.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  const ObservationField* qvel = arm->observation_spec().Find("qvel");
  for (int e = 0; e < 5; ++e) {
    char g[32];
    std::snprintf(g, sizeof(g), "/episode_%06d", e);
    std::vector<hsize_t> dobs, dact;
    const auto obs = ReadDoubles(f, std::string(g) + "/observations", &dobs);
    const auto act = ReadDoubles(f, std::string(g) + "/actions", &dact);
    ASSERT_EQ(dact.size(), 2u);
    for (hsize_t t = 0; t < dact[0]; ++t) {
      for (int k = 0; k < 5; ++k) {
        EXPECT_EQ(act[t * 5 + k], -3 * obs[t * dobs[1] + qvel->offset + k]) << e << " " << t;
      }
    }
  }
  H5Fclose(f);
  std::remove(o.out.c_str());
  // hold: position mode, the reset pose
  auto hold = std::make_shared<PolicyProcess>(policies + ":hold", "", *arm, 0);
  EXPECT_EQ(hold->mode(), ActionMode::kPosition);
  // failures name the problem
  EXPECT_THROW(PolicyProcess(policies + ":no_such_policy", "", *arm, 0), std::runtime_error);
  EXPECT_THROW(PolicyProcess("no_such_module_xyz:f", "", *arm, 0), std::runtime_error);
}

TEST(SimRollout, CameraImagesChunkedCompressedWithTheTarget) {
  std::unique_ptr<render::Renderer> probe;
  auto arm = testing::TestArm(ReachConfig());
  if (!render::Renderer::Create(arm->mj(), render::ObservationRenderOptions(8, 8), &probe).ok()) {
    GTEST_SKIP() << "no EGL rendering here";
  }
  probe.reset();
  constexpr int kW = 48, kH = 40;
  RolloutOptions o = Options(2, 1, RolloutPolicy::kRandom, TempPath("camera"));
  o.episodes = 2;
  o.camera_width = kW;
  o.camera_height = kH;
  const RolloutSummary s = RunRollout(arm, o);
  EXPECT_GT(s.render_seconds, 0);
  hid_t f = H5Fopen(o.out.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  hid_t set = H5Dopen2(f, "/episode_000000/images", H5P_DEFAULT);
  ASSERT_GE(set, 0);
  hid_t space = H5Dget_space(set);
  hsize_t dims[4];
  ASSERT_EQ(H5Sget_simple_extent_ndims(space), 4);
  H5Sget_simple_extent_dims(space, dims, nullptr);
  std::vector<hsize_t> dobs;
  (void)ReadDoubles(f, "/episode_000000/observations", &dobs);
  EXPECT_EQ(dims[0], dobs[0]);  // one image per observation
  EXPECT_EQ(dims[1], static_cast<hsize_t>(kH));
  EXPECT_EQ(dims[2], static_cast<hsize_t>(kW));
  EXPECT_EQ(dims[3], 3u);
  // one chunk per image, gzip
  hid_t dcpl = H5Dget_create_plist(set);
  hsize_t chunk[4];
  ASSERT_EQ(H5Pget_chunk(dcpl, 4, chunk), 4);
  EXPECT_EQ(chunk[0], 1u);
  EXPECT_EQ(chunk[1], static_cast<hsize_t>(kH));
  EXPECT_GT(H5Pget_filter_by_id2(dcpl, H5Z_FILTER_DEFLATE, nullptr, nullptr, nullptr, 0, nullptr,
                                 nullptr),
            -1);
  std::vector<uint8_t> images(dims[0] * kH * kW * 3);
  ASSERT_GE(H5Dread(set, H5T_NATIVE_UINT8, H5S_ALL, H5S_ALL, H5P_DEFAULT, images.data()), 0);
  H5Pclose(dcpl);
  H5Sclose(space);
  H5Dclose(set);
  H5Fclose(f);
  // the target marker: saturated red pixels, which the arm and the floor do not have (over the
  // episode: the arm may hide it in some frames)
  size_t red = 0;
  for (size_t i = 0; i < images.size(); i += 3) {
    red += images[i] > 150 && images[i + 1] < 90 && images[i + 2] < 90;
  }
  EXPECT_GT(red, 0u);
  // the arm moves: the last image differs from the first
  EXPECT_FALSE(
      std::equal(images.begin(), images.begin() + kW * kH * 3, images.end() - kW * kH * 3));
  std::remove(o.out.c_str());
  // size limits
  o.camera_width = kMaxDatasetImageSide + 1;
  EXPECT_THROW((void)RunRollout(arm, o), std::invalid_argument);
}

TEST(SimRollout, BadShardsAreErrors) {
  auto arm = testing::TestArm();
  RolloutOptions o = Options(1, 1, RolloutPolicy::kZero, "");
  o.shard_index = 3;
  o.shard_count = 3;
  EXPECT_THROW((void)RunRollout(arm, o), std::invalid_argument);
  o.shard_index = 0;
  o.shard_count = 0;
  EXPECT_THROW((void)RunRollout(arm, o), std::invalid_argument);
  EXPECT_THROW(MergeDatasets(TempPath("m"), {"/nonexistent/s.h5"}), std::invalid_argument);
}

}  // namespace
}  // namespace armenv::sim
