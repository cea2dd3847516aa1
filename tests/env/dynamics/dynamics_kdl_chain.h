// Test-only: a KDL chain built straight from urdfdom (kdl_parser is not in Debian), one segment
// per URDF joint, fixed ones included, so KDL sees the URDF independently of our model builder.
#pragma once

#include <urdf_parser/urdf_parser.h>
#include <kdl/chain.hpp>
#include <string>
#include <vector>

namespace armenv::dynamics::testing {

inline KDL::Frame ToKdl(const urdf::Pose& p) {
  return KDL::Frame(
      KDL::Rotation::Quaternion(p.rotation.x, p.rotation.y, p.rotation.z, p.rotation.w),
      KDL::Vector(p.position.x, p.position.y, p.position.z));
}

// (urdf, tip link) => KDL chain root -> tip and the names of its moving joints, in order
inline KDL::Chain KdlChainTo(const urdf::ModelInterface& urdf, const std::string& tip,
                             std::vector<std::string>* joint_names) {
  std::vector<urdf::JointConstSharedPtr> joints;
  for (auto link = urdf.getLink(tip); link && link->parent_joint; link = link->getParent()) {
    joints.insert(joints.begin(), link->parent_joint);
  }
  KDL::Chain chain;
  for (const auto& j : joints) {
    const KDL::Frame origin = ToKdl(j->parent_to_joint_origin_transform);
    const KDL::Vector axis = origin.M * KDL::Vector(j->axis.x, j->axis.y, j->axis.z);
    KDL::Joint joint(j->name, KDL::Joint::None);
    if (j->type == urdf::Joint::REVOLUTE || j->type == urdf::Joint::CONTINUOUS) {
      joint = KDL::Joint(j->name, origin.p, axis, KDL::Joint::RotAxis);
    } else if (j->type == urdf::Joint::PRISMATIC) {
      joint = KDL::Joint(j->name, origin.p, axis, KDL::Joint::TransAxis);
    }
    if (joint.getType() != KDL::Joint::None) joint_names->push_back(j->name);
    KDL::RigidBodyInertia inertia = KDL::RigidBodyInertia::Zero();
    const auto child = urdf.getLink(j->child_link_name);
    if (child->inertial) {
      const urdf::Inertial& in = *child->inertial;
      inertia = ToKdl(in.origin) *
                KDL::RigidBodyInertia(
                    in.mass, KDL::Vector::Zero(),
                    KDL::RotationalInertia(in.ixx, in.iyy, in.izz, in.ixy, in.ixz, in.iyz));
    }
    chain.addSegment(KDL::Segment(child->name, joint, origin, inertia));
  }
  return chain;
}

}  // namespace armenv::dynamics::testing
