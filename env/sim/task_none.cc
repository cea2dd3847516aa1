// Task "none": no goal. Reward 0, never terminates, an empty target (the field is still
// declared, with size 0, so every task has the same observation field names). No keys of its
// own.
#include "env/sim/task.h"

namespace armenv::sim {
namespace {

class NoneTask : public Task {
 public:
  const char* name() const override { return "none"; }
  int target_size() const override { return 0; }
  std::vector<FieldDecl> ObservationFields(const ArmPhysics&) const override {
    return {{"target", "rad|m", {}, {}}};
  }
  TaskOutcome Evaluate(const ArmPhysics&, const mjData*, const double*,
                       const double*) const override {
    return TaskOutcome();
  }
};

constexpr const char* kNoneKeys[] = {nullptr};

std::unique_ptr<const Task> MakeNone(const TaskConfig&, const ArmPhysics&) {
  return std::make_unique<NoneTask>();
}

std::string WriteNone(const TaskConfig&) { return ""; }

}  // namespace

extern const TaskDef kNoneTaskDef;
const TaskDef kNoneTaskDef = {
    "none", "no goal: reward 0, never terminates", kNoneKeys, nullptr, MakeNone, WriteNone,
    nullptr};

}  // namespace armenv::sim
