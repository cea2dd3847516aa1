// The robot spec: a serial arm described by its standard (distal) Denavit-Hartenberg table, link
// shapes with a density or a mass, limits, joint dynamics and an optional tool point. Loaded from
// YAML (format in docs/spec_and_model.md); every error names the file, the line
// and the field.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "base/kinematics/dh.h"
#include "base/vocab/joint_type.h"
#include "mjcf/model/inertia.h"

namespace armenv::model {

// a spec that cannot be used: what() is "FILE:LINE:COL: FIELD: message"
class SpecError : public std::runtime_error {
 public:
  SpecError(const std::string& file, int line, int column, const std::string& field,
            const std::string& message);
  const std::string& file() const { return file_; }
  int line() const { return line_; }  // 1-based, 0 when unknown
  int column() const { return column_; }
  const std::string& field() const { return field_; }  // "joints[2].dh.alpha"
  const std::string& message() const { return message_; }

 private:
  std::string file_;
  int line_;
  int column_;
  std::string field_;
  std::string message_;
};

// base/vocab's JointType and its names ("revolute" / "continuous" / "prismatic")
using armenv::JointType;
using armenv::JointTypeName;

// standard DH parameters of one joint: base/kinematics' row, H(i-1,i) = Rz(θ) Tz(d) Tx(a) Rx(α)
// with θ = theta_offset + q for revolute/continuous joints and d = d + q for prismatic joints
// (its `prismatic` follows JointSpec::type: the loader sets it, DhChainOf reads the type)
using DhParams = kinematics::DhJoint;

struct JointSpec {
  std::string name;
  JointType type = JointType::kRevolute;
  DhParams dh;
  // limits: lower/upper are rad (m for prismatic); ignored for continuous joints
  double lower = 0, upper = 0;
  double velocity = 0;  // rad/s or m/s, > 0
  double effort = 0;    // N·m or N, > 0
  // dynamics
  double damping = 0;   // N·m·s/rad, >= 0
  double friction = 0;  // N·m, >= 0
  // rotor inertia reflected to the joint, kg·m² (kg), >= 0: MuJoCo's armature. URDF has no
  // field for it: `armenv model urdf` writes it as an extra attribute of <dynamics>
  // (armature="..."), which urdfdom and other URDF readers ignore and urdf2mjcf reads
  double armature = 0;
  int line = 0;  // where the joint starts in the spec (1-based)
};

enum class ShapeKind { kCylinder, kBox, kSphere, kInertial };

// one shape of a link, placed in the link's DH frame by `pose` (origin xyz + rpy)
struct ShapeSpec {
  ShapeKind kind = ShapeKind::kBox;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();  // as written, m
  Eigen::Vector3d rpy = Eigen::Vector3d::Zero();  // as written, rad (URDF fixed-axis XYZ)
  // geometry
  double radius = 0;                               // cylinder, sphere
  double height = 0;                               // cylinder
  Axis axis = Axis::kZ;                            // cylinder axis in the shape frame
  Eigen::Vector3d size = Eigen::Vector3d::Zero();  // box edges
  // exactly one of density or mass for the primitives; explicit inertial gives both below
  std::optional<double> density;  // kg/m³
  std::optional<double> mass;     // kg
  // explicit inertial: mass, com (shape frame) and inertia about the com (shape axes)
  Eigen::Vector3d com = Eigen::Vector3d::Zero();
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();
  int line = 0;
};

// a row of a published table to compare against (e.g. the paper's Table 5)
struct ReferenceRow {
  std::string source;                        // "Table 5"
  std::optional<double> mass;                // kg
  std::optional<Eigen::Vector3d> principal;  // diagonal of the printed tensor, kg·m²
  enum class About { kCom, kLinkOrigin } about = About::kLinkOrigin;
  int decimals = 3;  // printed precision: agreement means within half a unit of the last place
  int line = 0;
};

struct LinkSpec {
  std::string name;
  std::vector<ShapeSpec> shapes;
  Eigen::Vector4d rgba = Eigen::Vector4d(0.7, 0.7, 0.7, 1.0);
  std::optional<ReferenceRow> reference;
  // explicit mass properties of the whole link (in its DH frame), replacing those of its shapes,
  // which then give geometry only (what `armenv sysid fit` writes for a fitted link)
  std::optional<MassProperties> inertial;
  int line = 0;
};

struct ToolSpec {
  std::string name = "tool";
  std::string link;  // which link carries it (usually the last)
  int link_index = -1;
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();  // in the link's DH frame, m
  int line = 0;
};

// a parallel-jaw gripper on the tool point (docs/spec_and_model.md "Robot spec format",
// end_effector). In the tool link's DH frame at the tool point, +z is the approach direction and
// the fingers open along ±y: finger joint q ∈ [0, travel()] moves each finger q away from its
// closed place, so the gap between the pads is closed_gap + 2q (closed_gap 0: the closed pads
// touch). The left finger's joint is actuated, the right finger's is a URDF <mimic> of it
// (multiplier 1, offset 0). The tool frame moves to the grip point, between the pads' centres.
struct GripperSpec {
  std::string name = "gripper";  // prefix of its links and joints
  double stroke = 0;             // widest gap between the pads, m (> closed_gap)
  double closed_gap = 0;         // gap between the pads when closed, m (>= 0)
  // boxes, edges in m along x (across the jaw), y (the opening axis), z (the approach)
  Eigen::Vector3d finger = Eigen::Vector3d::Zero();  // from the tool point out along +z
  Eigen::Vector3d pad = Eigen::Vector3d::Zero();     // on the finger's inner face, at its tip
  double density = 0;                                // fingers and pads, kg/m³ (> 0)
  double velocity = 0;                               // finger speed limit, m/s (> 0)
  // the grip force limit: the driven finger's effort limit, N (> 0); closed on an object, each
  // pad squeezes it with half of it (the constraint carries the other half to the mimic finger)
  double effort = 0;
  double damping = 0;  // finger joints, N·s/m (>= 0)
  Eigen::Vector4d rgba = Eigen::Vector4d(0.2, 0.2, 0.22, 1.0);
  int line = 0;

  std::string left_joint() const { return name + "_left_finger_joint"; }    // actuated
  std::string right_joint() const { return name + "_right_finger_joint"; }  // the mimic
  std::string left_link() const { return name + "_left_finger"; }
  std::string right_link() const { return name + "_right_finger"; }
  // each finger's travel from closed to open, m: the finger joints' upper limit (lower 0)
  double travel() const { return (stroke - closed_gap) / 2; }
  // (gripper) => the grip point's depth along the approach from the tool point, m: the pads'
  // centre
  double grip_depth() const { return finger.z() - pad.z() / 2; }
};

struct RobotSpec {
  std::string name;
  std::string file;               // where it was loaded from ("" for text)
  std::vector<JointSpec> joints;  // n joints; joint i connects links[i] -> links[i+1]
  std::vector<LinkSpec> links;    // n + 1 links, links[0] is the base
  std::optional<ToolSpec> tool;
  std::optional<GripperSpec> gripper;  // `end_effector:`; needs the tool point it mounts on
  Eigen::Vector3d gravity = Eigen::Vector3d(0, 0, -9.81);  // m/s², in the base frame
};

// (YAML text, file name used in messages) => validated spec. Throws SpecError.
RobotSpec ParseSpec(const std::string& text, const std::string& file = "<spec>");

// (path) => validated spec. Throws SpecError (also when the file cannot be read).
RobotSpec LoadSpecFile(const std::string& path);

// (shape) => its mass properties in the link frame. Throws std::invalid_argument.
MassProperties ShapeMassProperties(const ShapeSpec& shape);

// (link) => mass properties of the whole link in its DH frame: its `inertial` when given, else
// all shapes combined.
MassProperties LinkMassProperties(const LinkSpec& link);

// (spec with a gripper, left or right finger) => the finger's link: its finger and pad boxes
// (density of the gripper) placed in the finger joint's frame (the tool point at q = 0, DH axes
// of the tool link), named left_link()/right_link()
LinkSpec GripperFingerLink(const RobotSpec& spec, bool left);

// (spec) => its DH chain for base/kinematics (prismatic joints add q to d)
kinematics::DhChain ChainFromSpec(const RobotSpec& spec);

// (rpy) => R = Rz(yaw) Ry(pitch) Rx(roll), URDF's convention
Eigen::Matrix3d RotationFromRpy(const Eigen::Vector3d& rpy);
// (R) => rpy with R = RotationFromRpy(rpy), pitch in [-π/2, π/2]
Eigen::Vector3d RpyFromRotation(const Eigen::Matrix3d& rotation);

}  // namespace armenv::model
