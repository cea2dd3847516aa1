// MakeTask: the built-in tasks by kind, and what they share.
#include "env/sim/task.h"

#include <algorithm>
#include <cmath>

namespace armenv::sim {

std::unique_ptr<const Task> MakeTask(const TaskConfig& config, const ArmPhysics& physics) {
  switch (config.kind) {
    case TaskKind::kReach:
      return MakeReachTask(config, physics);
    case TaskKind::kTrack:
      return MakeTrackTask(config, physics);
    case TaskKind::kNone:
      break;
  }
  return MakeNoneTask(config, physics);
}

double ControlCost(const ArmPhysics& physics, const double* effort) {
  const auto& joints = physics.joints;
  double cost = 0;
  for (size_t k = 0; k < joints.size(); ++k) {
    const double limit = std::max(std::abs(joints[k].effort_low), std::abs(joints[k].effort_high));
    const double u = std::isfinite(limit) && limit > 0 ? effort[k] / limit : effort[k];
    cost += u * u;
  }
  return cost;
}

}  // namespace armenv::sim
