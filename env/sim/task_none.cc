// Task "none": no goal. Reward 0, never terminates, an empty target (the field is still
// declared, with size 0, so every task has the same observation field names).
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

}  // namespace

std::unique_ptr<const Task> MakeNoneTask(const TaskConfig&, const ArmPhysics&) {
  return std::make_unique<NoneTask>();
}

}  // namespace armenv::sim
