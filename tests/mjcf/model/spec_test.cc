// The spec parser: the paper arm loads with the structure of Tables 1, 5 and 6, and every kind of
// bad spec gets one error naming the field and its line.
#include "mjcf/model/spec.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "base/kinematics/dh.h"

namespace armenv::model {
namespace {

constexpr double kPi = 3.14159265358979323846;

const std::string kPaperSpec = std::string(ARMENV_SOURCE_DIR) + "/mjcf/models/paper_arm5.yaml";

TEST(SpecTest, PaperArmStructure) {
  const RobotSpec spec = LoadSpecFile(kPaperSpec);
  EXPECT_EQ(spec.name, "paper_arm5");
  ASSERT_EQ(spec.joints.size(), 5u);
  ASSERT_EQ(spec.links.size(), 6u);
  // Table 6 joint names, links base_link, link_01..link_05
  const char* joints[] = {"base_link_link_01", "link_01_link_02", "link_02_link_03",
                          "link_03_link_04", "link_04_link_05"};
  const char* links[] = {"base_link", "link_01", "link_02", "link_03", "link_04", "link_05"};
  for (int i = 0; i < 5; ++i) EXPECT_EQ(spec.joints[i].name, joints[i]);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(spec.links[i].name, links[i]);
  // Table 1's structure: α2 = α3 = 0, a4 = d4 = 0 with the π/2 offset, joint 5 along d5
  EXPECT_EQ(spec.joints[1].dh.alpha, 0);
  EXPECT_EQ(spec.joints[2].dh.alpha, 0);
  EXPECT_EQ(spec.joints[1].dh.d, 0);
  EXPECT_EQ(spec.joints[2].dh.d, 0);
  EXPECT_EQ(spec.joints[3].dh.a, 0);
  EXPECT_EQ(spec.joints[3].dh.d, 0);
  EXPECT_DOUBLE_EQ(spec.joints[3].dh.theta_offset, kPi / 2);
  EXPECT_EQ(spec.joints[4].dh.a, 0);
  EXPECT_EQ(spec.joints[4].dh.alpha, 0);
  EXPECT_GT(spec.joints[4].dh.d, 0);
  // Table 5 shapes with density 1024
  EXPECT_NEAR(LinkMassProperties(spec.links[0]).mass, 1024, 1e-9);
  for (int i = 2; i <= 4; ++i) EXPECT_NEAR(LinkMassProperties(spec.links[i]).mass, 57.906, 5e-4);
  EXPECT_NEAR(LinkMassProperties(spec.links[5]).mass, 18.096, 5e-4);
  ASSERT_TRUE(spec.tool);
  EXPECT_EQ(spec.tool->name, "tool");
  EXPECT_EQ(spec.tool->link_index, 5);
}

// a small valid spec; each bad case edits one line of it
const char* kGood = R"(name: two_link
joints:
  - name: j1
    type: revolute
    dh: {a: 0.5, alpha: pi/2, d: 0.1, theta_offset: 0}
    limits: {lower: -1, upper: 1, velocity: 2, effort: 10}
  - name: j2
    type: prismatic
    dh: {a: 0, alpha: 0, d: 0.2, theta_offset: -pi/4}
    limits: {lower: 0, upper: 0.5, velocity: 1, effort: 100}
    dynamics: {damping: 0.1, friction: 0}
links:
  - name: base
    shapes:
      - box: {size: [1, 1, 1]}
        density: 10
  - name: l1
    color: [1, 0, 0, 1]
    shapes:
      - cylinder: {radius: 0.1, height: 0.5, axis: x}
        origin: {xyz: [-0.25, 0, 0]}
        mass: 2
  - name: l2
    shapes:
      - sphere: {radius: 0.05}
        density: 1000
      - inertial: {mass: 1, com: [0, 0, 0.1], inertia: {ixx: 0.01, iyy: 0.01, izz: 0.01}}
tool: {link: l2, xyz: [0, 0, 0.2]}
)";

// (text, line number 1-based, new line) => text with that line replaced
std::string ReplaceLine(const std::string& text, int line, const std::string& replacement) {
  std::string out;
  int n = 1;
  size_t start = 0;
  while (start <= text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    out += (n == line ? replacement : text.substr(start, end - start));
    if (end < text.size()) out += "\n";
    start = end + 1;
    ++n;
  }
  return out;
}

TEST(SpecTest, SmallSpecParses) {
  const RobotSpec spec = ParseSpec(kGood, "good.yaml");
  ASSERT_EQ(spec.joints.size(), 2u);
  EXPECT_DOUBLE_EQ(spec.joints[0].dh.alpha, kPi / 2);
  EXPECT_DOUBLE_EQ(spec.joints[1].dh.theta_offset, -kPi / 4);
  EXPECT_EQ(spec.joints[1].type, JointType::kPrismatic);
  EXPECT_EQ(spec.joints[1].damping, 0.1);
  EXPECT_EQ(spec.links[1].shapes[0].mass.value_or(0), 2);
  EXPECT_NEAR(LinkMassProperties(spec.links[1]).mass, 2, 1e-12);
  EXPECT_NEAR(LinkMassProperties(spec.links[1]).com.x(), -0.25, 1e-12);
  EXPECT_EQ(spec.links[2].shapes.size(), 2u);
  EXPECT_EQ(spec.tool->link_index, 2);
  EXPECT_EQ(spec.joints[1].line, 7);
}

struct BadCase {
  const char* what;
  int line;             // line of kGood to replace (0: use `text` as the whole spec)
  const char* text;     // the replacement line or the whole spec
  int error_line;       // expected line in the error
  const char* field;    // expected field in the error
  const char* message;  // expected words in the message
};

class BadSpecTest : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadSpecTest, NamesFieldAndLine) {
  const BadCase& c = GetParam();
  const std::string text = c.line > 0 ? ReplaceLine(kGood, c.line, c.text) : c.text;
  try {
    ParseSpec(text, "bad.yaml");
    FAIL() << c.what << ": no error for\n" << text;
  } catch (const SpecError& e) {
    EXPECT_EQ(e.file(), "bad.yaml");
    EXPECT_EQ(e.line(), c.error_line) << e.what();
    EXPECT_EQ(e.field(), c.field) << e.what();
    EXPECT_NE(std::string(e.what()).find(c.message), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).rfind("bad.yaml:" + std::to_string(c.error_line) + ":", 0), 0u)
        << e.what();
  }
}

const BadCase kBadCases[] = {
    // missing fields and unknown keys
    {"missing name", 3, "  - dynamics: {damping: 0}", 3, "joints[0].name",
     "missing required field"},
    {"missing dh entry", 5, "    dh: {a: 0.5, alpha: pi/2, d: 0.1}", 5, "joints[0].dh.theta_offset",
     "missing"},
    {"missing limits", 6, "", 3, "joints[0].limits", "missing"},
    {"unknown joint key", 6, "    limitz: {lower: -1, upper: 1, velocity: 2, effort: 10}", 6,
     "joints[0].limitz", "unknown key"},
    {"unknown top key", 1, "nmae: two_link", 1, "nmae", "unknown key"},
    {"missing density", 22, "", 20, "links[1].shapes[0]", "missing 'density' or 'mass'"},
    {"density and mass", 16, "        density: 10\n        mass: 3", 15, "links[0].shapes[0]",
     "not both"},
    {"unknown dh key", 5, "    dh: {a: 0.5, alpha: pi/2, d: 0.1, theta_offset: 0, beta: 1}", 5,
     "joints[0].dh.beta", "unknown key"},
    // negative or zero dimensions
    {"negative radius", 20, "      - cylinder: {radius: -0.1, height: 0.5, axis: x}", 20,
     "links[1].shapes[0].cylinder.radius", "must be > 0"},
    {"zero box edge", 15, "      - box: {size: [1, 0, 1]}", 15, "links[0].shapes[0].box.size[1]",
     "must be > 0"},
    {"zero density", 16, "        density: 0", 16, "links[0].shapes[0].density", "must be > 0"},
    {"negative effort", 6, "    limits: {lower: -1, upper: 1, velocity: 2, effort: -10}", 6,
     "joints[0].limits.effort", "must be > 0"},
    {"negative damping", 11, "    dynamics: {damping: -0.1, friction: 0}", 11,
     "joints[1].dynamics.damping", ">= 0"},
    {"lower above upper", 6, "    limits: {lower: 1, upper: -1, velocity: 2, effort: 10}", 6,
     "joints[0].limits.lower", "must be <"},
    // unknown shapes and types
    {"unknown shape", 25, "      - cone: {radius: 0.05}", 25, "links[2].shapes[0].cone",
     "unknown shape"},
    {"no shape", 25, "      - origin: {xyz: [0, 0, 0]}", 25, "links[2].shapes[0]",
     "missing the shape"},
    {"two shapes in one", 25, "      - sphere: {radius: 0.05}\n        box: {size: [1, 1, 1]}", 26,
     "links[2].shapes[0].box", "exactly one"},
    {"unknown joint type", 4, "    type: spherical", 4, "joints[0].type", "unknown joint type"},
    {"unknown axis", 20, "      - cylinder: {radius: 0.1, height: 0.5, axis: w}", 20,
     "links[1].shapes[0].cylinder.axis", "expected x, y or z"},
    // non-finite numbers and junk
    {"inf", 5, "    dh: {a: .inf, alpha: pi/2, d: 0.1, theta_offset: 0}", 5, "joints[0].dh.a",
     "finite"},
    {"nan", 5, "    dh: {a: 0.5, alpha: .nan, d: 0.1, theta_offset: 0}", 5, "joints[0].dh.alpha",
     "finite"},
    {"not a number", 5, "    dh: {a: 0.5, alpha: pi/2, d: ten, theta_offset: 0}", 5,
     "joints[0].dh.d", "expected a number"},
    {"bad pi form", 5, "    dh: {a: 0.5, alpha: pi/0, d: 0.1, theta_offset: 0}", 5,
     "joints[0].dh.alpha", "expected a number"},
    {"short list", 21, "        origin: {xyz: [-0.25, 0]}", 21, "links[1].shapes[0].origin.xyz",
     "expected 3 numbers"},
    // inconsistent counts and references
    {"bad inertia", 27, "      - inertial: {mass: 1, inertia: {ixx: 0.01, iyy: 0.01, izz: 0.05}}",
     27, "links[2].shapes[1].inertial.inertia", "triangle"},
    {"tool on missing link", 28, "tool: {link: l9}", 28, "tool.link", "no link named"},
    {"duplicate name", 7, "  - name: j1", 7, "joints[1].name", "duplicate name"},
    {"mass overflow", 20, "      - cylinder: {radius: 1e200, height: 0.5, axis: x}", 17, "links[1]",
     "link 'l1'"},
    {"colour out of range", 18, "    color: [1, 0, 2, 1]", 18, "links[1].color[2]", "[0, 1]"},
    {"yaml syntax", 5, "    dh: {a: 0.5, alpha: [pi/2, d: 0.1, theta_offset: 0}", 5, "",
     "YAML syntax"},
    // a key given twice is refused, not "the last one wins"
    {"duplicate key", 5, "    dh: {a: 0.5, alpha: pi/2, d: 0.1, theta_offset: 0, a: 0.7}", 5, "",
     "duplicate key 'a' in joints[0].dh (first at line 5)"},
    {"duplicate top key", 0, "name: a\nname: b\n", 2, "", "duplicate key 'name' (first at line 1)"},
    // issue 27: armature and an explicit link inertial (what armenv sysid fit writes)
    {"negative armature", 11, "    dynamics: {damping: 0.1, friction: 0, armature: -1}", 11,
     "joints[1].dynamics.armature", ">= 0"},
    {"link inertial breaks the triangle inequality", 24,
     "    inertial: {mass: 1, inertia: {ixx: 0.01, iyy: 0.01, izz: 0.05}}\n    shapes:", 24,
     "links[2].inertial.inertia", "triangle"},
    {"link inertial without mass", 24,
     "    inertial: {inertia: {ixx: 1, iyy: 1, izz: 1}}\n    shapes:", 24, "links[2].inertial.mass",
     "missing"},
};

TEST(SpecTest, ArmatureAndLinkInertial) {
  // a link inertial replaces its shapes' mass properties (they stay its geometry)
  std::string text =
      ReplaceLine(kGood, 11, "    dynamics: {damping: 0.1, friction: 0, armature: 0.25}");
  text = ReplaceLine(text, 24,
                     "    inertial: {mass: 3, com: [0.1, 0, 0], inertia: {ixx: 0.02, iyy: 0.03, "
                     "izz: 0.04, ixy: 0.001}}\n    shapes:");
  const RobotSpec spec = ParseSpec(text, "good.yaml");
  EXPECT_EQ(spec.joints[1].armature, 0.25);
  EXPECT_EQ(spec.joints[0].armature, 0);
  ASSERT_TRUE(spec.links[2].inertial.has_value());
  const MassProperties mp = LinkMassProperties(spec.links[2]);
  EXPECT_EQ(mp.mass, 3);
  EXPECT_EQ(mp.com.x(), 0.1);
  EXPECT_EQ(mp.inertia(0, 1), 0.001);
  EXPECT_EQ(spec.links[2].shapes.size(), 2u);
}

INSTANTIATE_TEST_SUITE_P(All, BadSpecTest, ::testing::ValuesIn(kBadCases),
                         [](const ::testing::TestParamInfo<BadCase>& info) {
                           std::string name = info.param.what;
                           for (char& ch : name)
                             if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
                           return name;
                         });

// the small spec with a gripper on its tool point; each bad gripper case edits one line of it
const std::string kGoodGripper = std::string(kGood) + R"(end_effector:
  type: parallel_jaw
  stroke: 0.08
  finger: {size: [0.02, 0.01, 0.05]}
  pad: {size: [0.02, 0.005, 0.02]}
  density: 2700
  limits: {velocity: 0.1, effort: 20}
)";

TEST(SpecTest, GripperParses) {
  const RobotSpec spec = ParseSpec(kGoodGripper, "good.yaml");
  ASSERT_TRUE(spec.gripper);
  const GripperSpec& g = *spec.gripper;
  EXPECT_EQ(g.name, "gripper");
  EXPECT_EQ(g.stroke, 0.08);
  EXPECT_EQ(g.closed_gap, 0);
  EXPECT_DOUBLE_EQ(g.travel(), 0.04);
  EXPECT_EQ(g.finger, Eigen::Vector3d(0.02, 0.01, 0.05));
  EXPECT_EQ(g.pad, Eigen::Vector3d(0.02, 0.005, 0.02));
  EXPECT_EQ(g.density, 2700);
  EXPECT_EQ(g.velocity, 0.1);
  EXPECT_EQ(g.effort, 20);
  EXPECT_EQ(g.damping, 0);
  EXPECT_DOUBLE_EQ(g.grip_depth(), 0.04);
  EXPECT_EQ(g.line, 30);
  EXPECT_EQ(g.left_joint(), "gripper_left_finger_joint");
  EXPECT_EQ(g.right_joint(), "gripper_right_finger_joint");
  // the finger links: finger and pad boxes of the gripper's density, mirrored in y
  const LinkSpec left = GripperFingerLink(spec, true), right = GripperFingerLink(spec, false);
  EXPECT_EQ(left.name, "gripper_left_finger");
  ASSERT_EQ(left.shapes.size(), 2u);
  const double mass = 2700 * (0.02 * 0.01 * 0.05 + 0.02 * 0.005 * 0.02);
  EXPECT_NEAR(LinkMassProperties(left).mass, mass, 1e-15);
  EXPECT_NEAR(LinkMassProperties(right).mass, mass, 1e-15);
  const Eigen::Vector3d cl = LinkMassProperties(left).com, cr = LinkMassProperties(right).com;
  EXPECT_NEAR(cl.y(), -cr.y(), 1e-15);
  EXPECT_GT(cl.y(), 0);
  EXPECT_NEAR(cl.z(), cr.z(), 1e-15);
  // the pads' inner faces on y = 0 when closed (closed_gap 0)
  EXPECT_NEAR(left.shapes[1].xyz.y() - g.pad.y() / 2, 0, 1e-15);
  EXPECT_NEAR(left.shapes[1].xyz.z(), g.grip_depth(), 1e-15);
}

TEST(SpecTest, ShippedGripperSpecsKeepTheirArms) {
  // paper_arm5_gripper.yaml is the paper arm unchanged, plus the gripper
  const std::string models = std::string(ARMENV_SOURCE_DIR) + "/mjcf/models/";
  const RobotSpec paper = LoadSpecFile(kPaperSpec);
  const RobotSpec with = LoadSpecFile(models + "paper_arm5_gripper.yaml");
  ASSERT_TRUE(with.gripper);
  ASSERT_EQ(with.joints.size(), paper.joints.size());
  ASSERT_EQ(with.links.size(), paper.links.size());
  for (size_t i = 0; i < paper.joints.size(); ++i) {
    const JointSpec &a = paper.joints[i], &b = with.joints[i];
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.type, b.type);
    EXPECT_EQ(a.dh.a, b.dh.a);
    EXPECT_EQ(a.dh.alpha, b.dh.alpha);
    EXPECT_EQ(a.dh.d, b.dh.d);
    EXPECT_EQ(a.dh.theta_offset, b.dh.theta_offset);
    EXPECT_EQ(a.lower, b.lower);
    EXPECT_EQ(a.upper, b.upper);
    EXPECT_EQ(a.velocity, b.velocity);
    EXPECT_EQ(a.effort, b.effort);
    EXPECT_EQ(a.damping, b.damping);
    EXPECT_EQ(a.friction, b.friction);
  }
  for (size_t i = 0; i < paper.links.size(); ++i) {
    EXPECT_EQ(paper.links[i].name, with.links[i].name);
    const MassProperties a = LinkMassProperties(paper.links[i]);
    const MassProperties b = LinkMassProperties(with.links[i]);
    EXPECT_EQ(a.mass, b.mass);
    EXPECT_EQ(a.com, b.com);
    EXPECT_EQ(a.inertia, b.inertia);
  }
  EXPECT_EQ(paper.tool->link, with.tool->link);
  EXPECT_EQ(paper.tool->xyz, with.tool->xyz);

  // the desk arm: 6 joints, a few kg, about 0.8 m from the shoulder to the grip point at q = 0
  const RobotSpec desk = LoadSpecFile(models + "desk_arm6_gripper.yaml");
  ASSERT_EQ(desk.joints.size(), 6u);
  ASSERT_TRUE(desk.gripper);
  double mass = 2 * LinkMassProperties(GripperFingerLink(desk, true)).mass;
  for (const LinkSpec& l : desk.links) mass += LinkMassProperties(l).mass;
  EXPECT_GT(mass, 2);
  EXPECT_LT(mass, 10);
  const kinematics::DhChain chain = ChainFromSpec(desk);
  const Eigen::VectorXd q0 = Eigen::VectorXd::Zero(6);
  const Eigen::Isometry3d tip = kinematics::EndFrame(chain, q0);
  const Eigen::Vector3d grip =
      tip * (desk.tool->xyz + Eigen::Vector3d(0, 0, desk.gripper->grip_depth()));
  const Eigen::Vector3d shoulder(0, 0, desk.joints[0].dh.d);
  EXPECT_NEAR((grip - shoulder).norm(), 0.8, 0.05);
}

struct BadGripperCase {
  const char* what;
  int line;             // line of kGoodGripper to replace
  const char* text;     // the replacement line(s)
  int error_line;       // expected line in the error
  const char* field;    // expected field in the error
  const char* message;  // expected words in the message
};

class BadGripperTest : public ::testing::TestWithParam<BadGripperCase> {};

TEST_P(BadGripperTest, NamesFieldAndLine) {
  const BadGripperCase& c = GetParam();
  const std::string text = ReplaceLine(kGoodGripper, c.line, c.text);
  try {
    ParseSpec(text, "bad.yaml");
    FAIL() << c.what << ": no error for\n" << text;
  } catch (const SpecError& e) {
    EXPECT_EQ(e.line(), c.error_line) << e.what();
    EXPECT_EQ(e.field(), c.field) << e.what();
    EXPECT_NE(std::string(e.what()).find(c.message), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).rfind("bad.yaml:" + std::to_string(c.error_line) + ":", 0), 0u)
        << e.what();
  }
}

const BadGripperCase kBadGripperCases[] = {
    {"closed wider than the stroke", 31, "  stroke: 0.08\n  closed_gap: 0.1", 32,
     "end_effector.closed_gap", "wider than its stroke"},
    {"closed as wide as the stroke", 31, "  stroke: 0.08\n  closed_gap: 0.08", 32,
     "end_effector.closed_gap", "wider than its stroke"},
    {"zero stroke", 31, "  stroke: 0", 31, "end_effector.stroke", "must be > 0"},
    {"negative finger", 32, "  finger: {size: [0.02, -0.01, 0.05]}", 32,
     "end_effector.finger.size[1]", "must be > 0"},
    {"zero pad", 33, "  pad: {size: [0.02, 0.005, 0]}", 33, "end_effector.pad.size[2]",
     "must be > 0"},
    {"pad off its finger", 33, "  pad: {size: [0.03, 0.005, 0.02]}", 33, "end_effector.pad.size[0]",
     "larger than its finger"},
    {"pad longer than its finger", 33, "  pad: {size: [0.02, 0.005, 0.06]}", 33,
     "end_effector.pad.size[2]", "larger than its finger"},
    {"zero density", 34, "  density: 0", 34, "end_effector.density", "must be > 0"},
    {"missing density", 34, "", 30, "end_effector.density", "missing required field"},
    {"missing effort", 35, "  limits: {velocity: 0.1}", 35, "end_effector.limits.effort",
     "missing required field"},
    {"negative effort", 35, "  limits: {velocity: 0.1, effort: -20}", 35,
     "end_effector.limits.effort", "must be > 0"},
    {"negative damping", 35, "  limits: {velocity: 0.1, effort: 20}\n  dynamics: {damping: -1}", 36,
     "end_effector.dynamics.damping", ">= 0"},
    {"unknown key", 35, "  limits: {velocity: 0.1, effort: 20}\n  fingr: 1", 36,
     "end_effector.fingr", "unknown key"},
    {"unknown type", 30, "  type: suction", 30, "end_effector.type", "unknown end effector type"},
    {"no tool to mount on", 28, "", 30, "end_effector", "give 'tool' too"},
    {"name taken", 28, "tool: {name: gripper_left_finger, link: l2}", 30, "end_effector.name",
     "already taken"},
    {"box without size", 32, "  finger: {sise: [0.02, 0.01, 0.05]}", 32, "end_effector.finger.sise",
     "unknown key"},
};

INSTANTIATE_TEST_SUITE_P(All, BadGripperTest, ::testing::ValuesIn(kBadGripperCases),
                         [](const ::testing::TestParamInfo<BadGripperCase>& info) {
                           std::string name = info.param.what;
                           for (char& ch : name)
                             if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
                           return name;
                         });

TEST(SpecTest, InconsistentJointAndLinkCounts) {
  // drop the last link (lines 23-26): 2 joints need 3 links
  std::string text = kGood;
  const size_t from = text.find("  - name: l2");
  const size_t to = text.find("tool:");
  text = text.substr(0, from) + text.substr(to);
  text = ReplaceLine(text, 23, "tool: {link: l1}");
  try {
    ParseSpec(text, "bad.yaml");
    FAIL() << "no error";
  } catch (const SpecError& e) {
    EXPECT_EQ(e.field(), "links");
    EXPECT_EQ(e.line(), 13) << e.what();
    EXPECT_NE(std::string(e.what()).find("2 joints has 3 links"), std::string::npos) << e.what();
  }
}

TEST(SpecTest, EmptyAndMissingFiles) {
  EXPECT_THROW(ParseSpec("", "empty.yaml"), SpecError);
  EXPECT_THROW(ParseSpec("- 1\n- 2\n", "list.yaml"), SpecError);
  try {
    LoadSpecFile("/nonexistent/spec.yaml");
    FAIL();
  } catch (const SpecError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/spec.yaml"), std::string::npos);
  }
}

}  // namespace
}  // namespace armenv::model
