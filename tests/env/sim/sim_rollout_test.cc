// Rollouts: the HDF5 layout read back through the HDF5 C API, identical data for any --envs and
// --threads, and the step sequence settling under the PID; shards merged equal to one process
// in every format; replayed actions reproduce the observations bit for bit; policy processes;
// camera images (chunked, gzip, the reach target drawn).
#include "env/sim/rollout.h"

#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <fcntl.h>
#include <sys/stat.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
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
  c.task.name = "reach";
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
  c.task.name = "track";
  c.task.params.SetNode("steps", StepSequenceNode(DefaultStepSequence(*base)));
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
  const std::vector<double> final_q = StepSequenceOf(c.task).back().q;
  for (int k = 0; k < 5; ++k) {
    EXPECT_NEAR(obs[k], final_q[k], kSettleTolerance) << "joint " << k + 1;
    EXPECT_NEAR(obs[5 + k], 0.0, 10 * kSettleTolerance) << "joint " << k + 1;
  }
  // joint 4 moves first, as in the paper's Chart 4
  EXPECT_EQ(StepSequenceOf(c.task)[0].q[3], 0.5);
  EXPECT_EQ(StepSequenceOf(c.task)[0].q[0], 0.0);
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
  c.task.name = "reach";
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
    longer.task.params.Set("success_threshold", 0);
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
  // a shard with no episode of the run is an error, not an empty file
  o.episodes = 4;
  o.shard_index = 7;
  o.shard_count = 10;
  o.out = TempPath("empty_shard");
  EXPECT_THROW((void)RunRollout(arm, o), std::invalid_argument);
  EXPECT_FALSE(std::filesystem::exists(o.out));
}

// ---- damaged shards, failed writers, FIFOs

namespace fs = std::filesystem;

// (dataset path) => a copy of it at `to` (a file, or minari's directory)
void CopyDataset(const std::string& from, const std::string& to) {
  fs::remove_all(to);
  fs::copy(from, to, fs::copy_options::recursive);
}

// (HDF5 file) => the file offset and size of every contiguous dataset's values
std::vector<std::pair<haddr_t, hsize_t>> RawRegions(const std::string& path) {
  std::vector<std::pair<haddr_t, hsize_t>> out;
  hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  EXPECT_GE(file, 0) << path;
  auto visit = [](hid_t obj, const char* name, const H5O_info_t* info, void* data) -> herr_t {
    if (info->type != H5O_TYPE_DATASET) return 0;
    hid_t set = H5Dopen2(obj, name, H5P_DEFAULT);
    const haddr_t at = H5Dget_offset(set);
    const hsize_t size = H5Dget_storage_size(set);
    if (at != HADDR_UNDEF && size > 0) {
      static_cast<std::vector<std::pair<haddr_t, hsize_t>>*>(data)->push_back({at, size});
    }
    H5Dclose(set);
    return 0;
  };
  H5Ovisit2(file, H5_INDEX_NAME, H5_ITER_INC, visit, &out, H5O_INFO_BASIC);
  H5Fclose(file);
  return out;
}

// (object, name, value) => the string attribute replaced, as h5py would
void SetStringAttribute(hid_t obj, const char* name, const std::string& value) {
  if (H5Aexists(obj, name) > 0) H5Adelete(obj, name);
  hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, H5T_VARIABLE);
  hid_t space = H5Screate(H5S_SCALAR);
  hid_t attr = H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
  const char* text = value.c_str();
  H5Awrite(attr, type, &text);
  H5Aclose(attr);
  H5Sclose(space);
  H5Tclose(type);
}

// the temporaries a writer leaves beside `path` (".NAME.tmp.XXXXXX"), none when it cleaned up
int TemporariesBeside(const std::string& path) {
  int n = 0;
  const fs::path p(path);
  if (!fs::is_directory(p.parent_path())) return 0;
  for (const auto& e : fs::directory_iterator(p.parent_path())) {
    n += e.path().filename().string().rfind("." + p.filename().string() + ".tmp.", 0) == 0;
  }
  return n;
}

// the damage done to the copy of a shard (HDF5 file `file`, episode group `group`)
void Damage(int kind, const std::string& file, const std::string& group, std::mt19937* rng) {
  if (kind < 8) {
    // one byte of one dataset's values flipped (bit rot)
    const auto regions = RawRegions(file);
    ASSERT_FALSE(regions.empty());
    const auto [at, size] = regions[(*rng)() % regions.size()];
    std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
    f.seekg(static_cast<std::streamoff>(at + (*rng)() % size));
    char c = 0;
    f.read(&c, 1);
    f.seekp(-1, std::ios::cur);
    c = static_cast<char>(c ^ (1 + (*rng)() % 255));
    f.write(&c, 1);
    return;
  }
  hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  hid_t g = H5Gopen2(f, group.c_str(), H5P_DEFAULT);
  if (kind == 8) {
    // a dataset gone: the observations (robomimic: obs/qpos)
    const char* name = H5Lexists(g, "obs", H5P_DEFAULT) > 0 ? "obs/qpos" : "observations";
    EXPECT_GE(H5Ldelete(g, name, H5P_DEFAULT), 0);
  } else if (kind == 9) {
    // one action value changed through HDF5 (h5py's `f[...][2, 1] += 0.001`)
    hid_t set = H5Dopen2(g, "actions", H5P_DEFAULT);
    hid_t space = H5Dget_space(set);
    const hsize_t start[2] = {2, 1}, count[2] = {1, 1};
    H5Sselect_hyperslab(space, H5S_SELECT_SET, start, nullptr, count, nullptr);
    hid_t one = H5Screate_simple(2, count, nullptr);
    double v = 0;
    H5Dread(set, H5T_NATIVE_DOUBLE, one, space, H5P_DEFAULT, &v);
    v += 1e-3;
    EXPECT_GE(H5Dwrite(set, H5T_NATIVE_DOUBLE, one, space, H5P_DEFAULT, &v), 0);
    H5Sclose(one);
    H5Sclose(space);
    H5Dclose(set);
  } else if (kind == 10) {
    // a root attribute changed: the policy's name
    SetStringAttribute(f, "policy", "zero");
  } else {
    // never finished: no root digest
    EXPECT_GE(H5Adelete(f, "digest"), 0);
  }
  H5Gclose(g);
  H5Fclose(f);
}

TEST(SimRollout, MergeRefusesEveryDamagedShard) {
  // 12 damaged copies of a shard per format (byte flips in the values, a dataset gone, a value
  // changed through HDF5, a root attribute changed, an unfinished file): every merge refused
  // with std::invalid_argument, and no OUT (nor a temporary) left behind
  auto arm = testing::TestArm(ReachConfig());
  for (DatasetFormat format :
       {DatasetFormat::kArmenv, DatasetFormat::kRobomimic, DatasetFormat::kMinari}) {
    SCOPED_TRACE(DatasetFormatName(format));
    RolloutOptions o = Options(2, 1, RolloutPolicy::kRandom, "");
    o.format = format;
    o.shard_count = 2;
    std::vector<std::string> shards;
    for (int i = 0; i < 2; ++i) {
      o.shard_index = i;
      o.out = OutPath(format, "dmg_shard" + std::to_string(i));
      (void)RunRollout(arm, o);
      shards.push_back(o.out);
    }
    const std::string merged = OutPath(format, "dmg_merged");
    ASSERT_EQ(MergeDatasets(merged, shards), 5) << "the undamaged shards merge";
    RemoveDataset(merged);
    std::mt19937 rng(7);
    int refused = 0;
    for (int kind = 0; kind < 12; ++kind) {
      SCOPED_TRACE("damage " + std::to_string(kind));
      const std::string copy = OutPath(format, "dmg_copy");
      CopyDataset(shards[1], copy);
      Damage(kind, DatasetHdf5Path(format, copy), EpisodeGroup(format, 3), &rng);
      try {
        (void)MergeDatasets(merged, {shards[0], copy});
        ADD_FAILURE() << "merged";
      } catch (const std::invalid_argument& e) {
        ++refused;
        const std::string what = e.what();
        EXPECT_NE(what.find(copy), std::string::npos) << what;
        EXPECT_EQ(what.find('\n'), std::string::npos) << what;
        if (kind == 8) {
          EXPECT_NE(what.find("is missing"), std::string::npos) << what;
        }
        if (kind == 9) {
          EXPECT_NE(what.find("does not match its digest"), std::string::npos) << what;
        }
      }
      EXPECT_FALSE(fs::exists(DatasetHdf5Path(format, merged)));
      EXPECT_EQ(TemporariesBeside(DatasetHdf5Path(format, merged)), 0);
      RemoveDataset(copy);
    }
    EXPECT_EQ(refused, 12);
    RemoveDataset(merged);
    for (const auto& p : shards) RemoveDataset(p);
  }
}

// an external policy that fails once the run reaches episode `fail_at`
class FailingPolicy : public ExternalPolicy {
 public:
  FailingPolicy(int nu, int fail_at) : nu_(nu), fail_at_(fail_at) {}
  ActionMode mode() const override { return ActionMode::kTorque; }
  std::string name() const override { return "failing"; }
  void Act(int n, const int* episodes, const int*, const double*, double* actions) override {
    for (int r = 0; r < n; ++r) {
      if (episodes[r] >= fail_at_) throw std::runtime_error("the policy failed");
    }
    std::fill(actions, actions + static_cast<size_t>(n) * nu_, 0.0);
  }

 private:
  int nu_, fail_at_;
};

TEST(SimRollout, AFailedRolloutOrMergeKeepsTheOldOutput) {
  // the output used to be truncated at once: a run that then failed destroyed the old file and
  // left a partial one. Now it is written beside and renamed over only on success.
  auto arm = testing::TestArm(ReachConfig());
  for (DatasetFormat format : {DatasetFormat::kArmenv, DatasetFormat::kMinari}) {
    SCOPED_TRACE(DatasetFormatName(format));
    RolloutOptions o = Options(1, 1, RolloutPolicy::kZero, OutPath(format, "keep"));
    o.format = format;
    o.episodes = 3;
    (void)RunRollout(arm, o);
    const std::string h5 = DatasetHdf5Path(format, o.out);
    const auto old = AllDatasets(h5);
    ASSERT_FALSE(old.empty());
    // a rollout that fails at its third episode, two already written
    RolloutOptions failing = o;
    failing.policy = RolloutPolicy::kExternal;
    failing.external = std::make_shared<FailingPolicy>(arm->nu(), 2);
    EXPECT_THROW((void)RunRollout(arm, failing), std::runtime_error);
    EXPECT_TRUE(AllDatasets(h5) == old) << "the old dataset was changed";
    EXPECT_EQ(TemporariesBeside(h5), 0);
    // a merge that fails (one shard damaged) onto the same output
    RolloutOptions s = o;
    s.shard_count = 2;
    std::vector<std::string> shards;
    for (int i = 0; i < 2; ++i) {
      s.shard_index = i;
      s.out = OutPath(format, "keep_shard" + std::to_string(i));
      (void)RunRollout(arm, s);
      shards.push_back(s.out);
    }
    std::mt19937 rng(1);
    Damage(9, DatasetHdf5Path(format, shards[1]), EpisodeGroup(format, 1), &rng);
    EXPECT_THROW((void)MergeDatasets(o.out, shards), std::invalid_argument);
    EXPECT_TRUE(AllDatasets(h5) == old) << "the old dataset was changed";
    EXPECT_EQ(TemporariesBeside(h5), 0);
    // a new output that fails leaves nothing, not even minari's directory
    failing.out = OutPath(format, "never");
    EXPECT_THROW((void)RunRollout(arm, failing), std::runtime_error);
    EXPECT_FALSE(fs::exists(failing.out));
    for (const auto& p : shards) RemoveDataset(p);
    RemoveDataset(o.out);
  }
}

TEST(SimRollout, FifosAreRefusedNeverOpened) {
  // an actions file or a shard that is a FIFO used to hang the open (no writer) or the reads.
  // The FIFO is held open for both ends here, with bytes in it, so that nothing blocks either
  // way; what is checked is that it is refused as a FIFO.
  auto arm = testing::TestArm(ReachConfig());
  const std::string fifo = TempPath("input_fifo");
  fs::remove(fifo);
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  const int fd = open(fifo.c_str(), O_RDWR | O_NONBLOCK);
  ASSERT_GE(fd, 0);
  const std::string junk(4096, 'x');
  ASSERT_EQ(write(fd, junk.data(), junk.size()), static_cast<ssize_t>(junk.size()));
  auto refusal = [](auto&& f) {
    try {
      f();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  std::string e = refusal([&] { ActionFilePolicy p(fifo, arm->nu()); });
  EXPECT_NE(e.find("is a FIFO, not a regular file"), std::string::npos) << e;
  e = refusal([&] { (void)MergeDatasets(TempPath("fifo_merged"), {fifo}); });
  EXPECT_NE(e.find("is a FIFO, not a regular file"), std::string::npos) << e;
  // as an output: refused, never renamed over
  RolloutOptions o = Options(1, 1, RolloutPolicy::kZero, fifo);
  EXPECT_THROW((void)RunRollout(arm, o), std::invalid_argument);
  EXPECT_TRUE(fs::is_fifo(fifo));
  close(fd);
  fs::remove(fifo);
}

TEST(SimRollout, AnActionsFileOfAnotherModeNamesIt) {
  auto arm = testing::TestArm(ReachConfig());
  RolloutOptions o = Options(1, 1, RolloutPolicy::kZero, TempPath("velocity"));
  (void)RunRollout(arm, o);
  hid_t f = H5Fopen(o.out.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  SetStringAttribute(f, "action_mode", "velocity");
  H5Fclose(f);
  try {
    ActionFilePolicy p(o.out, arm->nu());
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("action_mode 'velocity'"), std::string::npos) << e.what();
  }
  fs::remove(o.out);
}

}  // namespace
}  // namespace armenv::sim
