// Writing the fitted spec (see spec_out.h).
#include "env/sysid/spec_out.h"

#include <yaml-cpp/yaml.h>

#include <sstream>
#include <stdexcept>

#include "base/io/text_io.h"
#include "env/dynamics/regressor.h"
#include "mjcf/model/urdf_writer.h"

namespace armenv::sysid {

namespace {

YAML::Node Number(double v) { return YAML::Node(FormatDouble(v)); }

}  // namespace

model::RobotSpec FittedSpec(const model::RobotSpec& spec, const dynamics::Model& model,
                            const Eigen::VectorXd& pi) {
  model::RobotSpec out = spec;
  Eigen::VectorXd armature;
  const dynamics::Model fitted = dynamics::ModelWithParameters(model, pi, &armature);
  for (int i = 0; i < fitted.nv(); ++i) {
    const dynamics::Body& b = fitted.bodies[i];
    int link = -1, joint = -1;
    for (size_t l = 0; l < spec.links.size(); ++l) {
      if (spec.links[l].name == b.link_name) link = static_cast<int>(l);
    }
    for (size_t j = 0; j < spec.joints.size(); ++j) {
      if (spec.joints[j].name == b.joint_name) joint = static_cast<int>(j);
    }
    if (link < 0 || joint < 0) {
      throw std::invalid_argument("the model's joint " + b.joint_name + " (link " + b.link_name +
                                  ") is not in the spec");
    }
    // URDF link frame => DH frame, as FittedSpecYaml writes it
    const Eigen::Isometry3d s = model::DhFrameInUrdfLink(spec, link);
    const Eigen::Matrix3d r = s.linear();
    model::MassProperties in;
    in.mass = b.mass;
    in.com = s.inverse() * b.com;
    in.inertia = r.transpose() * b.inertia * r;
    out.links[link].inertial = in;
    out.joints[joint].damping = b.damping;
    out.joints[joint].friction = b.friction;
    out.joints[joint].armature = armature[i];
  }
  return out;
}

std::string FittedSpecYaml(const std::string& text, const model::RobotSpec& spec,
                           const dynamics::Model& model, const Eigen::VectorXd& pi,
                           const std::string& header) {
  YAML::Node root = YAML::Load(text);
  Eigen::VectorXd armature;
  const dynamics::Model fitted = dynamics::ModelWithParameters(model, pi, &armature);
  for (int i = 0; i < fitted.nv(); ++i) {
    const dynamics::Body& b = fitted.bodies[i];
    int link = -1;
    for (size_t l = 0; l < spec.links.size(); ++l) {
      if (spec.links[l].name == b.link_name) link = static_cast<int>(l);
    }
    int joint = -1;
    for (size_t j = 0; j < spec.joints.size(); ++j) {
      if (spec.joints[j].name == b.joint_name) joint = static_cast<int>(j);
    }
    if (link < 0 || joint < 0) {
      throw std::invalid_argument("the model's joint " + b.joint_name + " (link " + b.link_name +
                                  ") is not in the spec");
    }
    // URDF link frame => DH frame: S maps DH coordinates into the URDF frame
    const Eigen::Isometry3d s = model::DhFrameInUrdfLink(spec, link);
    const Eigen::Vector3d com = s.inverse() * b.com;
    const Eigen::Matrix3d r = s.linear();
    const Eigen::Matrix3d inertia = r.transpose() * b.inertia * r;
    YAML::Node in;
    in["mass"] = Number(b.mass);
    YAML::Node c(YAML::NodeType::Sequence);
    for (int a = 0; a < 3; ++a) c.push_back(Number(com[a]));
    c.SetStyle(YAML::EmitterStyle::Flow);
    in["com"] = c;
    YAML::Node t;
    t["ixx"] = Number(inertia(0, 0));
    t["iyy"] = Number(inertia(1, 1));
    t["izz"] = Number(inertia(2, 2));
    t["ixy"] = Number(inertia(0, 1));
    t["ixz"] = Number(inertia(0, 2));
    t["iyz"] = Number(inertia(1, 2));
    t.SetStyle(YAML::EmitterStyle::Flow);
    in["inertia"] = t;
    root["links"][link]["inertial"] = in;
    YAML::Node dyn;
    dyn["damping"] = Number(b.damping);
    dyn["friction"] = Number(b.friction);
    dyn["armature"] = Number(armature[i]);
    dyn.SetStyle(YAML::EmitterStyle::Flow);
    root["joints"][joint]["dynamics"] = dyn;
  }
  YAML::Emitter out;
  out << root;
  std::ostringstream doc;
  std::istringstream lines(header);
  for (std::string line; std::getline(lines, line);) doc << "# " << line << "\n";
  doc << out.c_str() << "\n";
  // the written spec must read back (consistent inertias, known keys)
  try {
    (void)model::ParseSpec(doc.str(), "the fitted spec");
  } catch (const model::SpecError& e) {
    throw std::invalid_argument(std::string("the fitted spec does not read back: ") + e.what());
  }
  return doc.str();
}

}  // namespace armenv::sysid
