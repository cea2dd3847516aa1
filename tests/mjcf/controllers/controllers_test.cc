// ros_control YAML: the paper's Table 6 file, control_toolbox's gain rules, errors with lines,
// and write -> parse round trips.
#include "mjcf/controllers/ros_controllers.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace armenv {
namespace {

const std::string kPaperYaml =
    std::string(ARMENV_SOURCE_DIR) + "/mjcf/models/paper_arm5_controllers.yaml";

// (text) => the ControllersError message, or "" when parsing succeeded
std::string ErrorOf(const std::string& text) {
  try {
    (void)ParseControllersYaml(text, "test.yaml");
  } catch (const ControllersError& e) {
    return e.what();
  }
  return "";
}

bool Contains(const std::string& haystack, const std::string& needle) {
  return haystack.find(needle) != std::string::npos;
}

TEST(Controllers, PaperTable6LoadsWithExactGains) {
  const ControllersConfig c = LoadControllersFile(kPaperYaml);
  ASSERT_EQ(c.joint_state_controllers.size(), 1u);
  EXPECT_EQ(c.joint_state_controllers[0].name, "joint_state_controller");
  EXPECT_EQ(c.joint_state_controllers[0].publish_rate, 50.0);
  // Table 6: joint, Kp, Ki, Kd
  struct Row {
    const char* joint;
    double p, i, d;
  };
  const std::vector<Row> table6 = {{"base_link_link_01", 2000, 100, 500},
                                   {"link_01_link_02", 50000, 100, 2000},
                                   {"link_02_link_03", 20000, 50, 1000},
                                   {"link_03_link_04", 2000, 50, 200},
                                   {"link_04_link_05", 700, 50, 70}};
  ASSERT_EQ(c.position_controllers.size(), table6.size());
  for (size_t k = 0; k < table6.size(); ++k) {
    const auto& pc = c.position_controllers[k];
    EXPECT_EQ(pc.name, "joint" + std::to_string(k + 1) + "_position_controller");
    EXPECT_EQ(pc.joint, table6[k].joint);
    EXPECT_EQ(pc.pid.p, table6[k].p);
    EXPECT_EQ(pc.pid.i, table6[k].i);
    EXPECT_EQ(pc.pid.d, table6[k].d);
    // no i_clamp in the paper: control_toolbox's default clamp is 0 on both sides
    EXPECT_FALSE(pc.pid.has_i_clamp);
    EXPECT_EQ(pc.pid.i_clamp_min, 0.0);
    EXPECT_EQ(pc.pid.i_clamp_max, 0.0);
    EXPECT_FALSE(pc.pid.antiwindup);
    EXPECT_EQ(c.FindJoint(table6[k].joint), &pc);
  }
  // one warning per controller whose non-zero i has no clamp, naming the line
  ASSERT_EQ(c.warnings.size(), table6.size());
  EXPECT_TRUE(Contains(c.warnings[0], "paper_arm5_controllers.yaml:10: ")) << c.warnings[0];
  EXPECT_TRUE(Contains(c.warnings[0], "runs as PD")) << c.warnings[0];
}

TEST(Controllers, ClampRulesFollowControlToolbox) {
  const ControllersConfig c = ParseControllersYaml(R"(
a:
  type: effort_controllers/JointPositionController
  joint: j1
  pid: {p: 1, i: 2, i_clamp: -5}
b:
  type: effort_controllers/JointPositionController
  joint: j2
  pid: {p: 1, i_clamp: 4, i_clamp_min: 3, antiwindup: true}
c:
  type: effort_controllers/JointPositionController
  joint: j3
  pid: {p: 1, i_clamp_max: -2}
)");
  ASSERT_EQ(c.position_controllers.size(), 3u);
  // i_clamp gives [-|v|, |v|]; d defaults to 0
  EXPECT_EQ(c.position_controllers[0].pid.i_clamp_min, -5.0);
  EXPECT_EQ(c.position_controllers[0].pid.i_clamp_max, 5.0);
  EXPECT_EQ(c.position_controllers[0].pid.d, 0.0);
  EXPECT_TRUE(c.position_controllers[0].pid.has_i_clamp);
  // i_clamp_min overrides the lower side and is forced <= 0; i defaults to 0
  EXPECT_EQ(c.position_controllers[1].pid.i_clamp_min, -3.0);
  EXPECT_EQ(c.position_controllers[1].pid.i_clamp_max, 4.0);
  EXPECT_EQ(c.position_controllers[1].pid.i, 0.0);
  EXPECT_TRUE(c.position_controllers[1].pid.antiwindup);
  // i_clamp_max is forced >= 0, the other side keeps the i_clamp default 0
  EXPECT_EQ(c.position_controllers[2].pid.i_clamp_min, 0.0);
  EXPECT_EQ(c.position_controllers[2].pid.i_clamp_max, 2.0);
  // no i without clamp here, so no warning
  EXPECT_TRUE(c.warnings.empty());
}

TEST(Controllers, NamespacedControllersAreFound) {
  const ControllersConfig c = ParseControllersYaml(R"(
arm:
  joint_state_controller: {type: joint_state_controller/JointStateController, publish_rate: 100}
  j1_controller:
    type: effort_controllers/JointPositionController
    joint: j1
    pid: {p: 10, d: 1}
)");
  ASSERT_EQ(c.joint_state_controllers.size(), 1u);
  EXPECT_EQ(c.joint_state_controllers[0].publish_rate, 100.0);
  ASSERT_EQ(c.position_controllers.size(), 1u);
  EXPECT_EQ(c.position_controllers[0].line, 4);
}

TEST(Controllers, ErrorsNameTheLine) {
  // unknown controller type: the line of the type
  std::string e = ErrorOf("c:\n  type: velocity_controllers/JointVelocityController\n  joint: j\n");
  EXPECT_TRUE(Contains(e, "test.yaml:2: ")) << e;
  EXPECT_TRUE(Contains(e, "unknown controller type 'velocity_controllers/JointVelocityController'"))
      << e;
  // missing gains
  e = ErrorOf("x: 1\n");
  EXPECT_TRUE(Contains(e, "test.yaml:1: ")) << e;
  e = ErrorOf("\n\nc:\n  type: effort_controllers/JointPositionController\n  joint: j\n");
  EXPECT_TRUE(Contains(e, "test.yaml:3: ")) << e;
  EXPECT_TRUE(Contains(e, "missing gains")) << e;
  e = ErrorOf(
      "c:\n  type: effort_controllers/JointPositionController\n  joint: j\n  pid: {i: 1}\n");
  EXPECT_TRUE(Contains(e, "test.yaml:4: ")) << e;
  EXPECT_TRUE(Contains(e, "missing gain 'p'")) << e;
  // bad numbers
  e = ErrorOf(
      "c:\n  type: effort_controllers/JointPositionController\n  joint: j\n  pid: {p: abc}\n");
  EXPECT_TRUE(Contains(e, "test.yaml:4: ")) << e;
  EXPECT_TRUE(Contains(e, "pid.p must be a finite number, got 'abc'")) << e;
  e = ErrorOf(
      "c:\n  type: effort_controllers/JointPositionController\n  joint: j\n  pid: {p: .inf}\n");
  EXPECT_TRUE(Contains(e, "finite")) << e;
  e = ErrorOf(
      "c:\n  type: effort_controllers/JointPositionController\n  joint: j\n  pid: {p: nan}\n");
  EXPECT_TRUE(Contains(e, "finite")) << e;
  // missing joint, missing publish_rate, bad publish_rate
  e = ErrorOf("c:\n  type: effort_controllers/JointPositionController\n  pid: {p: 1}\n");
  EXPECT_TRUE(Contains(e, "test.yaml:1: c: missing 'joint'")) << e;
  e = ErrorOf("s:\n  type: joint_state_controller/JointStateController\n");
  EXPECT_TRUE(Contains(e, "missing 'publish_rate'")) << e;
  e = ErrorOf("s:\n  type: joint_state_controller/JointStateController\n  publish_rate: -3\n");
  EXPECT_TRUE(Contains(e, "test.yaml:3: ")) << e;
  // a joint driven twice
  e = ErrorOf(
      "a: {type: effort_controllers/JointPositionController, joint: j, pid: {p: 1}}\n"
      "b: {type: effort_controllers/JointPositionController, joint: j, pid: {p: 2}}\n");
  EXPECT_TRUE(Contains(e, "test.yaml:2: b: joint 'j' is already driven by 'a' (line 1)")) << e;
  // a key given twice is refused with both lines, at any depth
  e = ErrorOf(
      "a:\n  type: effort_controllers/JointPositionController\n  joint: j\n  pid: {p: 1, p: 2}\n");
  EXPECT_TRUE(Contains(e, "test.yaml:4: duplicate key 'p' in a.pid (first at line 4)")) << e;
  e = ErrorOf(
      "a: {type: effort_controllers/JointPositionController, joint: j, pid: {p: 1}}\n"
      "a: {type: effort_controllers/JointPositionController, joint: k, pid: {p: 2}}\n");
  EXPECT_TRUE(Contains(e, "test.yaml:2: duplicate key 'a' (first at line 1)")) << e;
  // YAML syntax errors carry the line too
  e = ErrorOf("a:\n  type: [unclosed\n  joint: j\n");
  EXPECT_TRUE(Contains(e, "YAML syntax error")) << e;
  EXPECT_TRUE(Contains(e, "test.yaml:")) << e;
  // empty and non-map files
  EXPECT_TRUE(Contains(ErrorOf(""), "empty")) << ErrorOf("");
  EXPECT_TRUE(Contains(ErrorOf("- a\n- b\n"), "expected a map")) << ErrorOf("- a\n- b\n");
}

TEST(Controllers, UnknownJointIsAnErrorWithLine) {
  const ControllersConfig c = LoadControllersFile(kPaperYaml);
  const std::vector<std::string> joints = {"base_link_link_01", "link_01_link_02",
                                           "link_02_link_03", "link_03_link_04"};
  try {
    CheckControllerJoints(c, joints);
    FAIL() << "expected ControllersError";
  } catch (const ControllersError& e) {
    const std::string what = e.what();
    EXPECT_TRUE(Contains(what,
                         "paper_arm5_controllers.yaml:23: joint5_position_controller: "
                         "unknown joint 'link_04_link_05'"))
        << what;
  }
  std::vector<std::string> all = joints;
  all.push_back("link_04_link_05");
  EXPECT_NO_THROW(CheckControllerJoints(c, all));
}

TEST(Controllers, MissingFileIsAnError) {
  EXPECT_THROW((void)LoadControllersFile("/nonexistent/controllers.yaml"), ControllersError);
}

TEST(Controllers, WriteThenParseGivesTheSameValues) {
  ControllersConfig c;
  c.joint_state_controllers.push_back({"joint_state_controller", 50, 0});
  JointPositionControllerConfig a;
  a.name = "joint1_position_controller";
  a.joint = "base_link_link_01";
  a.pid = {2000.5, 0.1, 1e-7, -3.25, 3.25, true, true};
  JointPositionControllerConfig b;
  b.name = "odd: name";
  b.joint = "j \"2\"";
  b.pid = {1.0 / 3.0, 123456.789, 0, -1, 2, false, true};
  c.position_controllers = {a, b};
  const std::string text = WriteControllersYaml(c, "generated by a test\nsecond line");
  EXPECT_EQ(text.rfind("# generated by a test\n# second line\n", 0), 0u) << text;
  const ControllersConfig r = ParseControllersYaml(text, "written.yaml");
  EXPECT_TRUE(r.warnings.empty());
  ASSERT_EQ(r.joint_state_controllers.size(), 1u);
  EXPECT_EQ(r.joint_state_controllers[0].publish_rate, 50.0);
  ASSERT_EQ(r.position_controllers.size(), 2u);
  for (size_t k = 0; k < 2; ++k) {
    const auto& w = c.position_controllers[k];
    const auto& g = r.position_controllers[k];
    EXPECT_EQ(g.name, w.name);
    EXPECT_EQ(g.joint, w.joint);
    EXPECT_EQ(g.pid.p, w.pid.p);
    EXPECT_EQ(g.pid.i, w.pid.i);
    EXPECT_EQ(g.pid.d, w.pid.d);
    EXPECT_EQ(g.pid.i_clamp_min, w.pid.i_clamp_min);
    EXPECT_EQ(g.pid.i_clamp_max, w.pid.i_clamp_max);
    EXPECT_EQ(g.pid.antiwindup, w.pid.antiwindup);
    EXPECT_TRUE(g.pid.has_i_clamp);
  }
  // writing the paper's file and reading it back keeps its (zero) clamps explicit
  const ControllersConfig paper = LoadControllersFile(kPaperYaml);
  const ControllersConfig again = ParseControllersYaml(WriteControllersYaml(paper));
  ASSERT_EQ(again.position_controllers.size(), 5u);
  EXPECT_TRUE(again.position_controllers[0].pid.has_i_clamp);
  EXPECT_EQ(again.position_controllers[1].pid.p, 50000.0);
  EXPECT_EQ(again.position_controllers[1].pid.i_clamp_max, 0.0);
}

// ROS 1 gripper_action_controller, effort interface: gains under gains/JOINT, a max effort
const char* const kGripper = R"(gripper_controller:
  type: effort_controllers/GripperActionController
  joint: finger
  gains:
    finger: {p: 1000.0, i: 0, d: 15.0}
  max_effort: 20
  goal_tolerance: 0.001
  action_monitor_rate: 20
)";

TEST(Controllers, GripperActionControllerIsAPositionPidWithAMaxEffort) {
  const ControllersConfig c = ParseControllersYaml(kGripper, "test.yaml");
  ASSERT_EQ(c.position_controllers.size(), 1u);
  const JointPositionControllerConfig& g = c.position_controllers[0];
  EXPECT_TRUE(g.gripper);
  EXPECT_EQ(g.name, "gripper_controller");
  EXPECT_EQ(g.joint, "finger");
  EXPECT_EQ(g.line, 1);
  EXPECT_EQ(g.pid.p, 1000.0);
  EXPECT_EQ(g.pid.d, 15.0);
  EXPECT_EQ(g.max_effort, 20.0);
  EXPECT_EQ(g.goal_tolerance, 0.001);
  // ROS's defaults where not given
  EXPECT_EQ(g.stall_velocity_threshold, 0.001);
  EXPECT_EQ(g.stall_timeout, 1.0);
  EXPECT_EQ(c.FindJoint("finger"), &g);
  EXPECT_TRUE(c.warnings.empty());
  // written and read back: the same values, still a gripper controller
  const ControllersConfig r = ParseControllersYaml(WriteControllersYaml(c), "written.yaml");
  ASSERT_EQ(r.position_controllers.size(), 1u);
  const JointPositionControllerConfig& w = r.position_controllers[0];
  EXPECT_TRUE(w.gripper);
  EXPECT_EQ(w.joint, g.joint);
  EXPECT_EQ(w.pid.p, g.pid.p);
  EXPECT_EQ(w.pid.d, g.pid.d);
  EXPECT_EQ(w.max_effort, g.max_effort);
  EXPECT_EQ(w.goal_tolerance, g.goal_tolerance);
  EXPECT_EQ(w.stall_velocity_threshold, g.stall_velocity_threshold);
  EXPECT_EQ(w.stall_timeout, g.stall_timeout);
}

TEST(Controllers, GripperErrorsNameTheLine) {
  const std::string head =
      "gripper_controller:\n  type: effort_controllers/GripperActionController\n";
  std::string e = ErrorOf(head + "  joint: finger\n  max_effort: 20\n");
  EXPECT_TRUE(Contains(e, "test.yaml:1: gripper_controller: missing gains")) << e;
  e = ErrorOf(head + "  joint: finger\n  gains:\n    other: {p: 1}\n  max_effort: 20\n");
  EXPECT_TRUE(Contains(e, "test.yaml:5: gripper_controller: missing gains")) << e;
  e = ErrorOf(head +
              "  joint: finger\n  gains:\n    finger: {p: 1}\n    other: {p: 1}\n"
              "  max_effort: 20\n");
  EXPECT_TRUE(Contains(e, "test.yaml:6: gripper_controller: gains for joint 'other'")) << e;
  e = ErrorOf(head + "  joint: finger\n  gains:\n    finger: {p: 1}\n");
  EXPECT_TRUE(Contains(e, "test.yaml:1: gripper_controller: missing 'max_effort'")) << e;
  e = ErrorOf(head + "  joint: finger\n  gains:\n    finger: {p: 1}\n  max_effort: -5\n");
  EXPECT_TRUE(Contains(e, "test.yaml:6: gripper_controller: max_effort must be > 0")) << e;
  e = ErrorOf(head + "  joint: finger\n  gains:\n    finger: {i: 1}\n  max_effort: 5\n");
  EXPECT_TRUE(Contains(e, "test.yaml:5: ")) << e;
  EXPECT_TRUE(Contains(e, "missing gain 'p'")) << e;
  e = ErrorOf(head + "  gains:\n    finger: {p: 1}\n  max_effort: 5\n");
  EXPECT_TRUE(Contains(e, "test.yaml:1: gripper_controller: missing 'joint'")) << e;
  // one joint, two controllers
  e = ErrorOf(
      std::string(kGripper) +
      "f: {type: effort_controllers/JointPositionController, joint: finger, pid: {p: 1}}\n");
  EXPECT_TRUE(Contains(e, "test.yaml:9: f: joint 'finger' is already driven by")) << e;
  // an unknown key is a warning, as for pid keys
  const ControllersConfig c = ParseControllersYaml(std::string(kGripper) + "  speed: 3\n");
  ASSERT_EQ(c.warnings.size(), 1u);
  EXPECT_TRUE(Contains(c.warnings[0], "unknown key 'speed'")) << c.warnings[0];
}

}  // namespace
}  // namespace armenv
