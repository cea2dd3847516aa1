// Playing an excitation trajectory in the env (`armenv sysid excite`): its position targets as
// an external policy of a rollout, the peaks of the motion the env actually made (the PID lags
// and overshoots), and the amplitudes shrunk per joint until that motion, not only the design,
// stays within the limits.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>

#include "env/dynamics/model.h"
#include "env/sim/arm_model.h"
#include "env/sim/rollout.h"
#include "env/sysid/excite.h"

namespace armenv::sysid {

// plays a trajectory: the action after observation s is the target at (s + 1) control periods
class TrajectoryPolicy : public sim::ExternalPolicy {
 public:
  TrajectoryPolicy(FourierTrajectory trajectory, double control_period);
  sim::ActionMode mode() const override { return sim::ActionMode::kPosition; }
  std::string name() const override { return "sysid-excite"; }
  void Act(int n, const int* episodes, const int* steps, const double* observations,
           double* actions) override;

 private:
  FourierTrajectory trajectory_;
  double control_period_;
};

// (arm) => a ContactCheck on MuJoCo's own collision model of the arm: the actuated joints at
// q, the others at qpos0, any contact (self or scene) counts. Owns its mjData; one thread.
ContactCheck ArmContactCheck(std::shared_ptr<const sim::ArmModel> arm);

// peaks of a played episode as fractions of each joint's limit (nv each; see ExciteResult)
struct PlayedPeaks {
  Eigen::VectorXd position, velocity, effort;
  int contact_steps = 0;  // steps that ended with a contact
};

// (arm (config: task none, one episode as long as the motion), dynamics model with the limits,
// trajectory, seed, output dataset or "") => the played peaks; the dataset written when `out`
// is given. Throws as sim::RunRollout does.
PlayedPeaks PlayTrajectory(std::shared_ptr<const sim::ArmModel> arm, const dynamics::Model& model,
                           const FourierTrajectory& trajectory, uint64_t seed,
                           const std::string& out = "");

// fraction of a limit the played motion may reach (velocity, effort; position: of the range's
// half-width)
inline constexpr double kPlayedLimit = 0.95;
inline constexpr int kMaxPlayShrinks = 10;

// (arm, model, trajectory, seed) => the trajectory with each joint's amplitude shrunk until its
// played velocity, position and effort stay within kPlayedLimit of the limits (all joints when
// an effort limit is passed, since the torques couple, or when the played motion touches
// anything); *peaks the final played peaks. Throws
// std::runtime_error when kMaxPlayShrinks shrinks are not enough.
FourierTrajectory FitToPlayedLimits(std::shared_ptr<const sim::ArmModel> arm,
                                    const dynamics::Model& model, FourierTrajectory trajectory,
                                    uint64_t seed, PlayedPeaks* peaks);

}  // namespace armenv::sysid
