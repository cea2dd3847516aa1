// Task "reach": bring the end-effector site to a target point.
//
// Target: the site's position at a joint configuration drawn uniformly (limited joints in their
// range, unlimited hinges in [-pi, pi), slides at qpos0), so every target is reachable by
// construction; with collision_free_targets a configuration with contacts is drawn again (at
// most kMaxTargetDraws times, then the last one is used). A reset may give the target (3
// values, m). Reward -|site - target| - control_cost_weight * ControlCost; success within
// success_threshold m, which ends the episode when terminate_on_success.
#include <cmath>

#include "env/sim/random.h"
#include "env/sim/task.h"

namespace armenv::sim {
namespace {

// collision_free_targets: configurations drawn per target at most (then the last one is used)
constexpr int kMaxTargetDraws = 100;

class ReachTask : public Task {
 public:
  explicit ReachTask(const TaskConfig& config) : config_(config) {}

  const char* name() const override { return "reach"; }
  int target_size() const override { return 3; }
  int target_option_size() const override { return 3; }
  bool reads_kinematics() const override { return true; }

  std::vector<FieldDecl> ObservationFields(const ArmPhysics& physics) const override {
    const double r = physics.reach_radius;
    return {{"target", "m", std::vector<double>(3, -r), std::vector<double>(3, r)}};
  }

  void InitialiseEpisode(const ArmPhysics& physics, mjData* d, std::mt19937_64* rng,
                         const double* given_target, double* target) const override {
    InitialiseEpisodeIn(physics, d, rng, given_target, 1.0, target);
  }

  void InitialiseEpisodeIn(const ArmPhysics& physics, mjData* d, std::mt19937_64* rng,
                           const double* given_target, double region,
                           double* target) const override {
    if (given_target) {
      std::copy(given_target, given_target + 3, target);
      return;
    }
    const mjModel* m = physics.mj();
    // collision_free_targets: draw again while the configuration has contacts (the arm in
    // itself or its base), a bounded number of times
    for (int draw = 1;; ++draw) {
      mj_resetData(m, d);
      for (int j = 0; j < m->njnt; ++j) {
        const int adr = m->jnt_qposadr[j];
        // the whole range (region 1), or the fraction `region` of it around qpos0
        const double q0 = m->qpos0[adr];
        if (m->jnt_limited[j]) {
          const double lo = m->jnt_range[2 * j], hi = m->jnt_range[2 * j + 1];
          d->qpos[adr] = region == 1.0
                             ? Uniform(rng, lo, hi)
                             : Uniform(rng, q0 + region * (lo - q0), q0 + region * (hi - q0));
        } else if (m->jnt_type[j] == mjJNT_HINGE) {
          d->qpos[adr] = region == 1.0 ? Uniform(rng, -M_PI, M_PI)
                                       : Uniform(rng, q0 - region * M_PI, q0 + region * M_PI);
        }
      }
      if (!config_.collision_free_targets) {
        mj_kinematics(m, d);
        break;
      }
      mj_fwdPosition(m, d);  // kinematics and collision detection
      if (d->ncon == 0 || draw >= kMaxTargetDraws) break;
    }
    const double* site = d->site_xpos + 3 * physics.site_id;
    std::copy(site, site + 3, target);
  }

  double Potential(const ArmPhysics& physics, const mjData* d,
                   const double* target) const override {
    const double* p = d->site_xpos + 3 * physics.site_id;
    double distance = 0;
    for (int i = 0; i < 3; ++i) distance += (p[i] - target[i]) * (p[i] - target[i]);
    return -std::sqrt(distance);
  }

  TaskOutcome Evaluate(const ArmPhysics& physics, const mjData* d, const double* effort,
                       const double* target) const override {
    const double cost = ControlCost(physics, effort);
    const double* p = d->site_xpos + 3 * physics.site_id;
    double distance = 0;
    for (int i = 0; i < 3; ++i) distance += (p[i] - target[i]) * (p[i] - target[i]);
    distance = std::sqrt(distance);
    TaskOutcome out;
    out.success = distance < config_.success_threshold;
    out.reward = -distance - config_.control_cost_weight * cost +
                 (out.success ? config_.success_reward : 0.0);
    out.terminated = out.success && config_.terminate_on_success;
    return out;
  }

 private:
  TaskConfig config_;
};

}  // namespace

std::unique_ptr<const Task> MakeReachTask(const TaskConfig& config, const ArmPhysics&) {
  return std::make_unique<ReachTask>(config);
}

}  // namespace armenv::sim
