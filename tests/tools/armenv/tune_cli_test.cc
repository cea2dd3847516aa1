// armenv tune / armenv curves / scripts/plot_response.py end to end on the small test arm:
// exit codes for bad input, the YAML read back with an explicit i_clamp on every controller,
// CSV per joint, and the charts.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "mjcf/controllers/ros_controllers.h"

namespace armenv {
namespace {

const std::string kSource = ARMENV_SOURCE_DIR;
const std::string kArmenv = std::string(ARMENV_BINARY_DIR) + "/bin/armenv";
const std::string kModel = kSource + "/tests/testdata/env_arm5.xml";

class TuneCli : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/armenv_tune_cli_XXXXXX";
    ASSERT_NE(mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
  }
  void TearDown() override { (void)std::system(("rm -rf '" + dir_ + "'").c_str()); }
  // (shell command) => exit code, stderr kept in err_
  int Run(const std::string& cmd) {
    const int status =
        std::system((cmd + " >'" + dir_ + "/out.txt' 2>'" + dir_ + "/err.txt'").c_str());
    err_ = Read(dir_ + "/err.txt");
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  static std::string Read(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
  }
  std::string dir_;
  std::string err_;
};

TEST_F(TuneCli, UsageAndInputErrors) {
  EXPECT_EQ(Run(kArmenv + " tune --model " + kModel + " --out x.yaml"), 2);  // no --method
  EXPECT_EQ(Run(kArmenv + " tune --model " + kModel + " --method zn-foo --out x.yaml"), 2);
  EXPECT_EQ(
      Run(kArmenv + " tune --model " + kModel + " --method refine --type PDX --out " + dir_ + "/x"),
      2);
  // Tables 3 and 4 have no PD row: a usage error before any experiment
  for (const char* method : {"zn-step", "zn-ultimate"}) {
    EXPECT_EQ(Run(kArmenv + " tune --model " + kModel + " --method " + method +
                  " --type PD --out " + dir_ + "/x.yaml"),
              2);
    EXPECT_NE(err_.find("PD"), std::string::npos) << err_;
  }
  EXPECT_EQ(Run(kArmenv + " tune --model " + kModel + " --method zn-ultimate --actuator-lag -1 " +
                "--out " + dir_ + "/x.yaml"),
            2);
  EXPECT_EQ(Run(kArmenv + " tune --model " + kModel + " --method refine --joint nope --out " +
                dir_ + "/x.yaml"),
            1);
  EXPECT_NE(err_.find("nope"), std::string::npos) << err_;
  EXPECT_EQ(Run(kArmenv + " tune --model /no/such.xml --method refine --out " + dir_ + "/x"), 1);
  EXPECT_EQ(Run(kArmenv + " curves --model " + kModel), 2);  // no --out
  // --samples is bounded: 2^31-1 drawn arms per closed-loop step would run for years
  const std::string draws = dir_ + "/draws.yaml";
  std::ofstream(draws) << "mass: {scale: {uniform: [0.9, 1.1]}}\n";
  EXPECT_EQ(Run(kArmenv + " tune --model " + kModel + " --method refine --randomize " + draws +
                " --samples 2147483647 --out " + dir_ + "/x.yaml"),
            2);
  EXPECT_NE(err_.find("--samples must be 1..1000"), std::string::npos) << err_;
}

TEST_F(TuneCli, RefineWritesYamlWithExplicitClamps) {
  const std::string out = dir_ + "/tuned.yaml";
  ASSERT_EQ(Run(kArmenv + " tune --model " + kModel + " --joint joint3 --method refine --out " +
                out + " --report " + dir_ + "/report.md"),
            0)
      << err_;
  const std::string text = Read(out);
  const ControllersConfig c = ParseControllersYaml(text, out);
  ASSERT_EQ(c.position_controllers.size(), 5u);
  for (const auto& pc : c.position_controllers) {
    EXPECT_TRUE(pc.pid.has_i_clamp) << pc.joint;  // written explicitly, always
  }
  // the tuned joint's clamp is its effort limit (60 N·m in the test arm), the others unchanged
  const JointPositionControllerConfig* j3 = c.FindJoint("joint3");
  ASSERT_NE(j3, nullptr);
  EXPECT_EQ(j3->pid.i_clamp_max, 60);
  EXPECT_EQ(c.FindJoint("joint1")->pid.p, 300);
  EXPECT_NE(Read(dir_ + "/report.md").find("| joint3 | start |"), std::string::npos);
}

TEST_F(TuneCli, UltimateOnARigidJointFailsWithAReason) {
  EXPECT_EQ(Run(kArmenv + " tune --model " + kModel + " --joint joint4 --method zn-ultimate " +
                "--actuator-lag 0 --out " + dir_ + "/u.yaml"),
            1);
  EXPECT_NE(err_.find("joint4"), std::string::npos) << err_;
  EXPECT_NE(err_.find("ultimate gain"), std::string::npos) << err_;
  EXPECT_NE(err_.find("--actuator-lag"), std::string::npos) << err_;
}

TEST_F(TuneCli, UltimateWithTheDefaultActuatorLag) {
  const std::string out = dir_ + "/u.yaml";
  ASSERT_EQ(Run(kArmenv + " tune --model " + kModel + " --joint joint4 --method zn-ultimate " +
                "--out " + out + " --report " + dir_ + "/report.md"),
            0)
      << err_;
  const std::string report = Read(dir_ + "/report.md");
  EXPECT_NE(report.find("Ku = "), std::string::npos) << report;
  EXPECT_NE(report.find("actuator lag 0.02 s"), std::string::npos) << report;
  EXPECT_NE(Read(out).find("for an actuator lag of 0.02 s"), std::string::npos);
  const ControllersConfig c = ParseControllersYaml(Read(out), out);
  EXPECT_GT(c.FindJoint("joint4")->pid.i, 0);
}

TEST_F(TuneCli, RefineHonoursTheType) {
  const std::string out = dir_ + "/pd.yaml";
  ASSERT_EQ(Run(kArmenv + " tune --model " + kModel + " --joint joint3 --method refine " +
                "--type PD --out " + out),
            0)
      << err_;
  const ControllersConfig pd = ParseControllersYaml(Read(out), out);
  EXPECT_EQ(pd.FindJoint("joint3")->pid.i, 0);
  EXPECT_GT(pd.FindJoint("joint3")->pid.d, 0);
  EXPECT_EQ(pd.FindJoint("joint1")->pid.i, 100);  // not tuned: unchanged
  ASSERT_EQ(Run(kArmenv + " tune --model " + kModel + " --joint joint3 --method refine " +
                "--type P --out " + out),
            0)
      << err_;
  const ControllersConfig p = ParseControllersYaml(Read(out), out);
  EXPECT_EQ(p.FindJoint("joint3")->pid.i, 0);
  EXPECT_EQ(p.FindJoint("joint3")->pid.d, 0);
  EXPECT_GT(p.FindJoint("joint3")->pid.p, 0);
}

TEST_F(TuneCli, CurvesAndCharts) {
  ASSERT_EQ(Run(kArmenv + " curves --model " + kModel + " --out " + dir_ + "/c --duration 1"), 0)
      << err_;
  const std::string csv = Read(dir_ + "/c/joint4.csv");
  ASSERT_EQ(csv.rfind("time,command,position,error,control\n", 0), 0u);
  int rows = 0;
  for (char ch : csv) rows += ch == '\n';
  EXPECT_EQ(rows, 1 + 1000);  // header + 1 s at 1 ms
  if (access("/usr/bin/python3", X_OK) != 0) GTEST_SKIP() << "no /usr/bin/python3";
  const std::string plot = "/usr/bin/python3 " + kSource + "/scripts/plot_response.py ";
  ASSERT_EQ(Run(plot + dir_ + "/c --joints joint4 --out " + dir_ + "/charts"), 0) << err_;
  EXPECT_EQ(Read(dir_ + "/charts/joint4.png").rfind("\x89PNG", 0), 0u);
  EXPECT_NE(Read(dir_ + "/charts/joint4.svg").find("<svg"), std::string::npos);
  // a broken CSV is named with its line
  std::ofstream(dir_ + "/c/joint2.csv") << "time,command,position,error,control\n0,1,2,x,4\n";
  EXPECT_EQ(Run(plot + dir_ + "/c --joints joint2 --out " + dir_ + "/charts"), 1);
  EXPECT_NE(err_.find("joint2.csv:2"), std::string::npos) << err_;
}

}  // namespace
}  // namespace armenv
