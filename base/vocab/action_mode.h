// armenv's one ActionMode: how a step's action is interpreted, numbered as on the wire
// (step_request_t.lcm's MODE_*; env/net/protocol.h checks the two agree at compile time). What
// each mode does, its length, bounds and units are declared by its entry in the env's mode
// registry (env/sim/action_modes.h); this is only the vocabulary every layer shares.
#pragma once

#include <cstdint>
#include <cstring>

namespace armenv {

enum class ActionMode : int8_t {
  kPosition = 1,  // PID target per actuated joint, rad or m (within the position bounds)
  kTorque = 2,    // effort per actuated joint, N·m (hinge) or N (slide), before the effort clamp
  // a value in [-1, 1] per actuated joint, mapped linearly onto the position bounds
  kNormalizedPosition = 3,
  // a value in [-1, 1] per actuated joint, mapped linearly onto the torque bounds (the effort
  // limits: -1 -> low, 1 -> high); offered when every effort limit is finite
  kNormalizedTorque = 4,
  // Cartesian modes, each value in [-1, 1] (env/sim/action_modes.h has the scales):
  kEeDeltaPos = 5,   // (3) a move of the tool goal, up to ee_step m per axis
  kEePos = 6,        // (3) an absolute tool goal in the announced workspace box
  kEeDeltaPose = 7,  // (6) a move and an axis-angle turn of the tool goal (>= 6 joints)
  kEeDeltaCyl = 8,   // (3) a move in radius, turn and height about the base's vertical axis
  kOscPos = 9,       // (3) ee_delta_pos's goal, reached by operational-space torques
  kOscPose = 10,     // (6) ee_delta_pose's goal, reached by operational-space torques
};

// the largest ActionMode number (tables indexed by mode have kMaxActionMode + 1 entries)
inline constexpr int kMaxActionMode = 10;

// (mode) => its name ("position", "ee_delta_pos", ...); nullptr for a number that is no
// ActionMode (a wire value is cast before it is checked)
inline const char* ActionModeName(ActionMode mode) {
  switch (mode) {
    case ActionMode::kPosition:
      return "position";
    case ActionMode::kTorque:
      return "torque";
    case ActionMode::kNormalizedPosition:
      return "normalized_position";
    case ActionMode::kNormalizedTorque:
      return "normalized_torque";
    case ActionMode::kEeDeltaPos:
      return "ee_delta_pos";
    case ActionMode::kEePos:
      return "ee_pos";
    case ActionMode::kEeDeltaPose:
      return "ee_delta_pose";
    case ActionMode::kEeDeltaCyl:
      return "ee_delta_cyl";
    case ActionMode::kOscPos:
      return "osc_pos";
    case ActionMode::kOscPose:
      return "osc_pose";
  }
  return nullptr;
}

// (mode) => whether it is an ActionMode at all (a wire value may be anything)
inline bool IsKnownActionMode(ActionMode mode) { return ActionModeName(mode) != nullptr; }

// (name) => the mode of that name; false (mode untouched) for any other name
inline bool ParseActionMode(const char* name, ActionMode* mode) {
  for (int id = 1; id <= kMaxActionMode; ++id) {
    const char* n = ActionModeName(static_cast<ActionMode>(id));
    if (n && std::strcmp(n, name) == 0) {
      *mode = static_cast<ActionMode>(id);
      return true;
    }
  }
  return false;
}

// (mode) => whether it is one of the four joint-space modes (one value per actuated joint)
inline bool IsJointMode(ActionMode mode) {
  return static_cast<int>(mode) >= 1 && static_cast<int>(mode) <= 4;
}
// (mode, actuated joints) => the length of one action in that mode: the joints for the joint
// modes, 6 for the pose modes, 3 for the other Cartesian ones (the registry's ActionSpecs agree;
// SimActionModes.EveryModeDeclaresItsLengthAndWhyNot checks it); 0 for a number that is no mode
inline int ActionModeLength(ActionMode mode, int joints) {
  if (IsJointMode(mode)) return joints;
  if (mode == ActionMode::kEeDeltaPose || mode == ActionMode::kOscPose) return 6;
  return IsKnownActionMode(mode) ? 3 : 0;
}

// (mode) => whether the action drives the position PID directly (position, normalized_position)
inline bool IsPositionMode(ActionMode mode) {
  return mode == ActionMode::kPosition || mode == ActionMode::kNormalizedPosition;
}
inline bool IsNormalizedMode(ActionMode mode) {
  return mode == ActionMode::kNormalizedTorque || mode == ActionMode::kNormalizedPosition;
}

}  // namespace armenv
