// Task "lift": raise the object by lift_height (robosuite's Lift, as a goal).
// The object tasks' shared part (goal, reward, start pose, fitted scene) is task_object.h.
#include "env/sim/task_object.h"

namespace armenv::sim {
namespace {

void CheckLift(const TaskConfig& config) { CheckObjectTask(ObjectTaskKind::kLift, config); }

std::unique_ptr<const Task> MakeLift(const TaskConfig& config, const ArmPhysics& physics) {
  return MakeObjectTask(ObjectTaskKind::kLift, config, physics);
}

std::string WriteLift(const TaskConfig& config) {
  return WriteObjectTask(ObjectTaskKind::kLift, config);
}

}  // namespace

extern const TaskDef kLiftTaskDef;
const TaskDef kLiftTaskDef = {"lift",
                              "raise the object by lift_height (robosuite's Lift, as a goal)",
                              kLiftKeys,
                              CheckLift,
                              MakeLift,
                              WriteLift,
                              RecommendObjectTask,
                              FitObjectScene};

}  // namespace armenv::sim
