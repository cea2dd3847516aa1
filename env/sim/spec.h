// The declared spec of an env: fields with a name, a size, bounds per value and a unit. The
// observation is one flat vector of doubles laid out as its fields in order; ArmModel declares
// the arm's fields in one table (arm_model.cc, kArmFields), its Task declares its own, and the
// server serialises the result into spec_reply_t's document as it is (env/net/spec_document.h).
// Reset options are declared the same way: the task its target's, the model its joints' and
// its scene objects' (ArmModel::reset_option_spec).
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace armenv::sim {

// one declared field: its size is the number of bounds
struct FieldDecl {
  std::string name;          // "qpos", "qvel", "effort", "pid_error", "ee_pos", "target", ...
  std::string unit;          // "rad|m", "rad/s|m/s", "N·m|N", "m", "s", "steps"
  std::vector<double> low;   // (size) lower bounds, -inf when unbounded
  std::vector<double> high;  // (size) upper bounds, +inf when unbounded
};

// one declared reset option: a value a reset may give (a reach target's coordinate, a joint's
// initial position, an object's pose), accepted inside [low, high]
struct OptionDecl {
  std::string name;  // "target_x", "q_<joint>", "object_<body>_yaw", ...
  std::string unit;  // "m", "rad|m", "rad"
  double low = 0;    // the accepted range, finite
  double high = 0;
};

// bounds of one named observation field inside the flat observation vector
struct ObservationField {
  std::string name;
  int offset = 0;            // index of the first value in the observation vector
  int size = 0;              // number of values
  std::vector<double> low;   // (size) lower bounds, -inf when unbounded
  std::vector<double> high;  // (size) upper bounds, +inf when unbounded
  std::string unit;
};

// observation layout: one flat vector of doubles, the fields in order (header-only, so that a
// backend of the server declares its observation with it without the env core)
struct ObservationSpec {
  int size = 0;
  std::vector<ObservationField> fields;

  // the field with this name, or nullptr
  const ObservationField* Find(const std::string& name) const {
    for (const auto& f : fields) {
      if (f.name == name) return &f;
    }
    return nullptr;
  }

  // (declared field) => appended at offset `size`
  void Append(FieldDecl field) {
    ObservationField f;
    f.name = std::move(field.name);
    f.offset = size;
    f.size = static_cast<int>(field.low.size());
    f.low = std::move(field.low);
    f.high = std::move(field.high);
    f.unit = std::move(field.unit);
    size += f.size;
    fields.push_back(std::move(f));
  }
};

}  // namespace armenv::sim
