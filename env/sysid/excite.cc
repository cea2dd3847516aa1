// Excitation trajectory design (see excite.h).
#include "env/sysid/excite.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

namespace armenv::sysid {

namespace {

// velocity limit used for a joint whose URDF gives none, rad/s (m/s)
constexpr double kDefaultVelocity = 2.0;
// half-width of the excursion allowed to a continuous joint, rad
constexpr double kContinuousExcursion = M_PI;
// effort shrink step and the most shrinks tried before a candidate is refused
constexpr double kShrink = 0.8;
constexpr int kMaxShrinks = 20;

enum class Failure { kNone, kPosition, kEffort, kContact };

// what one candidate came to
struct Evaluation {
  Failure failure = Failure::kNone;
  FourierTrajectory trajectory;
  double condition = std::numeric_limits<double>::infinity();
  Eigen::VectorXd position_peak, velocity_peak, effort_peak;
};

class Designer {
 public:
  Designer(const dynamics::Model& model, const dynamics::BaseParameters& base,
           const Eigen::VectorXd& q_start, const ExciteOptions& o, const ContactCheck& contact)
      : model_(model), base_(base), q_start_(q_start), o_(o), contact_(contact), data_(model) {
    const int nv = model.nv();
    pi_ = dynamics::StandardParameters(model);
    lo_.resize(nv);
    hi_.resize(nv);
    vmax_.resize(nv);
    for (int k = 0; k < nv; ++k) {
      const dynamics::Body& b = model.bodies[k];
      if (b.limited) {
        const double margin = o.position_margin * (b.upper - b.lower);
        lo_[k] = b.lower + margin;
        hi_[k] = b.upper - margin;
      } else {
        lo_[k] = q_start[k] - kContinuousExcursion;
        hi_[k] = q_start[k] + kContinuousExcursion;
      }
      if (!(q_start[k] > lo_[k] && q_start[k] < hi_[k])) {
        throw std::invalid_argument("excite: the start pose of " + b.joint_name + " (" +
                                    std::to_string(q_start[k]) +
                                    ") is not inside its range less the margin");
      }
      vmax_[k] = o.velocity_fraction * (b.velocity > 0 ? b.velocity : kDefaultVelocity);
    }
  }

  // (raw coefficients (nv x L) each) => the scaled, checked trajectory and its condition
  Evaluation Evaluate(Eigen::MatrixXd a, Eigen::MatrixXd b) {
    const int nv = model_.nv(), L = static_cast<int>(a.cols()), n = o_.samples_per_period;
    Evaluation e;
    // rest at the start: sum_l a_kl = 0, sum_l l b_kl = 0, on the first harmonic
    for (int k = 0; k < nv; ++k) {
      a(k, 0) -= a.row(k).sum();
      double lb = 0;
      for (int l = 0; l < L; ++l) lb += (l + 1) * b(k, l);
      b(k, 0) -= lb;
    }
    FourierTrajectory& t = e.trajectory;
    t.period = o_.period;
    t.q_start = q_start_;
    t.a = a;
    t.b = b;
    // per joint: the largest amplitude within the range and the velocity limit
    Eigen::VectorXd q, qd, qdd;
    Eigen::VectorXd up = Eigen::VectorXd::Zero(nv), down = Eigen::VectorXd::Zero(nv),
                    speed = Eigen::VectorXd::Zero(nv);
    for (int s = 0; s < n; ++s) {
      t.Evaluate(o_.period * s / n, &q, &qd, &qdd);
      for (int k = 0; k < nv; ++k) {
        up[k] = std::max(up[k], q[k] - q_start_[k]);
        down[k] = std::max(down[k], q_start_[k] - q[k]);
        speed[k] = std::max(speed[k], std::abs(qd[k]));
      }
    }
    for (int k = 0; k < nv; ++k) {
      double scale = speed[k] > 0 ? vmax_[k] / speed[k] : 1;
      if (up[k] > 0) scale = std::min(scale, (hi_[k] - q_start_[k]) / up[k]);
      if (down[k] > 0) scale = std::min(scale, (q_start_[k] - lo_[k]) / down[k]);
      t.a.row(k) *= scale;
      t.b.row(k) *= scale;
    }
    // all amplitudes down until the model's torque is within the effort limits
    Eigen::MatrixXd Y(nv, dynamics::StandardParameterCount(model_));
    bool within = false;
    for (int shrink = 0; shrink <= kMaxShrinks && !within; ++shrink) {
      if (shrink > 0) {
        t.a *= kShrink;
        t.b *= kShrink;
      }
      within = true;
      for (int s = 0; s < n && within; ++s) {
        t.Evaluate(o_.period * s / n, &q, &qd, &qdd);
        dynamics::ComputeRegressor(model_, data_, q, qd, qdd, Y);
        const Eigen::VectorXd tau = Y * pi_;
        for (int k = 0; k < nv; ++k) {
          const double effort = model_.bodies[k].effort;
          if (effort > 0 && std::abs(tau[k]) > o_.effort_fraction * effort) within = false;
        }
      }
    }
    if (!within) {
      e.failure = Failure::kEffort;
      return e;
    }
    // peaks and contacts over the period
    e.position_peak = Eigen::VectorXd::Zero(nv);
    e.velocity_peak = Eigen::VectorXd::Zero(nv);
    e.effort_peak = Eigen::VectorXd::Zero(nv);
    for (int s = 0; s < n; ++s) {
      t.Evaluate(o_.period * s / n, &q, &qd, &qdd);
      if (contact_ && contact_(q)) {
        e.failure = Failure::kContact;
        return e;
      }
      dynamics::ComputeRegressor(model_, data_, q, qd, qdd, Y);
      const Eigen::VectorXd tau = Y * pi_;
      for (int k = 0; k < nv; ++k) {
        const dynamics::Body& body = model_.bodies[k];
        if (body.limited) {
          const double mid = 0.5 * (body.upper + body.lower),
                       half = 0.5 * (body.upper - body.lower);
          e.position_peak[k] = std::max(e.position_peak[k], std::abs(q[k] - mid) / half);
        }
        const double v = body.velocity > 0 ? body.velocity : kDefaultVelocity;
        e.velocity_peak[k] = std::max(e.velocity_peak[k], std::abs(qd[k]) / v);
        if (body.effort > 0) {
          e.effort_peak[k] = std::max(e.effort_peak[k], std::abs(tau[k]) / body.effort);
        }
      }
    }
    e.condition = TrajectoryCondition(model_, base_, t, n);
    return e;
  }

 private:
  const dynamics::Model& model_;
  const dynamics::BaseParameters& base_;
  Eigen::VectorXd q_start_;
  ExciteOptions o_;
  ContactCheck contact_;
  dynamics::Data data_;
  Eigen::VectorXd pi_, lo_, hi_, vmax_;
};

}  // namespace

void FourierTrajectory::Evaluate(double t, Eigen::VectorXd* q, Eigen::VectorXd* qd,
                                 Eigen::VectorXd* qdd) const {
  const int nv = static_cast<int>(q_start.size());
  const double w = 2 * M_PI / period;
  *q = q_start;
  qd->setZero(nv);
  qdd->setZero(nv);
  for (int l = 0; l < harmonics(); ++l) {
    const double wl = w * (l + 1), s = std::sin(wl * t), c = std::cos(wl * t);
    for (int k = 0; k < nv; ++k) {
      (*q)[k] += (a(k, l) * s + b(k, l) * (1 - c)) / wl;
      (*qd)[k] += a(k, l) * c + b(k, l) * s;
      (*qdd)[k] += wl * (b(k, l) * c - a(k, l) * s);
    }
  }
}

double TrajectoryCondition(const dynamics::Model& model, const dynamics::BaseParameters& base,
                           const FourierTrajectory& trajectory, int samples) {
  const int nv = model.nv();
  dynamics::Data data(model);
  Eigen::MatrixXd Y(nv, dynamics::StandardParameterCount(model));
  Eigen::MatrixXd stacked(static_cast<Eigen::Index>(samples) * nv, base.rank);
  Eigen::VectorXd q, qd, qdd;
  for (int s = 0; s < samples; ++s) {
    trajectory.Evaluate(trajectory.period * s / samples, &q, &qd, &qdd);
    dynamics::ComputeRegressor(model, data, q, qd, qdd, Y);
    stacked.middleRows(s * nv, nv) = dynamics::BaseRegressor(base, Y);
  }
  for (int c = 0; c < base.rank; ++c) {
    const double norm = stacked.col(c).norm();
    if (norm == 0) return std::numeric_limits<double>::infinity();
    stacked.col(c) /= norm;
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(stacked);
  const Eigen::VectorXd& sv = svd.singularValues();
  const double smallest = sv[sv.size() - 1];
  return smallest > 0 ? sv[0] / smallest : std::numeric_limits<double>::infinity();
}

ExciteResult DesignExcitation(const dynamics::Model& model, const dynamics::BaseParameters& base,
                              const Eigen::VectorXd& q_start, const ExciteOptions& o,
                              const ContactCheck& in_contact) {
  const int nv = model.nv();
  if (q_start.size() != nv) {
    throw std::invalid_argument("excite: start pose: expected " + std::to_string(nv) +
                                " values, got " + std::to_string(q_start.size()));
  }
  if (!(o.period > 0) || o.harmonics < 1 || o.samples_per_period < 2 || o.candidates < 1 ||
      o.refine_iterations < 0 || !(o.position_margin >= 0 && o.position_margin < 0.5) ||
      !(o.velocity_fraction > 0 && o.velocity_fraction <= 1) ||
      !(o.effort_fraction > 0 && o.effort_fraction <= 1)) {
    throw std::invalid_argument(
        "excite: period > 0, harmonics >= 1, samples >= 2, candidates >= 1, margin in [0, 0.5), "
        "velocity and effort fractions in (0, 1] are required");
  }
  Designer designer(model, base, q_start, o, in_contact);
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> u(-1, 1);
  auto draw_row = [&](Eigen::MatrixXd* m, int k) {
    for (int l = 0; l < o.harmonics; ++l) (*m)(k, l) = u(rng) / (l + 1);
  };
  ExciteResult result;
  Eigen::MatrixXd best_a, best_b;
  Evaluation best;
  int failures[4] = {0, 0, 0, 0};
  // 1. random search
  for (int c = 0; c < o.candidates; ++c) {
    Eigen::MatrixXd a(nv, o.harmonics), b(nv, o.harmonics);
    for (int k = 0; k < nv; ++k) {
      draw_row(&a, k);
      draw_row(&b, k);
    }
    Evaluation e = designer.Evaluate(a, b);
    ++result.evaluated;
    if (e.failure != Failure::kNone) {
      ++failures[static_cast<int>(e.failure)];
      continue;
    }
    if (result.feasible++ == 0) result.random_condition = e.condition;
    if (e.condition < best.condition) {
      best = e;
      best_a = a;
      best_b = b;
    }
  }
  if (result.feasible == 0) {
    const char* why =
        failures[static_cast<int>(Failure::kContact)] > failures[static_cast<int>(Failure::kEffort)]
            ? "a sampled pose is in contact"
            : "the model's torque exceeds the effort limits";
    throw std::runtime_error("excite: none of " + std::to_string(o.candidates) +
                             " random trajectories is feasible (most often: " + why + ")");
  }
  // 2. coordinate descent: one joint's coefficients redrawn at a time
  for (int it = 0; it < o.refine_iterations; ++it) {
    const int k = static_cast<int>(rng() % static_cast<uint64_t>(nv));
    Eigen::MatrixXd a = best_a, b = best_b;
    draw_row(&a, k);
    draw_row(&b, k);
    Evaluation e = designer.Evaluate(a, b);
    ++result.evaluated;
    if (e.failure != Failure::kNone) continue;
    ++result.feasible;
    if (e.condition < best.condition) {
      best = e;
      best_a = a;
      best_b = b;
    }
  }
  result.trajectory = best.trajectory;
  result.condition = best.condition;
  result.position_peak = best.position_peak;
  result.velocity_peak = best.velocity_peak;
  result.effort_peak = best.effort_peak;
  return result;
}

}  // namespace armenv::sysid
