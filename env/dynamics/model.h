// Kinematic-tree model for rigid-body dynamics (Eigen only, no MuJoCo).
//
// A Model is built once from a URDF (urdf_model.h, through urdfdom) and never modified by the
// algorithms in dynamics.h; everything they compute goes into a Data (model/data split, as in
// MuJoCo and Pinocchio). One body per moving joint: links attached by fixed joints are fused into
// the body they hang from (their inertia merged), links fixed to the root belong to the fixed base
// and carry no dynamics. Every URDF link stays reachable as a Frame.
//
// Conventions: the world z axis points up, gravity defaults to (0, 0, -9.81) m/s^2. Bodies are
// numbered depth first from the root; children follow the document order of their <joint>
// elements. That numbering is "the model's joint order": q, qd, qdd, tau are all (nv) in it.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "base/vocab/joint_type.h"

namespace armenv::dynamics {

// base/vocab's JointType and its names ("revolute", "continuous", "prismatic")
using armenv::JointType;
using armenv::JointTypeName;

// one moving joint and the rigid body (its child link plus fused fixed children) it moves
struct Body {
  std::string joint_name;  // URDF joint name
  std::string link_name;   // URDF child link of the joint
  int parent = -1;         // parent body index, -1 = fixed base
  JointType type = JointType::kRevolute;

  // joint frame (= body frame at q = 0) in the parent body frame (or world for the base)
  Eigen::Matrix3d tree_rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d tree_translation = Eigen::Vector3d::Zero();  // m
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();             // unit joint axis in the joint frame

  // inertia of the body in its own frame
  double mass = 0;                                    // kg
  Eigen::Vector3d com = Eigen::Vector3d::Zero();      // centre of mass, m
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();  // about the com, body axes, kg m^2

  // URDF <dynamics> and <limit>
  double damping = 0;               // viscous joint damping, N m s/rad or N s/m
  double friction = 0;              // recorded from the URDF, not used by the dynamics
  bool limited = false;             // lower/upper meaningful (revolute, prismatic)
  double lower = 0, upper = 0;      // rad or m
  double effort = 0, velocity = 0;  // URDF effort and velocity limits (0 = none given)
};

// a URDF link's frame, rigidly attached to a body (or to the fixed base, body = -1)
struct Frame {
  std::string link_name;
  int body = -1;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // frame axes in the body frame
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();   // frame origin in the body frame, m
};

struct Model {
  std::string name;                      // URDF robot name
  std::string root_link;                 // URDF root link (fixed to the world)
  std::vector<Body> bodies;              // (nv), parents before children
  std::vector<Frame> frames;             // one per URDF link, in body order then by name
  Eigen::Vector3d gravity{0, 0, -9.81};  // m/s^2, world frame

  // ancestor[j * nv + k] = 1 when body k is j or an ancestor of j (nv x nv)
  std::vector<char> ancestor;

  int nv() const { return static_cast<int>(bodies.size()); }
  bool IsAncestorOrSelf(int k, int j) const { return ancestor[j * nv() + k] != 0; }
  std::vector<std::string> JointNames() const;
  // (joint name) => body index, -1 if none
  int BodyIndex(const std::string& joint_name) const;
  // (link name) => frame index, -1 if none
  int FrameIndex(const std::string& link_name) const;
};

}  // namespace armenv::dynamics
