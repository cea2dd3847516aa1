// `armenv rollout` end to end: --shard and `rollout merge` give the file of one process (every
// dataset byte for byte), the progress line on stderr when it is not a terminal and none with
// --quiet, --randomize FILE gives the file of a config with that randomize section, and exit
// code 2 with one line for each bad flag (1 for a bad input file).
#include <gtest/gtest.h>
#include <hdf5.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace {

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "/armenv_" + std::to_string(getpid()) + "_" + name;
}

const std::string kArmenv = std::string(ARMENV_BINARY_DIR) + "/bin/armenv";
const std::string kRollout = kArmenv + " rollout --model " + ARMENV_SOURCE_DIR +
                             "/tests/testdata/env_arm5.xml" +
                             " --task reach --max-episode-steps 10 --episodes 5 --seed 3 --envs 2";

struct Result {
  int code = -1;
  std::string out, err;
};

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// (shell command) => exit code, stdout, stderr
Result RunCommand(const std::string& command) {
  const std::string out = TempPath("rollout_cmd.out"), err = TempPath("rollout_cmd.err");
  const int status = std::system((command + " >" + out + " 2>" + err + " </dev/null").c_str());
  Result r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = ReadText(out);
  r.err = ReadText(err);
  return r;
}

// (file) => every dataset's bytes, by path
std::map<std::string, std::vector<uint8_t>> Datasets(const std::string& path) {
  std::map<std::string, std::vector<uint8_t>> out;
  hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  EXPECT_GE(file, 0) << path;
  if (file < 0) return out;
  auto visit = [](hid_t obj, const char* name, const H5O_info_t* info, void* data) -> herr_t {
    if (info->type != H5O_TYPE_DATASET) return 0;
    hid_t set = H5Dopen2(obj, name, H5P_DEFAULT);
    hid_t type = H5Dget_type(set), space = H5Dget_space(set);
    std::vector<uint8_t> bytes(H5Sget_simple_extent_npoints(space) * H5Tget_size(type));
    if (!bytes.empty()) H5Dread(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, bytes.data());
    (*static_cast<std::map<std::string, std::vector<uint8_t>>*>(data))[name] = bytes;
    H5Sclose(space);
    H5Tclose(type);
    H5Dclose(set);
    return 0;
  };
  H5Ovisit2(file, H5_INDEX_NAME, H5_ITER_INC, visit, &out, H5O_INFO_BASIC);
  H5Fclose(file);
  return out;
}

TEST(RolloutCommand, ShardsMergedEqualOneProcess) {
  const std::string whole = TempPath("whole.hdf5"), merged = TempPath("merged.hdf5");
  Result r = RunCommand(kRollout + " --format robomimic --quiet --out " + whole);
  ASSERT_EQ(r.code, 0) << r.err;
  std::string shards;
  for (int i = 0; i < 3; ++i) {
    const std::string s = TempPath("shard" + std::to_string(i) + ".hdf5");
    r = RunCommand(kRollout + " --format robomimic --quiet --shard " + std::to_string(i) +
                   "/3 --out " + s);
    ASSERT_EQ(r.code, 0) << r.err;
    shards += " " + s;
  }
  r = RunCommand(kArmenv + " rollout merge " + merged + shards);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("merged 5 episodes from 3 shards"), std::string::npos) << r.out;
  const auto a = Datasets(whole), b = Datasets(merged);
  EXPECT_GT(a.size(), 5u * 10);
  EXPECT_TRUE(a == b);
  // one shard missing: exit 1, one line naming the gap
  r = RunCommand(kArmenv + " rollout merge " + TempPath("bad.hdf5") + " " +
                 TempPath("shard0.hdf5"));
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("in no shard"), std::string::npos) << r.err;
}

TEST(RolloutCommand, ProgressLinesUnlessQuiet) {
  Result r = RunCommand(kRollout + " --progress-every 0 --out " + TempPath("p.h5"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("armenv rollout: 0/5 episodes"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("steps/s, ETA"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("armenv rollout: 5/5 episodes"), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("HDF5 writing"), std::string::npos) << r.out;
  r = RunCommand(kRollout + " --quiet --out " + TempPath("q.h5"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err.find("armenv rollout:"), std::string::npos) << r.err;
}

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
}

TEST(RolloutCommand, RandomizeFileEqualsTheConfigSection) {
  const std::string draws =
      "mass: {scale: {uniform: [0.8, 1.2]}, bodies: [link2]}\n"
      "damping: {scale: {log_uniform: [0.5, 2]}}\n";
  const std::string file = TempPath("draws.yaml"), config = TempPath("draws_config.yaml");
  WriteText(file, draws);
  WriteText(config,
            "randomize:\n  mass: {scale: {uniform: [0.8, 1.2]}, bodies: [link2]}\n"
            "  damping: {scale: {log_uniform: [0.5, 2]}}\n");
  const std::string by_flag = TempPath("by_flag.h5"), by_config = TempPath("by_config.h5"),
                    nominal = TempPath("nominal.h5");
  Result r = RunCommand(kRollout + " --quiet --randomize " + file + " --out " + by_flag);
  ASSERT_EQ(r.code, 0) << r.err;
  r = RunCommand(kRollout + " --quiet --config " + config + " --out " + by_config);
  ASSERT_EQ(r.code, 0) << r.err;
  r = RunCommand(kRollout + " --quiet --out " + nominal);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto flag_sets = Datasets(by_flag), config_sets = Datasets(by_config);
  ASSERT_FALSE(flag_sets.empty());
  EXPECT_EQ(flag_sets, config_sets);
  // and the draws acted: the trajectories differ from the nominal arm's
  EXPECT_NE(flag_sets, Datasets(nominal));
  // a bad file: one line naming it and its line, exit 1
  WriteText(file, "mass: {scale: {uniform: [0.8, 1.2]}}\nmas: {scale: {uniform: [1, 2]}}\n");
  r = RunCommand(kRollout + " --quiet --randomize " + file + " --out " + TempPath("bad.h5"));
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find(file + ":2: unknown key 'randomize.mas'"), std::string::npos) << r.err;
  r = RunCommand(kRollout + " --quiet --randomize /nonexistent.yaml --out " + TempPath("bad.h5"));
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("/nonexistent.yaml"), std::string::npos) << r.err;
}

TEST(RolloutCommand, BadFlagsExitTwoWithOneLine) {
  for (const char* flag :
       {"--format rlds", "--shard 2/2", "--shard x", "--camera 84", "--camera 0x84",
        "--compression lzf", "--policy actions:", "--policy python"}) {
    Result r = RunCommand(kRollout + " --out " + TempPath("x.h5") + " " + flag);
    EXPECT_EQ(r.code, 2) << flag << ": " << r.err;
    EXPECT_EQ(r.err.rfind("armenv rollout: ", 0), 0u) << flag << ": " << r.err;
  }
  Result r =
      RunCommand(kRollout + " --out " + TempPath("x.h5") + " --policy actions:/nonexistent.h5");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("/nonexistent.h5"), std::string::npos) << r.err;
  r = RunCommand(kArmenv + " rollout merge " + TempPath("x.h5"));
  EXPECT_EQ(r.code, 2) << r.err;
}

}  // namespace
