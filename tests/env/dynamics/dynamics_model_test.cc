// The URDF reader of the dynamics model: structure (joint order, fused fixed links, frames),
// and one clear error naming the element for every kind of bad input.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <string>

#include "env/dynamics/dynamics.h"
#include "env/dynamics/load.h"
#include "env/dynamics/urdf_model.h"
#include "tests/env/dynamics/dynamics_test_util.h"

namespace armenv::dynamics {
namespace {

constexpr double kExact = 1e-12;

TEST(DynamicsModel, SerialArmStructure) {
  const Model m = ModelFromUrdfFile(testing::TestUrdfPath("arm5"));
  EXPECT_EQ(m.name, "dyn_arm5");
  EXPECT_EQ(m.root_link, "base");
  EXPECT_EQ(m.JointNames(), (std::vector<std::string>{"j1", "j2", "j3", "j4", "j5"}));
  EXPECT_EQ(m.bodies[4].type, JointType::kContinuous);
  EXPECT_FALSE(m.bodies[4].limited);
  EXPECT_TRUE(m.bodies[0].limited);
  EXPECT_DOUBLE_EQ(m.bodies[0].damping, 0.5);
  // the fixed tool link is fused into l5: masses add, the com moves towards the tool
  EXPECT_NEAR(m.bodies[4].mass, 0.6 + 0.4, kExact);
  const int tool = m.FrameIndex("tool");
  ASSERT_GE(tool, 0);
  EXPECT_EQ(m.frames[tool].body, 4);
  EXPECT_EQ(m.frames[m.FrameIndex("base")].body, -1);
  // the non-unit axis is normalised
  EXPECT_NEAR(m.bodies[3].axis.norm(), 1, kExact);
}

TEST(DynamicsModel, TreeAndPrismaticStructure) {
  const Model tree = ModelFromUrdfFile(testing::TestUrdfPath("tree"));
  // depth first, children in document order
  EXPECT_EQ(tree.JointNames(),
            (std::vector<std::string>{"waist", "left_shoulder", "left_elbow", "right_shoulder",
                                      "right_elbow", "right_wrist", "head_pan"}));
  EXPECT_EQ(tree.bodies[3].parent, 0);
  EXPECT_EQ(tree.bodies[6].parent, 0);
  EXPECT_TRUE(tree.IsAncestorOrSelf(0, 5));
  EXPECT_FALSE(tree.IsAncestorOrSelf(1, 5));
  const Model p = ModelFromUrdfFile(testing::TestUrdfPath("prismatic"));
  EXPECT_EQ(p.bodies[0].type, JointType::kPrismatic);
  EXPECT_EQ(p.bodies[2].type, JointType::kPrismatic);
}

TEST(DynamicsModel, FramePoseFollowsUrdfTransforms) {
  // a two-joint chain written so the tool position has a closed form
  const std::string urdf = R"(<robot name="r">
    <link name="a"/>
    <joint name="j1" type="revolute"><parent link="a"/><child link="b"/>
      <origin xyz="0 0 1"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
    <link name="b"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
    <joint name="j2" type="prismatic"><parent link="b"/><child link="c"/>
      <origin xyz="0.5 0 0"/><axis xyz="1 0 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
    <link name="c"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  </robot>)";
  const Model m = ModelFromUrdfString(urdf);
  Data d(m);
  Eigen::Vector2d q(0.7, 0.2);
  ForwardKinematics(m, d, q);
  Eigen::Matrix3d r;
  Eigen::Vector3d p;
  FramePose(m, d, m.FrameIndex("c"), &r, &p);
  EXPECT_TRUE(p.isApprox(Eigen::Vector3d(0.7 * std::cos(0.7), 0.7 * std::sin(0.7), 1), kExact));
  // Jacobian of the frame origin: joint 1 swings it, joint 2 slides it along its direction
  ComputeFrameJacobian(m, d, m.FrameIndex("c"));
  EXPECT_TRUE(d.jacobian.col(0).head<3>().isApprox(
      Eigen::Vector3d(-0.7 * std::sin(0.7), 0.7 * std::cos(0.7), 0), kExact));
  EXPECT_TRUE(d.jacobian.col(1).head<3>().isApprox(Eigen::Vector3d(std::cos(0.7), std::sin(0.7), 0),
                                                   kExact));
  EXPECT_TRUE(d.jacobian.col(1).tail<3>().isZero());
}

// every signed coordinate axis (the fast path of ForwardKinematics) and a general one, each
// behind a joint origin with rpy: the link frames match poses composed independently here from
// Eigen's AngleAxis, T_i = T_{i-1} * origin_i * Rot(axis_i, q_i)
TEST(DynamicsModel, ForwardKinematicsMatchesComposedTransformsForEveryAxis) {
  const std::vector<Eigen::Vector3d> axes = {Eigen::Vector3d::UnitX(),    -Eigen::Vector3d::UnitX(),
                                             Eigen::Vector3d::UnitY(),    -Eigen::Vector3d::UnitY(),
                                             Eigen::Vector3d::UnitZ(),    -Eigen::Vector3d::UnitZ(),
                                             Eigen::Vector3d(0.6, 0, 0.8)};
  std::string urdf = R"(<robot name="axes"><link name="l0"/>)";
  std::vector<Eigen::Isometry3d> origins;
  for (size_t i = 0; i < axes.size(); ++i) {
    const double roll = 0.1 * i, pitch = -0.2, yaw = 0.3;
    const Eigen::Vector3d xyz(0.1, 0.05 * i, 0.2);
    Eigen::Isometry3d o = Eigen::Isometry3d::Identity();
    o.translate(xyz);
    o.rotate(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
             Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
             Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()));
    origins.push_back(o);
    const std::string n = std::to_string(i + 1);
    urdf += "<joint name=\"j" + n + "\" type=\"continuous\"><parent link=\"l" + std::to_string(i) +
            "\"/><child link=\"l" + n + "\"/><origin xyz=\"0.1 " + std::to_string(0.05 * i) +
            " 0.2\" rpy=\"" + std::to_string(roll) + " -0.2 0.3\"/>" + "<axis xyz=\"" +
            std::to_string(axes[i].x()) + " " + std::to_string(axes[i].y()) + " " +
            std::to_string(axes[i].z()) + "\"/></joint><link name=\"l" + n +
            "\"><inertial><mass value=\"1\"/><inertia ixx=\"1\" iyy=\"1\" izz=\"1\" ixy=\"0\" "
            "ixz=\"0\" iyz=\"0\"/></inertial></link>";
  }
  urdf += "</robot>";
  const Model m = ModelFromUrdfString(urdf);
  Data d(m);
  Eigen::VectorXd q(axes.size());
  for (int i = 0; i < q.size(); ++i) q[i] = 0.4 + 0.3 * i;
  ForwardKinematics(m, d, q);
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  for (size_t i = 0; i < axes.size(); ++i) {
    t = t * origins[i] * Eigen::AngleAxisd(q[i], axes[i]);
    Eigen::Matrix3d r;
    Eigen::Vector3d p;
    FramePose(m, d, m.FrameIndex("l" + std::to_string(i + 1)), &r, &p);
    EXPECT_TRUE(r.isApprox(t.linear(), kExact)) << "joint " << i + 1;
    EXPECT_TRUE(p.isApprox(t.translation(), kExact)) << "joint " << i + 1;
    EXPECT_TRUE(d.axis[i].head<3>().isApprox(t.linear() * axes[i], kExact)) << "joint " << i + 1;
  }
}

// (URDF text) => the error message of ModelFromUrdfString ("" when it loads)
std::string LoadError(const std::string& urdf) {
  try {
    ModelFromUrdfString(urdf, "test.urdf");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

std::string OneJoint(const std::string& joint_attrs, const std::string& extra,
                     const std::string& child_inertial) {
  return R"(<robot name="r"><link name="a"/><joint name="j" )" + joint_attrs +
         R"(><parent link="a"/><child link="b"/>)" + extra + R"(</joint><link name="b">)" +
         child_inertial + "</link></robot>";
}

const char* kInertial =
    R"(<inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial>)";
const char* kLimit = R"(<limit lower="-1" upper="1" effort="1" velocity="1"/>)";

TEST(DynamicsModel, BadInputGivesOneClearError) {
  EXPECT_EQ(LoadError(OneJoint(R"(type="revolute")", kLimit, kInertial)), "");
  // malformed XML and urdfdom's own errors (captured, not printed)
  EXPECT_NE(LoadError("<robot"), "");
  EXPECT_NE(LoadError(OneJoint(R"(type="bogus")", kLimit, kInertial)), "");
  // unsupported joints name the joint
  EXPECT_NE(LoadError(OneJoint(R"(type="floating")", "", kInertial)).find("joint 'j'"),
            std::string::npos);
  EXPECT_NE(LoadError(OneJoint(R"(type="planar")", kLimit, kInertial)).find("planar"),
            std::string::npos);
  // a joint that moves nothing makes D singular
  EXPECT_NE(LoadError(OneJoint(R"(type="revolute")", kLimit, "")).find("moves no mass"),
            std::string::npos);
  // negative mass names the link
  const std::string negative =
      R"(<inertial><mass value="-1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial>)";
  EXPECT_NE(LoadError(OneJoint(R"(type="revolute")", kLimit, negative)).find("link 'b'"),
            std::string::npos);
  const std::string indefinite =
      R"(<inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="-1" ixy="0" ixz="0" iyz="0"/></inertial>)";
  EXPECT_NE(LoadError(OneJoint(R"(type="revolute")", kLimit, indefinite)).find("positive"),
            std::string::npos);
  // zero axis
  EXPECT_NE(LoadError(OneJoint(R"(type="revolute")", std::string(kLimit) + R"(<axis xyz="0 0 0"/>)",
                               kInertial)),
            "");
  // missing file names it
  try {
    ModelFromUrdfFile("/nonexistent/robot.urdf");
    ADD_FAILURE();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/robot.urdf"), std::string::npos);
  }
}

TEST(DynamicsModel, WrongSizesThrowExpectedVsActual) {
  const Model m = ModelFromUrdfFile(testing::TestUrdfPath("arm5"));
  Data d(m);
  const Eigen::VectorXd three = Eigen::VectorXd::Zero(3), five = Eigen::VectorXd::Zero(5);
  try {
    Rnea(m, d, five, three, five);
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "qd: expected 5 values, got 3");
  }
  EXPECT_THROW(ForwardKinematics(m, d, three), std::invalid_argument);
}

TEST(DynamicsModel, SpecAndItsUrdfGiveTheSameModel) {
  const std::string dir = std::string(ARMENV_SOURCE_DIR) + "/mjcf/models/";
  const Model from_spec = LoadModel(dir + "paper_arm5.yaml");
  const Model from_urdf = LoadModel(dir + "paper_arm5.urdf");
  ASSERT_EQ(from_spec.JointNames(), from_urdf.JointNames());
  ASSERT_EQ(from_spec.nv(), 5);
  Data a(from_spec), b(from_urdf);
  std::mt19937 rng(5);
  const auto s = testing::RandomState(from_spec, rng);
  Rnea(from_spec, a, s.q, s.qd, s.qdd);
  Rnea(from_urdf, b, s.q, s.qd, s.qdd);
  EXPECT_TRUE(testing::RelNear(a.tau, b.tau, 1e-12));
}

}  // namespace
}  // namespace armenv::dynamics
