// `armenv sysid` end to end on the paper arm at 1 kHz: `excite` writes an action file that
// `armenv rollout --policy actions:FILE` plays step for step as excite's own rollout, whose
// recorded motion stays within the joint, velocity and effort limits; its condition number is
// reported and beats the random draw's. `fit` on that recording writes a spec that reads back
// and a JSON report, and replays held-out data. Bad input: one line, exit 1 or 2, no output.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include <lcm/lcm-cpp.hpp>

#include <armenv_msgs/joint_state_t.hpp>

#include "env/dynamics/load.h"
#include "env/net/wire.h"
#include "env/sim/dataset.h"
#include "env/sim/env_config.h"
#include "mjcf/model/spec.h"

namespace {

const std::string kArmenv = std::string(ARMENV_BINARY_DIR) + "/bin/armenv";
const std::string kModels = std::string(ARMENV_SOURCE_DIR) + "/mjcf/models";
const std::string kMjcf = kModels + "/paper_arm5.xml";
const std::string kSpec = kModels + "/paper_arm5.yaml";
// MuJoCo's joint limits are soft: a played pose may pass the range by a little (rad)
constexpr double kSoftLimit = 0.01;

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "/armenv_" + std::to_string(getpid()) + "_" + name;
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

struct Result {
  int code = -1;
  std::string out, err;
};

Result RunCommand(const std::string& command) {
  const std::string out = TempPath("sysid.out"), err = TempPath("sysid.err");
  const int status = std::system((command + " >" + out + " 2>" + err + " </dev/null").c_str());
  Result r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = ReadText(out);
  r.err = ReadText(err);
  return r;
}

bool Exists(const std::string& path) {
  struct stat st;
  return stat(path.c_str(), &st) == 0;
}

// (text after "designed, " / before " designed") => the two condition numbers of excite's line
void Conditions(const std::string& out, double* designed, double* random) {
  const size_t colon = out.find("columns normalised): ");
  ASSERT_NE(colon, std::string::npos) << out;
  ASSERT_EQ(
      std::sscanf(out.c_str() + colon, "columns normalised): %lf designed, %lf", designed, random),
      2)
      << out;
}

std::string KhzConfig() {
  const std::string path = TempPath("khz.yaml");
  std::ofstream(path) << "timestep: 0.001\ncontrol_period: 0.001\ngravity_compensation: true\n";
  return path;
}

TEST(SysidCommand, ExciteWritesAPlayableActionFileWithinTheLimits) {
  const std::string config = KhzConfig(), file = TempPath("excite.h5"), data = TempPath("play.h5");
  const Result r =
      RunCommand(kArmenv + " sysid excite --model " + kMjcf + " --config " + config + " --spec " +
                 kSpec + " --duration 10 --candidates 40 --refine 40 " + "--seed 1 -o " + file);
  ASSERT_EQ(r.code, 0) << r.err;
  double designed = 0, random = 0;
  Conditions(r.out, &designed, &random);
  EXPECT_GT(designed, 1);
  EXPECT_LT(designed, random);

  // the file plays: the same motion, step for step
  const Result play = RunCommand(kArmenv + " rollout --model " + kMjcf + " --config " + config +
                                 " --policy actions:" + file +
                                 " --max-episode-steps 10000 --task none --quiet --out " + data);
  ASSERT_EQ(play.code, 0) << play.err;
  const armenv::sim::RecordedEpisode a = armenv::sim::ReadRecordedEpisode(file, 0);
  const armenv::sim::RecordedEpisode b = armenv::sim::ReadRecordedEpisode(data, 0);
  ASSERT_EQ(a.observations.size(), 10001u * a.obs_size);
  EXPECT_EQ(a.observations, b.observations);
  EXPECT_EQ(a.actions, b.actions);
  EXPECT_EQ(a.action_mode, "position");

  // the played motion within the limits (positions with MuJoCo's soft-limit slack)
  const armenv::dynamics::Model model = armenv::dynamics::LoadModel(kSpec);
  int offset = 0, qpos = -1, qvel = -1, effort = -1;
  for (const auto& [name, size] : a.fields) {
    if (name == "qpos") qpos = offset;
    if (name == "qvel") qvel = offset;
    if (name == "effort") effort = offset;
    offset += size;
  }
  for (size_t t = 0; t * a.obs_size < a.observations.size(); ++t) {
    const double* row = a.observations.data() + t * a.obs_size;
    for (int k = 0; k < model.nv(); ++k) {
      const auto& j = model.bodies[k];
      if (j.limited) {
        ASSERT_GE(row[qpos + k], j.lower - kSoftLimit) << j.joint_name << " step " << t;
        ASSERT_LE(row[qpos + k], j.upper + kSoftLimit) << j.joint_name << " step " << t;
      }
      ASSERT_LE(std::abs(row[qvel + k]), j.velocity) << j.joint_name << " step " << t;
      ASSERT_LE(std::abs(row[effort + k]), j.effort) << j.joint_name << " step " << t;
    }
  }
}

TEST(SysidCommand, ExciteRefusesBadInputWithOneLine) {
  const std::string config = KhzConfig(), file = TempPath("bad_excite.h5");
  std::remove(file.c_str());
  // a spec of another arm: its joints are not the model's
  const std::string other = std::string(ARMENV_SOURCE_DIR) + "/tests/testdata/dynamics/arm5.urdf";
  Result r = RunCommand(kArmenv + " sysid excite --model " + kMjcf + " --config " + config +
                        " --spec " + other + " --duration 10 -o " + file);
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("joint 1 is"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(Exists(file));
  // a missing spec, a duration shorter than the period, a directory as the output
  r = RunCommand(kArmenv + " sysid excite --model " + kMjcf + " --spec /nonexistent.yaml -o " +
                 file);
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("/nonexistent.yaml"), std::string::npos) << r.err;
  r = RunCommand(kArmenv + " sysid excite --model " + kMjcf + " --spec " + kSpec +
                 " --duration 5 --period 10 -o " + file);
  EXPECT_EQ(r.code, 2) << r.err;
  r = RunCommand(kArmenv + " sysid excite --model " + kMjcf + " --spec " + kSpec + " -o " +
                 ::testing::TempDir());
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_FALSE(Exists(file));
}

TEST(SysidCommand, FitWritesASpecAndAReport) {
  const std::string config = KhzConfig(), file = TempPath("fit_excite.h5"),
                    held = TempPath("fit_held.h5"), spec = TempPath("fitted.yaml"),
                    report = TempPath("report.json");
  for (const auto& [seed, out] : {std::pair<int, std::string>{1, file}, {2, held}}) {
    const Result r = RunCommand(
        kArmenv + " sysid excite --model " + kMjcf + " --config " + config + " --spec " + kSpec +
        " --duration 10 --candidates 20 --refine 0 --seed " + std::to_string(seed) + " -o " + out);
    ASSERT_EQ(r.code, 0) << r.err;
  }
  const Result r = RunCommand(kArmenv + " sysid fit --data " + file + " --spec " + kSpec + " -o " +
                              spec + " --heldout " + held + " --controllers " + kModels +
                              "/paper_arm5_controllers.yaml --report " + report);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("42 base parameters of 65"), std::string::npos) << r.out;
  // the rollout carries its joint names, the spec's: no warning
  EXPECT_EQ(armenv::sim::ReadRecordedEpisode(file, 0).joint_names.size(), 5u);
  EXPECT_EQ(r.err.find("joint names"), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("held-out"), std::string::npos) << r.out;
  // the fitted spec reads back; the report lists every parameter with its standard error
  const armenv::model::RobotSpec fitted = armenv::model::LoadSpecFile(spec);
  EXPECT_TRUE(fitted.links[2].inertial.has_value());
  const nlohmann::json j = nlohmann::json::parse(ReadText(report));
  EXPECT_EQ(j["base_parameters"].size(), 42u);
  EXPECT_EQ(j["standard_parameters"].size(), 65u);
  EXPECT_TRUE(j["base_parameters"][0].contains("standard_error"));
  // the data are the spec's own: the fitted spec replays the held-out run as well as the prior
  // (to the integration's round-off)
  for (const auto& v : j["heldout"]["rms_after"]) EXPECT_LT(v.get<double>(), 1e-5);
  // the same recording as an LCM log of a joint-state stream (one joint_state_t per physics step,
  // each published twice as a stream that outpaces the steps does, beside another server's
  // stream): the same fit, to the digit
  const std::string log = TempPath("fit_excite.lcmlog"), log_report = TempPath("log.json");
  {
    const armenv::sim::RecordedEpisode rec = armenv::sim::ReadRecordedEpisode(file, 0);
    int off = 0, qpos = -1, qvel = -1, effort = -1, time = -1;
    for (const auto& [name, size] : rec.fields) {
      if (name == "qpos") qpos = off;
      if (name == "qvel") qvel = off;
      if (name == "effort") effort = off;
      if (name == "time") time = off;
      off += size;
    }
    const armenv::dynamics::Model arm = armenv::dynamics::LoadModel(kSpec);
    std::remove(log.c_str());
    lcm::LogFile out(log, "w");
    int64_t n = 0;
    for (size_t t = 0; (t + 1) * rec.obs_size <= rec.observations.size(); ++t) {
      const double* row = rec.observations.data() + t * rec.obs_size;
      armenv_msgs::joint_state_t js;
      js.server_name = "arm";
      js.num_envs = 1;
      js.num_joints = 5;
      for (const auto& b : arm.bodies) js.joint_names.push_back(b.joint_name);
      js.env_ids = {0};
      js.sim_time = {row[time]};
      js.position = {std::vector<double>(row + qpos, row + qpos + 5)};
      js.velocity = {std::vector<double>(row + qvel, row + qvel + 5)};
      js.effort = {std::vector<double>(row + effort, row + effort + 5)};
      armenv_msgs::joint_state_t other = js;
      other.server_name = "elsewhere";
      for (const auto* m : {&js, &js, &other}) {
        const std::vector<uint8_t> bytes = armenv::net::Encode(*m);
        lcm::LogEvent ev;
        ev.eventnum = n;
        ev.timestamp = n++;
        ev.channel = "ARMENV/" + m->server_name + "/JOINT_STATE";
        ev.datalen = static_cast<int32_t>(bytes.size());
        ev.data = const_cast<uint8_t*>(bytes.data());
        ASSERT_EQ(out.writeEvent(&ev), 0);
      }
    }
  }
  const Result l = RunCommand(kArmenv + " sysid fit --data " + log + " --server arm --spec " +
                              kSpec + " -o " + spec + " --report " + log_report);
  ASSERT_EQ(l.code, 0) << l.err;
  EXPECT_NE(l.out.find("exact repeats dropped"), std::string::npos) << l.out;
  const nlohmann::json jl = nlohmann::json::parse(ReadText(log_report));
  ASSERT_EQ(jl["base_parameters"].size(), j["base_parameters"].size());
  for (size_t b = 0; b < j["base_parameters"].size(); ++b) {
    EXPECT_EQ(jl["base_parameters"][b]["estimate"], j["base_parameters"][b]["estimate"]) << b;
  }
  // without --server the log's two servers are refused, naming them; a wrong --server too
  Result bad = RunCommand(kArmenv + " sysid fit --data " + log + " --spec " + kSpec + " -o " +
                          TempPath("never.yaml"));
  EXPECT_EQ(bad.code, 1);
  EXPECT_NE(bad.err.find("several servers (arm, elsewhere)"), std::string::npos) << bad.err;
  bad = RunCommand(kArmenv + " sysid fit --data " + file + " --server arm --spec " + kSpec +
                   " -o " + TempPath("never.yaml"));
  EXPECT_EQ(bad.code, 1);
  EXPECT_NE(bad.err.find("not one"), std::string::npos) << bad.err;
  // a prefix with sensor noise (the identifiability study's fit): its length and noise are in
  // the report, and fewer equations than the whole
  const Result p =
      RunCommand(kArmenv + " sysid fit --data " + file + " --spec " + kSpec + " -o " + spec +
                 " --seconds 5 --noise 1.4e-5,1e-3,1e-3 --cutoff 5 --report " + report);
  ASSERT_EQ(p.code, 0) << p.err;
  EXPECT_NE(p.out.find("noise added"), std::string::npos) << p.out;
  const nlohmann::json k = nlohmann::json::parse(ReadText(report));
  EXPECT_NEAR(k["data"]["seconds"].get<double>(), 5, 1e-6);
  EXPECT_EQ(k["data"]["noise"]["qvel"].get<double>(), 1e-3);
  EXPECT_LT(k["data"]["equations"].get<int>(), j["data"]["equations"].get<int>());
}

// the actuator fit end to end: a random-torque rollout of the paper arm with a known lag and
// delay gives them back in the env config written by --config-out, which the env reads
TEST(SysidCommand, FitWritesTheActuatorLagIntoAnEnvConfig) {
  const std::string config = TempPath("lag.yaml"), data = TempPath("lag.h5"),
                    spec = TempPath("lag_fitted.yaml"), env = TempPath("lag_env.yaml"),
                    report = TempPath("lag_report.json");
  std::ofstream(config) << "timestep: 0.001\ncontrol_period: 0.001\nactuators:\n"
                           "  lag: {all: 0.02, link_04_link_05: 0.01}\n  action_delay: 3\n";
  Result r =
      RunCommand(kArmenv + " rollout --model " + kMjcf + " --config " + config +
                 " --policy random --task none --max-episode-steps 3000 --quiet --out " + data);
  ASSERT_EQ(r.code, 0) << r.err;
  // random torques throw the arm onto its joint limits: too little for the inertial fit (joint 1
  // hardly moves), enough for the actuator's, fitted alone
  r = RunCommand(kArmenv + " sysid fit --data " + data + " --spec " + kSpec + " --actuator-only" +
                 " --config-out " + env + " --report " + report);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_FALSE(Exists(spec));
  EXPECT_NE(r.out.find("action delay 3 control steps"), std::string::npos) << r.out;
  const armenv::sim::EnvConfig fitted = armenv::sim::ParseEnvConfigYaml(ReadText(env), env);
  EXPECT_EQ(fitted.actuators.action_delay, 3);
  const armenv::dynamics::Model arm = armenv::dynamics::LoadModel(kSpec);
  for (int k = 0; k < 5; ++k) {
    const double truth = k == 4 ? 0.01 : 0.02;
    const double tau = fitted.actuators.lag.For(arm.bodies[k].joint_name);
    EXPECT_NEAR(tau, truth, 0.05 * truth) << k;
  }
  const nlohmann::json j = nlohmann::json::parse(ReadText(report));
  EXPECT_TRUE(j["actuator"]["fitted"].get<bool>());
  EXPECT_EQ(j["actuator"]["joints"].size(), 5u);
  EXPECT_TRUE(j["actuator"]["joints"][0]["well_identified"].get<bool>());
  // position-target data (sysid excite's) have no torque commands: the report says so, and
  // --config-out is refused with one line before anything is written
  const std::string excite = TempPath("lag_excite.h5"), khz = KhzConfig();
  r = RunCommand(kArmenv + " sysid excite --model " + kMjcf + " --config " + khz + " --spec " +
                 kSpec + " --duration 10 --candidates 20 --refine 0 -o " + excite);
  ASSERT_EQ(r.code, 0) << r.err;
  r = RunCommand(kArmenv + " sysid fit --data " + excite + " --spec " + kSpec + " -o " + spec);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("actuator lag: not fitted: the commands are position actions"),
            std::string::npos)
      << r.out;
  const std::string never = TempPath("never_env.yaml"), never_spec = TempPath("never_spec.yaml");
  r = RunCommand(kArmenv + " sysid fit --data " + excite + " --spec " + kSpec + " -o " +
                 never_spec + " --config-out " + never);
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("the actuator lag cannot be fitted"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(Exists(never));
  EXPECT_FALSE(Exists(never_spec));
  // --actuator-only without --config-out, or with -o: usage errors
  r = RunCommand(kArmenv + " sysid fit --data " + data + " --spec " + kSpec + " --actuator-only");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("--actuator-only needs --config-out"), std::string::npos) << r.err;
  r = RunCommand(kArmenv + " sysid fit --data " + data + " --spec " + kSpec +
                 " --actuator-only --config-out " + never + " -o " + never_spec);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_FALSE(Exists(never));
}

TEST(SysidCommand, FitRefusesBadInputWithoutOutput) {
  const std::string out = TempPath("never.yaml");
  std::remove(out.c_str());
  auto fit = [&](const std::string& data, const std::string& extra = "") {
    return RunCommand(kArmenv + " sysid fit --data " + data + " --spec " + kSpec + " -o " + out +
                      extra);
  };
  // an empty file, a FIFO, a missing file, a directory
  const std::string empty = TempPath("empty.h5"), fifo = TempPath("fifo.h5");
  std::ofstream(empty).close();
  std::remove(fifo.c_str());
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  for (const std::string& bad :
       {empty, fifo, TempPath("missing.h5"), ::testing::TempDir(), std::string("/dev/null")}) {
    const Result r = fit(bad);
    EXPECT_EQ(r.code, 1) << bad << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_NE(r.err.find(bad), std::string::npos) << r.err;
  }
  std::remove(fifo.c_str());
  // a recording with too little excitation: zero torques, the arm falls and lies on its limits
  const std::string still = TempPath("still.h5"), config = KhzConfig();
  Result r =
      RunCommand(kArmenv + " rollout --model " + kMjcf + " --config " + config +
                 " --policy zero --task none --max-episode-steps 300 --quiet --out " + still);
  ASSERT_EQ(r.code, 0) << r.err;
  r = fit(still);
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_TRUE(r.err.find("too little") != std::string::npos) << r.err;
  // data of another arm (tests/testdata/env_arm5.xml under random torques): refused, one line
  const std::string other = TempPath("other.h5");
  r = RunCommand(kArmenv + " rollout --model " + ARMENV_SOURCE_DIR +
                 "/tests/testdata/env_arm5.xml --config " + config +
                 " --policy random --task none --max-episode-steps 2000 --quiet --out " + other);
  ASSERT_EQ(r.code, 0) << r.err;
  // its joint names are not the spec's: the first is named
  r = fit(other);
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("joint 0 is 'joint1', the spec's is 'base_link_link_01'"), std::string::npos)
      << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  // the same file as one written before datasets carried joint names: it loads with a
  // warning, and the fit finds no consistent model (one line)
  {
    const hid_t f = H5Fopen(other.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    ASSERT_GE(H5Adelete(f, "joint_names"), 0);
    H5Fclose(f);
  }
  r = fit(other);
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("carries no joint names"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("do not fit this spec"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 2) << r.err;
  // bad --noise and --seconds: usage errors naming the flag, no output
  for (const std::string bad : {" --noise 1e-3,1e-3", " --noise 1e-3,x,1e-3", " --noise -1,0,0",
                                " --noise 0,0,0,0", " --seconds -1", " --seconds nan"}) {
    r = fit(still, bad);
    EXPECT_EQ(r.code, 2) << bad << ": " << r.err;
    EXPECT_NE(r.err.find(bad.substr(3, bad.find(' ', 3) - 3)), std::string::npos) << r.err;
  }
  // --heldout-csv without --heldout
  r = fit(still, " --heldout-csv " + TempPath("never.csv"));
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("--heldout-csv needs --heldout"), std::string::npos) << r.err;
  // an output that is a directory: a usage error before anything runs
  r = RunCommand(kArmenv + " sysid fit --data " + still + " --spec " + kSpec + " -o " +
                 ::testing::TempDir());
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_FALSE(Exists(out));
}

}  // namespace
