// Stage 2 of the URDF -> MJCF converter: the intermediate representation.
//
// Plain structs in MuJoCo's vocabulary, with every URDF-specific decision already taken
// (frames composed, inertias rotated, meshes resolved, policies applied). The writer (stage 3)
// only prints them. Lengths are metres, angles radians, masses kg, inertias kg·m².
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

namespace armenv::convert {

using Vec3 = std::array<double, 3>;
using Quat = std::array<double, 4>;  // w x y z, unit

// a rigid transform relative to the parent frame
struct Pose {
  Vec3 pos{0, 0, 0};
  Quat quat{1, 0, 0, 0};
};

// mass properties of a body, in the body frame
struct Inertial {
  double mass = 0;
  Vec3 pos{0, 0, 0};          // centre of mass
  Quat quat{1, 0, 0, 0};      // principal axes (identity when the tensor is diagonal in the body)
  Vec3 diaginertia{0, 0, 0};  // principal moments about the centre of mass
};

enum class JointKind { kHinge, kSlide, kFree };

struct Joint {
  std::string name;
  JointKind kind = JointKind::kHinge;
  Vec3 axis{0, 0, 1};  // unit, body frame
  bool limited = false;
  double range_lower = 0;  // rad or m (when limited)
  double range_upper = 0;
  double damping = 0;       // N·m·s/rad or N·s/m
  double frictionloss = 0;  // N·m or N
  double armature = 0;      // kg·m² or kg: <dynamics armature="..."> (not URDF's; armenv's)
  double effort = 0;        // URDF effort limit, N·m or N; 0 = none given
  double velocity = 0;      // URDF velocity limit, rad/s or m/s; 0 = none given
  bool mimic = false;       // driven by an equality constraint, not by an actuator
};

enum class GeomKind { kBox, kCylinder, kSphere, kMesh, kCapsule };

struct Geom {
  std::string name;
  GeomKind kind = GeomKind::kBox;
  // MuJoCo sizes: box half-extents; cylinder and capsule radius, half-length; sphere r
  Vec3 size{0, 0, 0};
  std::string mesh;  // asset name when kind == kMesh
  Pose pose;
  bool visual = false;   // visual class (group 2, collides with nothing) or collision class
  std::string material;  // asset name, or empty
};

struct Site {
  std::string name;
  Pose pose;
};

struct Body {
  std::string name;
  int parent = -1;  // index into MjcfModel::bodies; -1 for the world body
  Pose pose;        // relative to the parent body
  std::vector<Joint> joints;
  std::optional<Inertial> inertial;  // absent: massless body
  std::vector<Geom> geoms;
  std::vector<Site> sites;
  std::vector<int> children;  // indices into MjcfModel::bodies, in output order
};

struct MeshAsset {
  std::string name;
  std::string file;  // as written into the MJCF (absolute, or relative to the output file)
  Vec3 scale{1, 1, 1};
};

struct MaterialAsset {
  std::string name;
  std::array<double, 4> rgba{0.5, 0.5, 0.5, 1};
};

enum class ActuatorKind { kMotor, kPosition };

struct Actuator {
  std::string name;
  std::string joint;
  ActuatorKind kind = ActuatorKind::kMotor;
  bool ctrl_limited = false;
  double ctrl_lower = 0, ctrl_upper = 0;
  bool force_limited = false;
  double force_lower = 0, force_upper = 0;
  double kp = 0;  // position servo gain (kPosition only)
};

// joint1 = offset + multiplier · joint2 (URDF mimic)
struct JointEquality {
  std::string name;
  std::string joint1;
  std::string joint2;
  double offset = 0;
  double multiplier = 1;
  double timeconst = 0;  // solref's time constant, s (damping ratio 1); 0 = MuJoCo's default
  // solimp's impedance at zero and at `width` of violation (its width 0.001 m, MuJoCo's
  // default); 0 = MuJoCo's default (0.9, 0.95)
  double impedance0 = 0, impedance_width = 0;
};

enum class SensorKind { kJointPos, kJointVel, kActuatorFrc };

struct Sensor {
  std::string name;
  SensorKind kind = SensorKind::kJointPos;
  std::string target;  // joint or actuator name
};

struct CustomNumeric {
  std::string name;
  std::vector<double> data;
};

struct ContactExclude {
  std::string body1;
  std::string body2;
  std::string comment;  // written as an XML comment before the element (why it is excluded)
};

struct SimOptions {
  double timestep = 0.001;  // s
  std::string integrator = "Euler";
  // MuJoCo 2.2's opt.collision: "all" (default), or "predefined" (only the <pair>s are tested,
  // MuJoCo's broadphase is skipped)
  std::string collision = "all";
  Vec3 gravity{0, 0, -9.81};  // m/s²
  // MuJoCo 2.2 preallocates contacts and constraint rows; 0 = sized from the model:
  // nconmax = max(100, 10 per collision geom) up to 500, njmax = max(500, 4 per contact + 2 per
  // joint) up to 3000
  int nconmax = 0;
  int njmax = 0;
};

// an explicit contact pair (MuJoCo's <contact><pair>, its contact parameters at MuJoCo's
// defaults, which equal those of two default geoms)
struct ContactPair {
  std::string geom1;
  std::string geom2;
  std::string comment;  // written as an XML comment before the element
};

// a whole MJCF model; bodies[0] is the world body
struct MjcfModel {
  std::string model_name;
  std::string banner;  // the XML comment at the top, without the comment markers
  SimOptions options;
  std::vector<Body> bodies;
  std::vector<MeshAsset> meshes;
  std::vector<MaterialAsset> materials;
  std::vector<Actuator> actuators;
  std::vector<JointEquality> equalities;
  std::vector<Sensor> sensors;
  std::vector<CustomNumeric> numerics;
  std::vector<ContactExclude> excludes;
  std::vector<ContactPair> pairs;
  // XML comments written at the top of <contact> (e.g. the pairs collision pruning kept)
  std::vector<std::string> contact_notes;
};

}  // namespace armenv::convert
