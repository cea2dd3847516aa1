// armenv rollout / bench / serve as a user runs them: exit codes, messages, the JSON keys.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>
#include <algorithm>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

namespace {

const std::string kArmenv = std::string(ARMENV_BINARY_DIR) + "/bin/armenv";
const std::string kArm = std::string(ARMENV_SOURCE_DIR) + "/tests/testdata/env_arm5.xml";

struct CliRun {
  int code = -1;
  std::string out, err;
};

// (arguments) => exit code, stdout, stderr of `armenv ARGS`
CliRun Armenv(const std::string& args) {
  const std::string base = ::testing::TempDir() + "/cli_" + std::to_string(getpid());
  const std::string cmd =
      "ARMENV_QUIET_MUJOCO=1 " + kArmenv + " " + args + " > " + base + ".out 2> " + base + ".err";
  CliRun r;
  const int status = std::system(cmd.c_str());
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  auto slurp = [](const std::string& path) {
    std::ifstream f(path);
    std::stringstream s;
    s << f.rdbuf();
    return s.str();
  };
  r.out = slurp(base + ".out");
  r.err = slurp(base + ".err");
  std::remove((base + ".out").c_str());
  std::remove((base + ".err").c_str());
  return r;
}

TEST(SimCli, RolloutUsageAndInputErrors) {
  EXPECT_EQ(Armenv("rollout --out x.h5").code, 2);
  EXPECT_EQ(Armenv("rollout --model " + kArm + " --out x.h5 --policy bogus").code, 2);
  EXPECT_EQ(Armenv("rollout --model " + kArm + " --out x.h5 --envs 0").code, 2);
  CliRun r = Armenv("rollout --model /nonexistent/arm.xml --out x.h5");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("/nonexistent/arm.xml"), std::string::npos) << r.err;
  // a controllers file naming a joint the model lacks
  const std::string yaml = ::testing::TempDir() + "/bad_ctl_" + std::to_string(getpid()) + ".yaml";
  {
    std::ofstream f(yaml);
    f << "c:\n  type: effort_controllers/JointPositionController\n  joint: elbow\n  pid: {p: 1}\n";
  }
  r = Armenv("rollout --model " + kArm + " --controllers " + yaml + " --out x.h5");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("unknown joint 'elbow'"), std::string::npos) << r.err;
  std::remove(yaml.c_str());
}

// a task config naming a key of another task: one line naming file, line and key, exit 1, for
// rollout and serve alike (issue 25); --task names any registered task
TEST(SimCli, TaskConfigOfAnotherTaskIsOneErrorLine) {
  const std::string cfg = ::testing::TempDir() + "/task_cfg_" + std::to_string(getpid()) + ".yaml";
  std::ofstream(cfg) << "max_episode_steps: 5\ntask:\n  kind: track\n  success_threshold: 0.1\n"
                        "  steps: [{time: 0.1, q: [0, 0, 0, 0, 0]}]\n";
  for (const std::string& cmd :
       {"rollout --out x.h5 --model " + kArm, "serve --lcm-url memq:// --model " + kArm}) {
    CliRun r = Armenv(cmd + " --config " + cfg);
    EXPECT_EQ(r.code, 1) << cmd;
    EXPECT_NE(r.err.find(cfg + ":4: task.success_threshold is a key of task reach, not of task "
                               "track"),
              std::string::npos)
        << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
  CliRun r = Armenv("serve --lcm-url memq:// --model " + kArm + " --task bogus");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--task must be one of none, reach, track, got 'bogus'"), std::string::npos)
      << r.err;
  std::remove(cfg.c_str());
}

// --reward (issue 26): sparse or dense for a task that is not a goal task, or over a config
// whose shaping a goal reward refuses, is one error line (exit 1) naming what; an unknown kind
// is a usage error (the server never starts serving)
TEST(SimCli, RewardFlagRefusesWhatAGoalRewardCannotBe) {
  const std::string base = "serve --lcm-url memq:// --model " + kArm;
  for (const std::string& cmd : {base, "rollout --out x.h5 --model " + kArm}) {
    CliRun r = Armenv(cmd + " --task track --reward sparse");
    EXPECT_EQ(r.code, 1) << cmd;
    EXPECT_NE(r.err.find("--reward sparse: task track is not a goal task, it has no sparse "
                         "reward (goal tasks: reach"),
              std::string::npos)
        << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    r = Armenv(cmd + " --task reach --reward shaped");
    EXPECT_EQ(r.code, 2) << cmd;
    EXPECT_NE(r.err.find("--reward must be task, sparse or dense, got 'shaped'"), std::string::npos)
        << r.err;
  }
  const std::string cfg = ::testing::TempDir() + "/goal_cfg_" + std::to_string(getpid()) + ".yaml";
  std::ofstream(cfg) << "task:\n  kind: reach\n  progress_weight: 20\n";
  CliRun r = Armenv(base + " --config " + cfg + " --reward dense");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find(cfg + ":3: task.progress_weight 20 with the dense goal reward"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  std::remove(cfg.c_str());
}

// serve's start-up errors (the server never starts serving, so no LCM traffic leaves memq)
TEST(SimCli, ServeRefusesBadArgumentsBeforeServing) {
  const std::string base = "serve --lcm-url memq:// --model " + kArm;
  EXPECT_EQ(Armenv("serve --lcm-url memq://").code, 2);
  EXPECT_EQ(Armenv(base + " --task bogus").code, 2);
  EXPECT_EQ(Armenv(base + " --envs 0").code, 2);
  EXPECT_EQ(Armenv(base + " --name 'bad name'").code, 2);
  // an episode length <= 0 is refused, not ignored (serve and rollout share the flag)
  for (const char* steps : {"0", "-5"}) {
    for (const std::string& cmd : {base, "rollout --out x.h5 --model " + kArm}) {
      CliRun r = Armenv(cmd + " --max-episode-steps " + steps);
      EXPECT_EQ(r.code, 2) << cmd << " " << steps;
      EXPECT_NE(r.err.find("--max-episode-steps must be > 0"), std::string::npos) << r.err;
    }
  }
  for (const char* size : {"84", "x84", "84x", "0x84", "84x-3", "a4x84"}) {
    CliRun r = Armenv(base + " --camera-size " + size);
    EXPECT_EQ(r.code, 2) << size;
    EXPECT_NE(r.err.find("--camera-size must be WxH"), std::string::npos) << r.err;
  }
  CliRun r = Armenv(base + " --camera-size 200x200");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("at most 19658 pixels"), std::string::npos) << r.err;
  r = Armenv(base + " --camera-size 84x84 --camera no_such_camera");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("no_such_camera"), std::string::npos) << r.err;
  r = Armenv("serve --lcm-url memq:// --model /nonexistent/arm.xml");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("/nonexistent/arm.xml"), std::string::npos) << r.err;
  // a key file others can read gets a warning (as ssh gives); a window of 0 s is refused
  const std::string key = ::testing::TempDir() + "/cli_key_" + std::to_string(getpid());
  std::ofstream(key) << "0123456789abcdef0123\n";
  std::filesystem::permissions(key, std::filesystem::perms::owner_read |
                                        std::filesystem::perms::owner_write |
                                        std::filesystem::perms::others_read);
  for (const std::string& cmd : {base, std::string("agent --lcm-url memq://")}) {
    r = Armenv(cmd + " --auth-key-file " + key + " --auth-window 0");
    EXPECT_EQ(r.code, 2) << cmd;
    EXPECT_NE(r.err.find("warning: auth key file '" + key + "' is accessible by others"),
              std::string::npos)
        << r.err;
    EXPECT_NE(r.err.find("acceptance window must be a finite number of seconds > 0"),
              std::string::npos)
        << r.err;
  }
  std::filesystem::remove(key);
}

TEST(SimCli, RolloutWritesAFileAndASummary) {
  const std::string out = ::testing::TempDir() + "/cli_rollout_" + std::to_string(getpid()) + ".h5";
  const CliRun r = Armenv("rollout --model " + kArm +
                          " --envs 2 --episodes 3 --threads 2 --policy zero --seed 4 "
                          "--max-episode-steps 5 --out " +
                          out);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("episodes 3, env steps 15"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("physics steps/s"), std::string::npos) << r.out;
  std::ifstream f(out, std::ios::binary);
  char magic[8] = {};
  f.read(magic, 8);
  EXPECT_EQ(std::string(magic + 1, 3), "HDF");
  std::remove(out.c_str());
}

TEST(SimCli, BenchPrintsTheJsonKeys) {
  const CliRun r = Armenv("bench --model " + kArm + " --seconds 0.01 --repeats 1 --envs 2 --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  for (const char* key : {"env_physics_steps_per_s", "raw_physics_steps_per_s",
                          "batch_env_steps_per_s_1thread", "batch_env_steps_per_s_2threads"}) {
    ASSERT_TRUE(j.contains(key)) << key;
    EXPECT_GT(j[key].get<double>(), 0.0) << key;
  }
  EXPECT_EQ(Armenv("bench --json").code, 2);
}

TEST(SimCli, BenchBreaksAStepDownBesideTheContactFreeFloor) {
  const CliRun r = Armenv("bench --model " + kArm + " --compare " + kArm +
                          " --policy random --seconds 0.01 --repeats 1 --envs 1 "
                          "--breakdown-steps 5 --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_GT(j["env_physics_steps_per_s_contacts_disabled"].get<double>(), 0.0);
  EXPECT_GT(j["env_step_time_over_contacts_disabled"].get<double>(), 0.0);
  EXPECT_GT(j["compare_env_physics_steps_per_s"].get<double>(), 0.0);
  for (const char* variant : {"model", "compare", "contacts_disabled"}) {
    SCOPED_TRACE(variant);
    const auto& b = j["breakdown_us_per_physics_step"][variant];
    double sum = 0;
    for (const char* phase : {"collision", "position_other", "velocity", "constraint_solver",
                              "mujoco_other", "armenv_loop"}) {
      ASSERT_TRUE(b.contains(phase)) << phase;
      sum += b[phase].get<double>();
    }
    // the phases are shares of the total
    EXPECT_NEAR(sum, b["total"].get<double>(), 1e-9 * b["total"].get<double>());
  }
  // the same model under the same actions follows the same trajectory
  EXPECT_EQ(j["breakdown_us_per_physics_step"]["compare"]["final_qpos_max_difference"], 0.0);
  EXPECT_EQ(Armenv("bench --model " + kArm + " --policy wander --json").code, 2);
}

TEST(SimCli, BenchMeasuresThePrefilterOffBesideItAndTheTrajectoryIsTheSame) {
  const std::string models = std::string(ARMENV_SOURCE_DIR) + "/mjcf/models/";
  const CliRun r = Armenv("bench --model " + models + "paper_arm5.xml --controllers " + models +
                          "paper_arm5_controllers.yaml --without-prefilter --policy random "
                          "--seconds 0.01 --repeats 3 --envs 1 --breakdown-steps 60 --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_GT(j["without_prefilter_env_physics_steps_per_s"].get<double>(), 0.0);
  EXPECT_GT(j["without_prefilter_step_time_over_contacts_disabled"].get<double>(), 0.0);
  EXPECT_GT(j["without_prefilter_step_time_over_model"].get<double>(), 0.0);
  EXPECT_EQ(j["env_step_time_over_contacts_disabled_per_repeat"].size(), 3u);
  const auto& b = j["breakdown_us_per_physics_step"];
  EXPECT_EQ(b["model"]["collision_prefilter"], true);
  EXPECT_EQ(b["without_prefilter"]["collision_prefilter"], false);
  // the prefilter changes no contact: the same actions give the same trajectory, to the bit
  EXPECT_EQ(b["without_prefilter"]["final_qpos_max_difference"], 0.0);
}

}  // namespace
