// armenv's one JointType: the kinds of moving joint a serial arm has, in the robot spec
// (mjcf/model) and in the dynamics model (env/dynamics), named as URDF names them.
#pragma once

namespace armenv {

enum class JointType { kRevolute, kContinuous, kPrismatic };

// (type) => "revolute" / "continuous" / "prismatic"
inline const char* JointTypeName(JointType type) {
  switch (type) {
    case JointType::kRevolute:
      return "revolute";
    case JointType::kContinuous:
      return "continuous";
    case JointType::kPrismatic:
      return "prismatic";
  }
  return "?";
}

}  // namespace armenv
