#include "mjcf/model/urdf_writer.h"

#include <tinyxml2.h>

#include <cmath>

#include "base/io/text_io.h"

namespace armenv::model {

namespace {

// values this close to zero are rounding noise of the frame products: written as 0
constexpr double kZeroNoise = 1e-14;
// inertia entries below this fraction of the largest entry are noise of the rotations
constexpr double kInertiaNoise = 1e-12;
constexpr double kHalfPi = 1.57079632679489661923;

std::string Clean3(const Eigen::Vector3d& v) {
  double c[3];
  for (int i = 0; i < 3; ++i) c[i] = std::abs(v(i)) < kZeroNoise ? 0.0 : v(i);
  return FormatDoubles(c, 3, " ");
}

// (rotation taking z onto a cylinder axis)
Eigen::Matrix3d ZToAxis(Axis axis) {
  switch (axis) {
    case Axis::kX:
      return Eigen::AngleAxisd(kHalfPi, Eigen::Vector3d::UnitY()).toRotationMatrix();
    case Axis::kY:
      return Eigen::AngleAxisd(-kHalfPi, Eigen::Vector3d::UnitX()).toRotationMatrix();
    case Axis::kZ:
    default:
      return Eigen::Matrix3d::Identity();
  }
}

void PushOrigin(tinyxml2::XMLPrinter* p, const Eigen::Isometry3d& pose) {
  p->OpenElement("origin");
  p->PushAttribute("xyz", Clean3(pose.translation()).c_str());
  p->PushAttribute("rpy", Clean3(RpyFromRotation(pose.linear())).c_str());
  p->CloseElement();
}

void PushGeometry(tinyxml2::XMLPrinter* p, const ShapeSpec& s) {
  p->OpenElement("geometry");
  switch (s.kind) {
    case ShapeKind::kCylinder:
      p->OpenElement("cylinder");
      p->PushAttribute("radius", FormatDouble(s.radius).c_str());
      p->PushAttribute("length", FormatDouble(s.height).c_str());
      p->CloseElement();
      break;
    case ShapeKind::kBox:
      p->OpenElement("box");
      p->PushAttribute("size", FormatDoubles(s.size.data(), 3, " ").c_str());
      p->CloseElement();
      break;
    case ShapeKind::kSphere:
      p->OpenElement("sphere");
      p->PushAttribute("radius", FormatDouble(s.radius).c_str());
      p->CloseElement();
      break;
    case ShapeKind::kInertial:
      break;
  }
  p->CloseElement();
}

// (link, pose of the frame its shapes are placed in, in its URDF frame) => <link>
void PushLink(tinyxml2::XMLPrinter* p, const LinkSpec& link, const Eigen::Isometry3d& dh_in_urdf) {
  p->OpenElement("link");
  p->PushAttribute("name", link.name.c_str());

  // inertial: about the com, in the URDF link frame's axes (full tensor)
  const MassProperties mp = Transform(dh_in_urdf, LinkMassProperties(link));
  p->OpenElement("inertial");
  p->OpenElement("origin");
  p->PushAttribute("xyz", Clean3(mp.com).c_str());
  p->PushAttribute("rpy", "0 0 0");
  p->CloseElement();
  p->OpenElement("mass");
  p->PushAttribute("value", FormatDouble(mp.mass).c_str());
  p->CloseElement();
  const double scale = mp.inertia.cwiseAbs().maxCoeff();
  auto entry = [&](int r, int c) {
    double v = mp.inertia(r, c);
    return FormatDouble(std::abs(v) < kInertiaNoise * scale ? 0.0 : v);
  };
  p->OpenElement("inertia");
  p->PushAttribute("ixx", entry(0, 0).c_str());
  p->PushAttribute("ixy", entry(0, 1).c_str());
  p->PushAttribute("ixz", entry(0, 2).c_str());
  p->PushAttribute("iyy", entry(1, 1).c_str());
  p->PushAttribute("iyz", entry(1, 2).c_str());
  p->PushAttribute("izz", entry(2, 2).c_str());
  p->CloseElement();
  p->CloseElement();  // inertial

  // visual and collision per primitive shape
  const std::string rgba = FormatDoubles(link.rgba.data(), 4, " ");
  for (size_t k = 0; k < link.shapes.size(); ++k) {
    const ShapeSpec& s = link.shapes[k];
    if (s.kind == ShapeKind::kInertial) continue;
    Eigen::Isometry3d pose = dh_in_urdf * s.pose;
    if (s.kind == ShapeKind::kCylinder) pose.linear() = pose.linear() * ZToAxis(s.axis);
    p->OpenElement("visual");
    PushOrigin(p, pose);
    PushGeometry(p, s);
    p->OpenElement("material");
    p->PushAttribute("name", (link.name + "_color").c_str());
    p->OpenElement("color");
    p->PushAttribute("rgba", rgba.c_str());
    p->CloseElement();
    p->CloseElement();
    p->CloseElement();  // visual
    p->OpenElement("collision");
    PushOrigin(p, pose);
    PushGeometry(p, s);
    p->CloseElement();
  }
  p->CloseElement();  // link
}

void PushJoint(tinyxml2::XMLPrinter* p, const RobotSpec& spec, int j) {
  const JointSpec& joint = spec.joints[j];
  p->OpenElement("joint");
  p->PushAttribute("name", joint.name.c_str());
  p->PushAttribute("type", JointTypeName(joint.type));
  PushOrigin(p, UrdfJointOrigin(spec, j));
  p->OpenElement("parent");
  p->PushAttribute("link", spec.links[j].name.c_str());
  p->CloseElement();
  p->OpenElement("child");
  p->PushAttribute("link", spec.links[j + 1].name.c_str());
  p->CloseElement();
  p->OpenElement("axis");
  p->PushAttribute("xyz", "0 0 1");
  p->CloseElement();
  p->OpenElement("limit");
  if (joint.type != JointType::kContinuous) {
    p->PushAttribute("lower", FormatDouble(joint.lower).c_str());
    p->PushAttribute("upper", FormatDouble(joint.upper).c_str());
  }
  p->PushAttribute("effort", FormatDouble(joint.effort).c_str());
  p->PushAttribute("velocity", FormatDouble(joint.velocity).c_str());
  p->CloseElement();
  p->OpenElement("dynamics");
  p->PushAttribute("damping", FormatDouble(joint.damping).c_str());
  p->PushAttribute("friction", FormatDouble(joint.friction).c_str());
  // not URDF's: urdf2mjcf reads it as MuJoCo's armature (written only when set, so models
  // without it are as before)
  if (joint.armature != 0) p->PushAttribute("armature", FormatDouble(joint.armature).c_str());
  p->CloseElement();
  p->CloseElement();  // joint
}

// the gripper: two prismatic fingers on the tool link at the tool point, the right a mimic
void PushGripper(tinyxml2::XMLPrinter* p, const RobotSpec& spec) {
  const GripperSpec& g = *spec.gripper;
  const std::string& parent = spec.links[spec.tool->link_index].name;
  for (bool left : {true, false}) {
    p->OpenElement("joint");
    p->PushAttribute("name", (left ? g.left_joint() : g.right_joint()).c_str());
    p->PushAttribute("type", "prismatic");
    PushOrigin(p, UrdfGripperOrigin(spec));
    p->OpenElement("parent");
    p->PushAttribute("link", parent.c_str());
    p->CloseElement();
    p->OpenElement("child");
    p->PushAttribute("link", (left ? g.left_link() : g.right_link()).c_str());
    p->CloseElement();
    p->OpenElement("axis");
    p->PushAttribute("xyz", left ? "0 1 0" : "0 -1 0");
    p->CloseElement();
    p->OpenElement("limit");
    p->PushAttribute("lower", "0");
    p->PushAttribute("upper", FormatDouble(g.travel()).c_str());
    p->PushAttribute("effort", FormatDouble(g.effort).c_str());
    p->PushAttribute("velocity", FormatDouble(g.velocity).c_str());
    p->CloseElement();
    p->OpenElement("dynamics");
    p->PushAttribute("damping", FormatDouble(g.damping).c_str());
    p->PushAttribute("friction", "0");
    p->CloseElement();
    if (!left) {
      p->OpenElement("mimic");
      p->PushAttribute("joint", g.left_joint().c_str());
      p->PushAttribute("multiplier", "1");
      p->PushAttribute("offset", "0");
      p->CloseElement();
    }
    p->CloseElement();  // joint
    PushLink(p, GripperFingerLink(spec, left), Eigen::Isometry3d::Identity());
  }
}

}  // namespace

Eigen::Isometry3d UrdfGripperOrigin(const RobotSpec& spec) {
  Eigen::Isometry3d at = DhFrameInUrdfLink(spec, spec.tool->link_index);
  at.translation() = at * spec.tool->xyz;
  return at;
}

Eigen::Isometry3d UrdfToolOrigin(const RobotSpec& spec) {
  Eigen::Isometry3d at = DhFrameInUrdfLink(spec, spec.tool->link_index);
  Eigen::Vector3d xyz = spec.tool->xyz;
  if (spec.gripper) xyz.z() += spec.gripper->grip_depth();
  at.translation() = at * xyz;
  return at;
}

Eigen::Isometry3d DhFrameInUrdfLink(const RobotSpec& spec, int link) {
  Eigen::Isometry3d s = Eigen::Isometry3d::Identity();
  if (link <= 0) return s;
  const DhParams& dh = spec.joints[link - 1].dh;
  s.translation() = Eigen::Vector3d(dh.a, 0, 0);
  s.linear() = Eigen::AngleAxisd(dh.alpha, Eigen::Vector3d::UnitX()).toRotationMatrix();
  return s;
}

Eigen::Isometry3d UrdfJointOrigin(const RobotSpec& spec, int joint) {
  const DhParams& dh = spec.joints[joint].dh;
  Eigen::Isometry3d screw = Eigen::Isometry3d::Identity();
  screw.linear() = Eigen::AngleAxisd(dh.theta_offset, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  screw.translation() = Eigen::Vector3d(0, 0, dh.d);
  return DhFrameInUrdfLink(spec, joint) * screw;
}

std::string SpecToUrdf(const RobotSpec& spec, const UrdfOptions& options) {
  tinyxml2::XMLPrinter p(nullptr, /*compact=*/false);
  p.PushHeader(/*writeBOM=*/false, /*writeDeclaration=*/true);
  const std::string source = options.source_name.empty() ? spec.name : options.source_name;
  p.PushComment((" generated by armenv model urdf from " + source + "; do not edit ").c_str());
  p.OpenElement("robot");
  p.PushAttribute("name", spec.name.c_str());

  // links and joints in chain order: base, joint 1, link 1, ...
  PushLink(&p, spec.links[0], DhFrameInUrdfLink(spec, 0));
  for (size_t j = 0; j < spec.joints.size(); ++j) {
    PushJoint(&p, spec, static_cast<int>(j));
    PushLink(&p, spec.links[j + 1], DhFrameInUrdfLink(spec, static_cast<int>(j + 1)));
  }
  if (spec.gripper) PushGripper(&p, spec);

  // the tool point: a massless frame on its link, fixed
  if (spec.tool) {
    const ToolSpec& tool = *spec.tool;
    const std::string& parent = spec.links[tool.link_index].name;
    p.OpenElement("joint");
    p.PushAttribute("name", (parent + "_" + tool.name).c_str());
    p.PushAttribute("type", "fixed");
    PushOrigin(&p, UrdfToolOrigin(spec));
    p.OpenElement("parent");
    p.PushAttribute("link", parent.c_str());
    p.CloseElement();
    p.OpenElement("child");
    p.PushAttribute("link", tool.name.c_str());
    p.CloseElement();
    p.CloseElement();
    p.OpenElement("link");
    p.PushAttribute("name", tool.name.c_str());
    p.CloseElement();
  }
  p.CloseElement();  // robot
  return p.CStr();
}

}  // namespace armenv::model
