// Every input file of every armenv command (spec YAML, URDF, MJCF, controllers YAML, env
// config, trajectory CSV) goes through one reader: /dev/zero, /dev/urandom, a FIFO, a symlink to
// /dev/zero, a directory and a 2 GB sparse file are refused at once with one error line and
// exit code 1, never a hang or std::bad_alloc. Empty or directory --controllers is an error.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

const std::string kArmenv = std::string(ARMENV_BINARY_DIR) + "/bin/armenv";
const std::string kSpec = std::string(ARMENV_SOURCE_DIR) + "/mjcf/models/paper_arm5.yaml";
const std::string kMjcf = std::string(ARMENV_SOURCE_DIR) + "/mjcf/models/paper_arm5.xml";
const std::string kUrdf = std::string(ARMENV_SOURCE_DIR) + "/mjcf/models/paper_arm5.urdf";

struct Result {
  int code = -1;
  std::string err;
};

// (shell arguments) => exit code and stderr of armenv, bounded in time (124 when it hangs)
Result RunArmenv(const std::string& args) {
  Result r;
  const std::string cmd = "timeout 60 '" + kArmenv + "' " + args + " 2>&1 >/dev/null </dev/null";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof(buf), p)) > 0) r.err.append(buf, n);
  const int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

size_t Lines(const std::string& text) {
  size_t n = 0;
  for (char c : text) n += c == '\n';
  return n;
}

class InputFilesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(ARMENV_BINARY_DIR) / "tests" / ("input_files_test_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    fifo_ = (dir_ / "fifo").string();
    ASSERT_EQ(mkfifo(fifo_.c_str(), 0600), 0);
    zero_link_ = (dir_ / "zero_link").string();
    fs::create_symlink("/dev/zero", zero_link_);
    sparse_ = (dir_ / "sparse").string();
    { std::ofstream(sparse_) << "x"; }
    fs::resize_file(sparse_, uintmax_t{2} << 30);
    empty_ = (dir_ / "empty.yaml").string();
    { std::ofstream(empty_) << ""; }
  }
  void TearDown() override { fs::remove_all(dir_); }

  // (the hostile inputs, each with the reason it must be refused for; a YAML config file has the
  // smaller config-file limit, base/io/yaml_input.h)
  std::vector<std::pair<std::string, std::string>> Hostile(bool config = false) const {
    return {{"/dev/zero", "is a character device, not a regular file"},
            {"/dev/urandom", "is a character device, not a regular file"},
            {fifo_, "is a FIFO, not a regular file"},
            {zero_link_, "is a character device, not a regular file"},
            {dir_.string(), "is a directory, not a regular file"},
            {sparse_, config ? "is 2147483648 bytes, over the 1048576-byte (1 MiB) input limit"
                             : "is 2147483648 bytes, over the 67108864-byte (64 MiB) input limit"}};
  }

  // (command with {} for the file, whether it is a YAML config file) => every hostile file
  // refused in one line, exit 1
  void ExpectRefused(const std::string& command, bool config = false) const {
    for (const auto& [file, reason] : Hostile(config)) {
      std::string args = command;
      args.replace(args.find("{}"), 2, "'" + file + "'");
      const Result r = RunArmenv(args);
      EXPECT_EQ(r.code, 1) << args << "\n" << r.err;
      EXPECT_EQ(Lines(r.err), 1u) << args << "\n" << r.err;
      EXPECT_NE(r.err.find(file), std::string::npos) << "names the file: " << r.err;
      EXPECT_NE(r.err.find(reason), std::string::npos) << args << "\n" << r.err;
    }
  }

  fs::path dir_;
  std::string fifo_, zero_link_, sparse_, empty_;
};

TEST_F(InputFilesTest, SpecAndUrdfInputs) {
  ExpectRefused("model table {} --gravity-samples 0", true);
  ExpectRefused("model urdf {} -o -", true);
  ExpectRefused("model dynamics {} --q 0 --qd 0 --qdd 0");
}

TEST_F(InputFilesTest, MjcfAndControllersInputs) {
  ExpectRefused("rollout --model {} --out '" + (dir_ / "r.h5").string() + "'");
  ExpectRefused(
      "rollout --model '" + kMjcf + "' --controllers {} --out '" + (dir_ / "r.h5").string() + "'",
      true);
  ExpectRefused("tune --model {} --method zn-step --out '" + (dir_ / "t.yaml").string() + "'");
}

TEST_F(InputFilesTest, EnvConfigAndTrajectoryInputs) {
  ExpectRefused(
      "rollout --model '" + kMjcf + "' --config {} --out '" + (dir_ / "r.h5").string() + "'", true);
  ExpectRefused(
      "rollout --model '" + kMjcf + "' --randomize {} --out '" + (dir_ / "r.h5").string() + "'",
      true);
  // a config whose track task reads a trajectory file
  for (const auto& [file, reason] : Hostile()) {
    const std::string config = (dir_ / "track.yaml").string();
    std::ofstream(config) << "task:\n  kind: track\n  trajectory_file: \"" << file << "\"\n";
    const Result r = RunArmenv("rollout --model '" + kMjcf + "' --config '" + config + "' --out '" +
                               (dir_ / "r.h5").string() + "'");
    EXPECT_EQ(r.code, 1) << file << "\n" << r.err;
    EXPECT_EQ(Lines(r.err), 1u) << r.err;
    EXPECT_NE(r.err.find(reason), std::string::npos) << file << "\n" << r.err;
  }
}

TEST_F(InputFilesTest, AnEmptyControllersFileIsAnErrorNotNoGains) {
  // it used to be read as "no --controllers" and the run went on with the model's own gains
  const Result r = RunArmenv("rollout --model '" + kMjcf + "' --controllers '" + empty_ +
                             "' --out '" + (dir_ / "r.h5").string() + "'");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_EQ(Lines(r.err), 1u) << r.err;
  EXPECT_NE(r.err.find(empty_ + ": empty controllers file"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "r.h5"));
}

}  // namespace
