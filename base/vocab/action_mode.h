// armenv's one ActionMode: how a step's action is interpreted, numbered as on the wire
// (step_request_t.lcm's MODE_*; env/net/protocol.h checks the two agree at compile time).
#pragma once

#include <cstdint>

namespace armenv {

enum class ActionMode : int8_t {
  kPosition = 1,  // PID target per actuated joint, rad or m (within the position bounds)
  kTorque = 2,    // effort per actuated joint, N·m (hinge) or N (slide), before the effort clamp
  // a value in [-1, 1] per actuated joint, mapped linearly onto the position bounds
  kNormalizedPosition = 3,
  // a value in [-1, 1] per actuated joint, mapped linearly onto the torque bounds (the effort
  // limits: -1 -> low, 1 -> high); offered when every effort limit is finite
  kNormalizedTorque = 4,
};

// (mode) => "position" | "torque" | "normalized_position" | "normalized_torque"; nullptr for a
// number that is no ActionMode (a wire value is cast before it is checked)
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
  }
  return nullptr;
}

// (mode) => whether it is one of the four (a wire value may be anything)
inline bool IsKnownActionMode(ActionMode mode) { return ActionModeName(mode) != nullptr; }

// (mode) => whether the action drives the position PID (position and normalized_position)
inline bool IsPositionMode(ActionMode mode) {
  return mode == ActionMode::kPosition || mode == ActionMode::kNormalizedPosition;
}
inline bool IsNormalizedMode(ActionMode mode) {
  return mode == ActionMode::kNormalizedTorque || mode == ActionMode::kNormalizedPosition;
}

}  // namespace armenv
