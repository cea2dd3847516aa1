// Task "push": slide the object on the table to a goal drawn per episode (Fetch's Push).
// The object tasks' shared part (goal, reward, start pose, fitted scene) is task_object.h.
#include "env/sim/task_object.h"

namespace armenv::sim {
namespace {

void CheckPush(const TaskConfig& config) { CheckObjectTask(ObjectTaskKind::kPush, config); }

std::unique_ptr<const Task> MakePush(const TaskConfig& config, const ArmPhysics& physics) {
  return MakeObjectTask(ObjectTaskKind::kPush, config, physics);
}

std::string WritePush(const TaskConfig& config) {
  return WriteObjectTask(ObjectTaskKind::kPush, config);
}

}  // namespace

extern const TaskDef kPushTaskDef;
const TaskDef kPushTaskDef = {
    "push",
    "slide the object on the table to a goal drawn per episode (Fetch's Push)",
    kPushKeys,
    CheckPush,
    MakePush,
    WritePush,
    RecommendObjectTask,
    FitObjectScene};

}  // namespace armenv::sim
