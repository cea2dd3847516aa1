// The paper's Table 6 controllers under the env: exact gains, and the integral term stays 0
// (no i_clamp => clamp 0 under control_toolbox), as it did under ROS.
#include <gtest/gtest.h>

#include <cmath>

#include "tests/env/sim_test_util.h"

namespace armenv::sim {
namespace {

// the paper YAML with its joint names mapped onto the test arm's joints
std::string PaperYamlForTestArm() {
  std::string yaml =
      testing::ReadText(testing::SourcePath("mjcf/models/paper_arm5_controllers.yaml"));
  const char* paper[] = {"base_link_link_01", "link_01_link_02", "link_02_link_03",
                         "link_03_link_04", "link_04_link_05"};
  for (int k = 0; k < 5; ++k) {
    const std::string from = paper[k], to = "joint" + std::to_string(k + 1);
    yaml.replace(yaml.find(from), from.size(), to);
  }
  return yaml;
}

TEST(SimPaperGains, Table6RunsAsPdWithTheIntegralTermAtZero) {
  EnvConfig c;
  auto arm = ArmModel::FromStrings(testing::TestArmXml(), PaperYamlForTestArm(), c, "arm.xml",
                                   "paper_arm5_controllers.yaml");
  // exact gains from Table 6, clamp 0, and the PD warning for each joint
  const double table6[5][3] = {
      {2000, 100, 500}, {50000, 100, 2000}, {20000, 50, 1000}, {2000, 50, 200}, {700, 50, 70}};
  for (int k = 0; k < 5; ++k) {
    const PidGains& g = arm->joints()[k].gains;
    EXPECT_EQ(g.p, table6[k][0]);
    EXPECT_EQ(g.i, table6[k][1]);
    EXPECT_EQ(g.d, table6[k][2]);
    EXPECT_EQ(g.i_clamp_min, 0.0);
    EXPECT_EQ(g.i_clamp_max, 0.0);
  }
  EXPECT_EQ(arm->warnings().size(), 5u);
  // under a steady error the integrated error grows but the command is exactly P + D
  Env env(arm);
  env.Reset(1);
  for (int k = 0; k < 10; ++k) (void)env.Step(ActionMode::kPosition, {0.1, 0.2, -0.1, 0.3, 0.5});
  for (int k = 0; k < 5; ++k) {
    const PidState& s = env.pid_states()[k];
    const PidGains& g = arm->joints()[k].gains;
    EXPECT_NE(s.i_error, 0.0) << "joint " << k + 1;
    EXPECT_EQ(s.command, g.p * s.p_error + g.d * s.d_error) << "joint " << k + 1;
  }
}

}  // namespace
}  // namespace armenv::sim
