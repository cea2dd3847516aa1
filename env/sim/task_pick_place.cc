// Task "pick_place": carry the object to a goal drawn per episode, in the air in half of them
// (Fetch's PickAndPlace). The object tasks' shared part (goal, reward, start pose, fitted scene) is
// task_object.h.
#include "env/sim/task_object.h"

namespace armenv::sim {
namespace {

void CheckPickPlace(const TaskConfig& config) {
  CheckObjectTask(ObjectTaskKind::kPickPlace, config);
}

std::unique_ptr<const Task> MakePickPlace(const TaskConfig& config, const ArmPhysics& physics) {
  return MakeObjectTask(ObjectTaskKind::kPickPlace, config, physics);
}

std::string WritePickPlace(const TaskConfig& config) {
  return WriteObjectTask(ObjectTaskKind::kPickPlace, config);
}

}  // namespace

extern const TaskDef kPickPlaceTaskDef;
const TaskDef kPickPlaceTaskDef = {"pick_place",
                                   "carry the object to a goal drawn per episode, in the air in "
                                   "half of them (Fetch's PickAndPlace)",
                                   kPickPlaceKeys,
                                   CheckPickPlace,
                                   MakePickPlace,
                                   WritePickPlace,
                                   RecommendObjectTask,
                                   FitObjectScene};

}  // namespace armenv::sim
