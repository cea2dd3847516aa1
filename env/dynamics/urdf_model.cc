// URDF (urdfdom) => dynamics::Model. An independent reading of the URDF: it shares nothing with
// the URDF -> MJCF converter, so that comparing the two catches mistakes in either.
#include "env/dynamics/urdf_model.h"

#include <tinyxml2.h>

#include <urdf_parser/urdf_parser.h>
#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include "base/io/input_file.h"
#include "base/urdf/urdfdom_log.h"
#include "env/dynamics/dynamics.h"

namespace armenv::dynamics {

namespace {

// (urdf pose) => rotation and translation
void PoseToEigen(const urdf::Pose& pose, Eigen::Matrix3d* rotation, Eigen::Vector3d* translation) {
  const urdf::Rotation& r = pose.rotation;
  *rotation = Eigen::Quaterniond(r.w, r.x, r.y, r.z).normalized().toRotationMatrix();
  *translation = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
}

// accumulates link inertias in a body frame: mass, first moment, inertia about the origin
struct InertiaSum {
  double mass = 0;
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();          // kg m
  Eigen::Matrix3d origin_inertia = Eigen::Matrix3d::Zero();  // kg m^2, about the body origin
};

// (vector) => the parallel-axis term |c|^2 1 - c c^T
Eigen::Matrix3d ParallelAxis(const Eigen::Vector3d& c) {
  return c.squaredNorm() * Eigen::Matrix3d::Identity() - c * c.transpose();
}

class Builder {
 public:
  Builder(const urdf::ModelInterface& urdf, std::vector<std::string> joint_order,
          std::string source)
      : urdf_(urdf), joint_order_(std::move(joint_order)), source_(std::move(source)) {}

  Model Build() {
    const urdf::LinkConstSharedPtr root = urdf_.getRoot();
    if (!root) Fail("no root link");
    model_.name = urdf_.getName();
    model_.root_link = root->name;
    Visit(*root, -1, Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero());
    Finish();
    return std::move(model_);
  }

 private:
  [[noreturn]] void Fail(const std::string& message) const {
    throw std::runtime_error(source_ + ": " + message);
  }

  // (link, its body, its pose in the body frame) => frames, bodies and inertias of its subtree
  void Visit(const urdf::Link& link, int body, const Eigen::Matrix3d& rotation,
             const Eigen::Vector3d& translation) {
    model_.frames.push_back({link.name, body, rotation, translation});
    AddInertia(link, body, rotation, translation);

    // children in the document order of their joints
    std::vector<urdf::JointSharedPtr> joints = link.child_joints;
    std::sort(joints.begin(), joints.end(),
              [this](const auto& a, const auto& b) { return Rank(a->name) < Rank(b->name); });
    for (const urdf::JointSharedPtr& joint : joints) {
      const urdf::LinkConstSharedPtr child = urdf_.getLink(joint->child_link_name);
      if (!child) Fail("joint '" + joint->name + "': unknown child link");
      Eigen::Matrix3d origin_rotation;
      Eigen::Vector3d origin_translation;
      PoseToEigen(joint->parent_to_joint_origin_transform, &origin_rotation, &origin_translation);
      CheckFinite(origin_translation, "joint '" + joint->name + "' origin xyz");
      CheckFinite(origin_rotation, "joint '" + joint->name + "' origin rpy");
      const Eigen::Matrix3d joint_rotation = rotation * origin_rotation;
      const Eigen::Vector3d joint_translation = rotation * origin_translation + translation;
      if (joint->mimic) {
        Fail("joint '" + joint->name + "': mimic joints are not supported by the dynamics model");
      }
      if (joint->type == urdf::Joint::FIXED) {
        Visit(*child, body, joint_rotation, joint_translation);
        continue;
      }
      Body b;
      b.joint_name = joint->name;
      b.link_name = child->name;
      b.parent = body;
      b.tree_rotation = joint_rotation;
      b.tree_translation = joint_translation;
      switch (joint->type) {
        case urdf::Joint::REVOLUTE:
          b.type = JointType::kRevolute;
          break;
        case urdf::Joint::CONTINUOUS:
          b.type = JointType::kContinuous;
          break;
        case urdf::Joint::PRISMATIC:
          b.type = JointType::kPrismatic;
          break;
        case urdf::Joint::FLOATING:
          Fail("joint '" + joint->name + "': type floating is not supported (fixed base only)");
        case urdf::Joint::PLANAR:
          Fail("joint '" + joint->name + "': type planar is not supported");
        default:
          Fail("joint '" + joint->name + "': unknown joint type");
      }
      const Eigen::Vector3d axis(joint->axis.x, joint->axis.y, joint->axis.z);
      CheckFinite(axis, "joint '" + joint->name + "' axis");
      if (axis.norm() < 1e-12) Fail("joint '" + joint->name + "': zero axis");
      b.axis = axis.normalized();
      if (joint->dynamics) {
        b.damping = joint->dynamics->damping;
        b.friction = joint->dynamics->friction;
        if (!std::isfinite(b.damping) || b.damping < 0) {
          Fail("joint '" + joint->name + "': damping must be finite and >= 0");
        }
      }
      if (joint->limits) {
        b.limited = b.type != JointType::kContinuous;
        b.lower = joint->limits->lower;
        b.upper = joint->limits->upper;
        b.effort = joint->limits->effort;
        b.velocity = joint->limits->velocity;
      }
      model_.bodies.push_back(b);
      sums_.emplace_back();
      Visit(*child, model_.nv() - 1, Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero());
    }
  }

  // (link, body, link pose in body) => its <inertial> added to the body's sums
  void AddInertia(const urdf::Link& link, int body, const Eigen::Matrix3d& rotation,
                  const Eigen::Vector3d& translation) {
    if (!link.inertial) return;
    const urdf::Inertial& in = *link.inertial;
    const std::string where = "link '" + link.name + "' inertial";
    if (!std::isfinite(in.mass) || in.mass < 0) Fail(where + ": mass must be finite and >= 0");
    Eigen::Matrix3d inertia;
    inertia << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
    CheckFinite(inertia, where + " inertia");
    const double scale = std::max(1.0, inertia.cwiseAbs().maxCoeff());
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(inertia, Eigen::EigenvaluesOnly);
    if (eig.eigenvalues().minCoeff() < -1e-12 * scale) {
      Fail(where + ": inertia is not positive semi-definite");
    }
    Eigen::Matrix3d origin_rotation;
    Eigen::Vector3d origin_translation;
    PoseToEigen(in.origin, &origin_rotation, &origin_translation);
    CheckFinite(origin_translation, where + " origin xyz");
    if (body < 0) return;  // fixed to the world: no dynamics
    const Eigen::Matrix3d r = rotation * origin_rotation;
    const Eigen::Vector3d c = rotation * origin_translation + translation;
    InertiaSum& s = sums_[body];
    s.mass += in.mass;
    s.moment += in.mass * c;
    s.origin_inertia += r * inertia * r.transpose() + in.mass * ParallelAxis(c);
  }

  // sums => com and central inertia per body; ancestor table; mass matrix check
  void Finish() {
    const int nv = model_.nv();
    for (int i = 0; i < nv; ++i) {
      Body& b = model_.bodies[i];
      const InertiaSum& s = sums_[i];
      b.mass = s.mass;
      b.com = s.mass > 0 ? Eigen::Vector3d(s.moment / s.mass) : Eigen::Vector3d::Zero();
      b.inertia = s.origin_inertia - s.mass * ParallelAxis(b.com);
      b.inertia = 0.5 * (b.inertia + b.inertia.transpose()).eval();
    }
    model_.ancestor.assign(static_cast<size_t>(nv) * nv, 0);
    for (int j = 0; j < nv; ++j) {
      for (int k = j; k >= 0; k = model_.bodies[k].parent) model_.ancestor[j * nv + k] = 1;
    }
    if (nv == 0) return;

    // every joint must move some inertia, or D(q) is singular
    Data data(model_);
    const Eigen::VectorXd q = Eigen::VectorXd::Zero(nv);
    ComputeMassMatrix(model_, data, q);
    for (int i = 0; i < nv; ++i) {
      if (!(data.M(i, i) > 1e-12)) {
        Fail("joint '" + model_.bodies[i].joint_name +
             "' moves no mass or inertia (singular mass matrix)");
      }
    }
    Eigen::LLT<Eigen::MatrixXd> llt(data.M);
    if (llt.info() != Eigen::Success) Fail("mass matrix is singular at q = 0");
  }

  int Rank(const std::string& joint_name) const {
    for (size_t i = 0; i < joint_order_.size(); ++i) {
      if (joint_order_[i] == joint_name) return static_cast<int>(i);
    }
    return static_cast<int>(joint_order_.size());
  }

  template <typename T>
  void CheckFinite(const T& value, const std::string& what) const {
    if (!value.allFinite()) Fail(what + ": non-finite value");
  }

  const urdf::ModelInterface& urdf_;
  std::vector<std::string> joint_order_;
  std::string source_;
  Model model_;
  std::vector<InertiaSum> sums_;
};

// (URDF text) => names of the robot's <joint> elements in document order
std::vector<std::string> JointDocumentOrder(const std::string& urdf) {
  std::vector<std::string> names;
  tinyxml2::XMLDocument doc;
  if (doc.Parse(urdf.c_str(), urdf.size()) != tinyxml2::XML_SUCCESS) return names;
  const tinyxml2::XMLElement* robot = doc.FirstChildElement("robot");
  if (!robot) return names;
  for (const tinyxml2::XMLElement* j = robot->FirstChildElement("joint"); j;
       j = j->NextSiblingElement("joint")) {
    if (const char* name = j->Attribute("name")) names.emplace_back(name);
  }
  return names;
}

}  // namespace

Model ModelFromUrdfString(const std::string& urdf, const std::string& source_name) {
  // parse with urdfdom, capturing its log: it reports some errors only there
  // (base/urdf's capture: the one swap of console_bridge's process-wide handler, one mutex)
  std::vector<std::string> logged;
  urdf::ModelInterfaceSharedPtr parsed = urdf_io::ParseUrdfCapturingLog(urdf, &logged, nullptr);
  std::string errors;
  for (const std::string& e : logged) errors += (errors.empty() ? "" : "; ") + e;
  if (!errors.empty()) throw std::runtime_error(source_name + ": " + errors);
  if (!parsed) throw std::runtime_error(source_name + ": not a valid URDF");
  return Builder(*parsed, JointDocumentOrder(urdf), source_name).Build();
}

Model ModelFromUrdfFile(const std::string& path) {
  std::string text;
  if (std::string e = ReadInputFile(path, &text); !e.empty()) {
    throw std::runtime_error(path + ": cannot read the file: " + e);
  }
  return ModelFromUrdfString(text, path);
}

}  // namespace armenv::dynamics
