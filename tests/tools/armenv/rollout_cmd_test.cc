// `armenv rollout` end to end: --shard and `rollout merge` give the file of one process (every
// dataset byte for byte), the progress line on stderr when it is not a terminal and none with
// --quiet, --randomize FILE gives the file of a config with that randomize section, and exit
// code 2 with one line for each bad flag (1 for a bad input file).
#include <gtest/gtest.h>
#include <hdf5.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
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
  // both on the same base config (without one, --task reach takes its recommended settings)
  const std::string base = TempPath("draws_base.yaml");
  WriteText(base, "max_episode_steps: 500\n");
  WriteText(config,
            "max_episode_steps: 500\nrandomize:\n  mass: {scale: {uniform: [0.8, 1.2]}, bodies: "
            "[link2]}\n"
            "  damping: {scale: {log_uniform: [0.5, 2]}}\n");
  const std::string by_flag = TempPath("by_flag.h5"), by_config = TempPath("by_config.h5"),
                    nominal = TempPath("nominal.h5");
  Result r = RunCommand(kRollout + " --quiet --config " + base + " --randomize " + file +
                        " --out " + by_flag);
  ASSERT_EQ(r.code, 0) << r.err;
  r = RunCommand(kRollout + " --quiet --config " + config + " --out " + by_config);
  ASSERT_EQ(r.code, 0) << r.err;
  r = RunCommand(kRollout + " --quiet --config " + base + " --out " + nominal);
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
  // a shard must be digits I/N (no blanks, no sign) with an episode of the run (I < 5 here);
  // --out must be a file that can be replaced (never a device) or, for minari, a directory
  for (const char* flag :
       {"--format rlds", "--shard 2/2", "--shard x", "--shard ' 1/2'", "--shard +1/2", "--shard ''",
        "--shard 7/10", "--out /dev/null", "--format minari --out /dev/null", "--camera 84",
        "--camera 0x84", "--compression lzf", "--policy actions:", "--policy python"}) {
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

// ---- a full disk: one line, exit 1, the old output kept, nothing left beside it

const std::string kLongRollout = kArmenv + " rollout --model " + ARMENV_SOURCE_DIR +
                                 "/tests/testdata/env_arm5.xml --task reach " +
                                 "--max-episode-steps 50 --episodes 200 --envs 2 --quiet";

// (how a shell script is run on a full disk, a fresh folder on that disk) => every writer
// (rollout in three formats, merge) fails with one line naming its output and exit 1; an old
// output file is kept as it was, and no temporary or new directory is left. The state of the
// folder is read by the same script (a tmpfs is seen only in its own mount namespace).
void ExpectFullDiskHandled(const std::function<std::string(const std::string&)>& wrap,
                           const std::string& dir) {
  const std::string a = TempPath("full_a.h5"), b = TempPath("full_b.h5");
  ASSERT_EQ(RunCommand(kLongRollout + " --shard 0/2 --out " + a).code, 0);
  ASSERT_EQ(RunCommand(kLongRollout + " --shard 1/2 --out " + b).code, 0);
  struct Case {
    std::string command, out;
    bool existing;  // an old output file is there before
  };
  const std::vector<Case> cases = {
      {kLongRollout + " --out " + dir + "/d.h5", dir + "/d.h5", true},
      {kLongRollout + " --format robomimic --out " + dir + "/r.hdf5", dir + "/r.hdf5", false},
      {kLongRollout + " --format minari --out " + dir + "/m", dir + "/m", false},
      {kArmenv + " rollout merge " + dir + "/merged.h5 " + a + " " + b, dir + "/merged.h5", true}};
  const std::string listing = TempPath("full_listing"), kept = TempPath("full_kept");
  for (const Case& c : cases) {
    SCOPED_TRACE(c.command);
    const std::string pre = c.existing ? "printf old > " + c.out + "; " : "";
    const std::string post = "ls -A " + dir + " > " + listing + "; cat " + c.out + " > " + kept +
                             " 2>/dev/null; rm -rf " + dir + "/*";
    const Result r = RunCommand(wrap(pre + c.command + "; rc=\\$?; " + post + "; exit \\$rc"));
    EXPECT_EQ(r.code, 1) << r.err;  // 139 was HDF5's at-exit cleanup crashing
    EXPECT_EQ(r.err.rfind("armenv rollout", 0), 0u) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_NE(r.err.find("cannot write " + c.out), std::string::npos) << r.err;
    const std::string left = ReadText(listing);
    const std::string name = c.out.substr(c.out.rfind('/') + 1);
    EXPECT_EQ(left, c.existing ? name + "\n" : "") << "left in the folder: " << left;
    if (c.existing) {
      EXPECT_EQ(ReadText(kept), "old") << "the old output was lost";
    }
  }
  std::remove(a.c_str());
  std::remove(b.c_str());
  std::remove(listing.c_str());
  std::remove(kept.c_str());
}

TEST(RolloutCommand, AFileSizeLimitIsOneLineAndExitOne) {
  // RLIMIT_FSIZE (ulimit -f, in 512-byte blocks for sh) makes writes past 100 KB fail with
  // EFBIG, as a full disk fails them with ENOSPC; SIGXFSZ is ignored so they fail, not kill
  const std::string dir = TempPath("fsize");
  ASSERT_EQ(RunCommand("rm -rf '" + dir + "' && mkdir '" + dir + "'").code, 0);
  ExpectFullDiskHandled(
      [](const std::string& command) {
        return "sh -c \"trap '' XFSZ; ulimit -f 200; " + command + "\"";
      },
      dir);
  (void)RunCommand("rm -rf '" + dir + "'");
}

TEST(RolloutCommand, AFullTmpfsIsOneLineAndExitOne) {
  // the case as reported: a 1 MB tmpfs, mounted in a private mount namespace (needs root)
  const std::string dir = TempPath("tmpfs");
  ASSERT_EQ(RunCommand("rm -rf '" + dir + "' && mkdir '" + dir + "'").code, 0);
  const std::string mount = "mount -t tmpfs -o size=1m tmpfs '" + dir + "'";
  if (RunCommand("unshare -m sh -c \"" + mount + "\"").code != 0) {
    (void)RunCommand("rmdir '" + dir + "'");
    GTEST_SKIP() << "cannot mount a tmpfs in a private mount namespace here (not root, or no "
                    "unshare): the file-size-limit test covers the same paths";
  }
  ExpectFullDiskHandled(
      [&](const std::string& command) {
        return "unshare -m sh -c \"" + mount + " && " + command + "\"";
      },
      dir);
  (void)RunCommand("rm -rf '" + dir + "'");
}

}  // namespace
