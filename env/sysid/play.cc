// Playing an excitation trajectory in the env (see play.h).
#include "env/sysid/play.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "env/sim/env.h"

namespace armenv::sysid {

TrajectoryPolicy::TrajectoryPolicy(FourierTrajectory trajectory, double control_period)
    : trajectory_(std::move(trajectory)), control_period_(control_period) {}

void TrajectoryPolicy::Act(int n, const int*, const int* steps, const double*, double* actions) {
  const int nv = static_cast<int>(trajectory_.q_start.size());
  Eigen::VectorXd q, qd, qdd;
  for (int i = 0; i < n; ++i) {
    trajectory_.Evaluate((steps[i] + 1) * control_period_, &q, &qd, &qdd);
    for (int k = 0; k < nv; ++k) actions[i * nv + k] = q[k];
  }
}

ContactCheck ArmContactCheck(std::shared_ptr<const sim::ArmModel> arm) {
  std::shared_ptr<mjData> d(mj_makeData(arm->mj()), mj_deleteData);
  return [arm, d](const Eigen::VectorXd& q) {
    const mjModel* m = arm->mj();
    mju_copy(d->qpos, m->qpos0, m->nq);
    for (int k = 0; k < static_cast<int>(q.size()); ++k) d->qpos[arm->joints()[k].qpos_adr] = q[k];
    mj_fwdPosition(m, d.get());
    return d->ncon > 0;
  };
}

PlayedPeaks PlayTrajectory(std::shared_ptr<const sim::ArmModel> arm, const dynamics::Model& model,
                           const FourierTrajectory& trajectory, uint64_t seed,
                           const std::string& out) {
  const int nv = model.nv();
  PlayedPeaks p{Eigen::VectorXd::Zero(nv), Eigen::VectorXd::Zero(nv), Eigen::VectorXd::Zero(nv)};
  sim::RolloutOptions ro;
  ro.policy = sim::RolloutPolicy::kExternal;
  ro.external = std::make_shared<TrajectoryPolicy>(trajectory, arm->config().control_period);
  ro.seed = seed;
  ro.out = out;
  ro.observer = [&](int, const sim::Env& env) {
    const mjData* d = env.data();
    p.contact_steps += d->ncon > 0;
    for (int k = 0; k < nv; ++k) {
      const dynamics::Body& b = model.bodies[k];
      const sim::ActuatedJoint& j = arm->joints()[k];
      if (b.limited) {
        const double mid = 0.5 * (b.upper + b.lower), half = 0.5 * (b.upper - b.lower);
        p.position[k] = std::max(p.position[k], std::abs(d->qpos[j.qpos_adr] - mid) / half);
      }
      if (b.velocity > 0) {
        p.velocity[k] = std::max(p.velocity[k], std::abs(d->qvel[j.dof_adr]) / b.velocity);
      }
      if (b.effort > 0) p.effort[k] = std::max(p.effort[k], std::abs(d->ctrl[k]) / b.effort);
    }
  };
  (void)sim::RunRollout(arm, ro);
  return p;
}

FourierTrajectory FitToPlayedLimits(std::shared_ptr<const sim::ArmModel> arm,
                                    const dynamics::Model& model, FourierTrajectory t,
                                    uint64_t seed, PlayedPeaks* peaks) {
  for (int round = 0; round <= kMaxPlayShrinks; ++round) {
    *peaks = PlayTrajectory(arm, model, t, seed);
    bool within = true;
    const double effort = peaks->effort.maxCoeff();
    for (int k = 0; k < model.nv(); ++k) {
      const double worst = std::max(peaks->position[k], peaks->velocity[k]);
      double scale = 1;
      if (worst > kPlayedLimit) scale = kPlayedLimit / worst;
      if (effort > kPlayedLimit) scale = std::min(scale, kPlayedLimit / effort);
      if (peaks->contact_steps > 0) scale = std::min(scale, kPlayedLimit);
      if (scale < 1) {
        within = false;
        // a little more than the ratio: the response is not quite linear in the amplitude
        t.a.row(k) *= 0.98 * scale;
        t.b.row(k) *= 0.98 * scale;
      }
    }
    if (within) return t;
  }
  throw std::runtime_error("the played motion still passes a limit after " +
                           std::to_string(kMaxPlayShrinks) +
                           " shrinks of the amplitudes (are the PID gains tracking at all?)");
}

}  // namespace armenv::sysid
