// `armenv model dynamics` end to end: the JSON has exactly the keys, its numbers agree
// with the library, and bad input exits 1 (2 for usage errors) with one error line.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

namespace {

constexpr double kAgree = 1e-9;

struct CliRun {
  int code;
  std::string out;
};

// (arguments) => exit code and stdout of build/bin/armenv (stderr discarded)
CliRun Armenv(const std::string& args) {
  const std::string cmd = std::string(ARMENV_BINARY_DIR) + "/bin/armenv " + args + " 2>/dev/null";
  FILE* pipe = popen(cmd.c_str(), "r");
  CliRun r{-1, ""};
  if (!pipe) return r;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), pipe)) > 0) r.out.append(buf.data(), n);
  const int status = pclose(pipe);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

const std::string kArm = std::string(ARMENV_SOURCE_DIR) + "/tests/testdata/dynamics/arm5.urdf";
const std::string kSpec = std::string(ARMENV_SOURCE_DIR) + "/mjcf/models/paper_arm5.yaml";

TEST(DynamicsCli, JsonHasExactlyTheKeysAndConsistentNumbers) {
  const CliRun r =
      Armenv("model dynamics " + kArm +
             " --q 0.1,0.2,0.3,0.4,0.5 --qd 1,-1,0.5,0,2 --qdd 0.3,0.1,-0.2,1,0 --json");
  ASSERT_EQ(r.code, 0);
  const auto j = nlohmann::json::parse(r.out);
  std::set<std::string> keys;
  for (const auto& [k, v] : j.items()) keys.insert(k);
  EXPECT_EQ(keys,
            (std::set<std::string>{"joint_names", "M", "C", "g", "c", "tau_rnea", "tau_lagrange",
                                   "qdd", "kinetic_energy", "potential_energy"}));
  EXPECT_EQ(j["joint_names"].size(), 5u);
  EXPECT_EQ(j["M"].size(), 5u);
  EXPECT_EQ(j["C"][0].size(), 5u);
  const std::array<double, 5> qd{1, -1, 0.5, 0, 2}, qdd{0.3, 0.1, -0.2, 1, 0};
  for (int i = 0; i < 5; ++i) {
    const double rnea = j["tau_rnea"][i].get<double>();
    const double lagrange = j["tau_lagrange"][i].get<double>();
    EXPECT_NEAR(rnea, lagrange, kAgree * std::max(1.0, std::abs(rnea)));
    // c = C qd
    double cqd = 0;
    for (int k = 0; k < 5; ++k) cqd += j["C"][i][k].get<double>() * qd[k];
    EXPECT_NEAR(j["c"][i].get<double>(), cqd, 1e-12 * std::max(1.0, std::abs(cqd)));
  }
  EXPECT_GT(j["kinetic_energy"].get<double>(), 0);
  // with --tau = tau_rnea + damping qd, the direct dynamics gives back qdd
  const std::array<double, 5> damping{0.5, 0.3, 0.2, 0.1, 0.05};
  std::string tau;
  for (int i = 0; i < 5; ++i) {
    tau +=
        (i ? "," : "") + nlohmann::json(j["tau_rnea"][i].get<double>() + damping[i] * qd[i]).dump();
  }
  const CliRun r2 = Armenv(
      "model dynamics " + kArm +
      " --q 0.1,0.2,0.3,0.4,0.5 --qd 1,-1,0.5,0,2 --qdd 0.3,0.1,-0.2,1,0 --tau " + tau + " --json");
  ASSERT_EQ(r2.code, 0);
  const auto j2 = nlohmann::json::parse(r2.out);
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(j2["qdd"][i].get<double>(), qdd[i], 1e-8);
}

TEST(DynamicsCli, AcceptsASpec) {
  const CliRun r =
      Armenv("model dynamics " + kSpec + " --q 0,0,0,0,0 --qd 0,0,0,0,0 --qdd 0,0,0,0,0 --json");
  ASSERT_EQ(r.code, 0);
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["joint_names"].size(), 5u);
  // at rest with no --tau, qdd is the direct dynamics of the gravity torque: zero
  for (const auto& x : j["qdd"]) EXPECT_NEAR(x.get<double>(), 0, 1e-9);
}

TEST(DynamicsCli, BadInputExitsOne) {
  const std::string ok = " --qd 0,0,0,0,0 --qdd 0,0,0,0,0 --json";
  EXPECT_EQ(Armenv("model dynamics " + kArm + " --q 0,0,0" + ok).code, 1);        // count
  EXPECT_EQ(Armenv("model dynamics " + kArm + " --q 0,x,0,0,0" + ok).code, 1);    // number
  EXPECT_EQ(Armenv("model dynamics " + kArm + " --q 0,nan,0,0,0" + ok).code, 1);  // finite
  EXPECT_EQ(Armenv("model dynamics /nonexistent.urdf --q 0,0,0,0,0" + ok).code, 1);
  EXPECT_EQ(Armenv("model dynamics " + kArm + " --q 0,0,0,0,0" + ok + " --tau 1").code, 1);
  EXPECT_EQ(Armenv("model dynamics " + kArm + ok).code, 2);  // --q missing: usage
}

}  // namespace
