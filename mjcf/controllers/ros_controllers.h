// ros_control controller YAML (ROS 1): reading and writing the subset armenv simulates.
//
// Supported controller types, with the parameters ROS 1 reads for them:
//   joint_state_controller/JointStateController     publish_rate (Hz, required, > 0)
//   effort_controllers/JointPositionController      joint (required), pid: {p (required), i, d,
//                                                   i_clamp, i_clamp_min, i_clamp_max, antiwindup}
//   effort_controllers/GripperActionController      joint (required), gains: {JOINT: {the pid
//                                                   keys above}} (required), max_effort (N, > 0,
//                                                   required here: ROS's default 0 means
//                                                   "unlimited"), goal_tolerance (m, default
//                                                   0.01), stall_velocity_threshold (m/s, 0.001),
//                                                   stall_timeout (s, 1), action_monitor_rate (Hz)
// A gripper action controller is a position PID on its one joint whose effort is clamped to
// max_effort (ROS 1 gripper_action_controller's effort adapter); armenv simulates it as a
// position controller (it is listed among position_controllers, with `gripper` set) and the
// converter takes max_effort as the finger actuator's effort limit when it is the lower.
//
// Gains follow control_toolbox::Pid::init (ROS 1): `p` is required, `i` and `d` default to 0,
// `i_clamp` defaults to 0 and sets [i_clamp_min, i_clamp_max] = [-|i_clamp|, |i_clamp|];
// `i_clamp_min`/`i_clamp_max`, when present, override one side each (forced to <= 0 and >= 0),
// `antiwindup` defaults to false. A missing clamp therefore means a clamp of 0: the integral term
// is always 0 and the controller runs as PD. The parser keeps that behaviour and adds a warning.
//
// Controllers may sit at the top level (as in the paper's Table 6) or under one or more
// namespace maps (`arm: {joint1_position_controller: {...}}`, as robot packages often do).
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

namespace armenv {

// thrown for any invalid controllers file; what() starts with "SOURCE:LINE: "
class ControllersError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

inline constexpr char kJointStateControllerType[] = "joint_state_controller/JointStateController";
inline constexpr char kJointPositionControllerType[] = "effort_controllers/JointPositionController";
inline constexpr char kGripperActionControllerType[] = "effort_controllers/GripperActionController";

// PID gains of one joint, with control_toolbox's meaning. Units for a hinge joint: p in N·m/rad,
// i in N·m/(rad·s), d in N·m·s/rad, clamps in N·m (they bound the integral term, not the error).
struct PidGains {
  double p = 0;
  double i = 0;
  double d = 0;
  double i_clamp_min = 0;  // <= 0
  double i_clamp_max = 0;  // >= 0
  bool antiwindup = false;
  // whether the YAML gave any of i_clamp / i_clamp_min / i_clamp_max (informational)
  bool has_i_clamp = false;
};

struct JointStateControllerConfig {
  std::string name;         // the YAML key, e.g. "joint_state_controller"
  double publish_rate = 0;  // Hz
  int line = 0;             // 1-based line of the key in the source, 0 when built in code
};

struct JointPositionControllerConfig {
  std::string name;   // the YAML key, e.g. "joint1_position_controller"
  std::string joint;  // joint name in the URDF/MJCF
  PidGains pid;
  int line = 0;  // 1-based line of the key in the source, 0 when built in code
  // an effort_controllers/GripperActionController (ROS 1 gripper_action_controller), whose
  // parameters follow; `pid` is its gains/JOINT entry
  bool gripper = false;
  double max_effort = 0;                    // N (or N·m), > 0: the PID's output is clamped to it
  double goal_tolerance = 0.01;             // m: a goal within it has been reached
  double stall_velocity_threshold = 0.001;  // m/s: slower than this counts as stalled
  double stall_timeout = 1.0;               // s: stalled this long (on an object) ends the goal
};

struct ControllersConfig {
  std::string source;  // file name used in messages
  std::vector<JointStateControllerConfig> joint_state_controllers;
  // in file order, gripper action controllers among them
  std::vector<JointPositionControllerConfig> position_controllers;
  // non-fatal findings ("SOURCE:LINE: ..."), e.g. a non-zero `i` without an integral clamp
  std::vector<std::string> warnings;

  // the controller for `joint`, or nullptr
  const JointPositionControllerConfig* FindJoint(const std::string& joint) const;
};

// (YAML text, source name for messages) => parsed controllers.
// Throws ControllersError naming source and line for: YAML syntax errors, an unknown controller
// `type`, a map without `type`, a missing/invalid `joint`, `publish_rate` or `pid`/`p`,
// a non-numeric or non-finite gain, a joint driven by two controllers.
[[nodiscard]] ControllersConfig ParseControllersYaml(const std::string& text,
                                                     const std::string& source = "controllers");

// (path) => parsed controllers; throws ControllersError when the file cannot be read.
[[nodiscard]] ControllersConfig LoadControllersFile(const std::string& path);

// (config, the model's joint names) => nothing; throws ControllersError naming the controller,
// its line and the joint when a controller drives a joint the model does not have.
void CheckControllerJoints(const ControllersConfig& config,
                           const std::vector<std::string>& model_joints);

// (config) => ros_control YAML text that ParseControllersYaml reads back to the same values
// (numbers at round-trip precision, locale-independent). Every position controller is written
// with an explicit integral clamp (`i_clamp` when symmetric, else `i_clamp_min`/`i_clamp_max`)
// and `antiwindup`. `header` lines are written first as `# ` comments.
[[nodiscard]] std::string WriteControllersYaml(const ControllersConfig& config,
                                               const std::string& header = "");

}  // namespace armenv
