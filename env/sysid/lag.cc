// The actuator lag and delay fit (see lag.h).
#include "env/sysid/lag.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "env/sysid/fit.h"

namespace armenv::sysid {
namespace {

// points of the log-spaced grid of time constants, and golden-section iterations after it
constexpr int kGridPoints = 60;
constexpr int kGoldenIterations = 40;

// (the joint's commands c (T), recorded efforts y (T), factor b in (0, 1], sensitivity out or
// null) => the squared output error of y_t = c_t + (1 - b) (y_{t-1} - c_t) run from y_0;
// sensitivity (T) d y_t / d b when given
double OutputError(const Eigen::VectorXd& c, const Eigen::VectorXd& y, double b,
                   Eigen::VectorXd* sensitivity) {
  const Eigen::Index n = y.size();
  double model = y[0], sse = 0, s = 0;
  if (sensitivity) sensitivity->setZero(n);
  for (Eigen::Index t = 1; t < n; ++t) {
    const double drive = c[t] - model;
    if (sensitivity) {
      s = (1 - b) * s + drive;
      (*sensitivity)[t] = s;
    }
    model += b * drive;
    const double e = y[t] - model;
    sse += e * e;
  }
  return sse;
}

// (time constant s, control period s) => the lag's factor per control step
double Factor(double tau, double period) { return tau > 0 ? -std::expm1(-period / tau) : 1.0; }

struct TauFit {
  double tau = 0, sse = 0;
};

// (c, y, period) => the time constant of least output error: tau = 0 and a log grid, then a
// golden-section search between the best grid point's neighbours
TauFit FitTau(const Eigen::VectorXd& c, const Eigen::VectorXd& y, double period) {
  const double lo = std::log(kMinLagSteps * period), hi = std::log(kMaxLagTau);
  auto cost = [&](double log_tau) {
    return OutputError(c, y, Factor(std::exp(log_tau), period), nullptr);
  };
  TauFit best{0, OutputError(c, y, 1.0, nullptr)};
  int best_i = -1;
  for (int i = 0; i < kGridPoints; ++i) {
    const double x = lo + (hi - lo) * i / (kGridPoints - 1);
    const double e = cost(x);
    if (e < best.sse) {
      best = {std::exp(x), e};
      best_i = i;
    }
  }
  if (best_i < 0) return best;
  const double step = (hi - lo) / (kGridPoints - 1);
  double a = lo + step * std::max(best_i - 1, 0),
         b = lo + step * std::min(best_i + 1, kGridPoints - 1);
  const double g = 0.5 * (std::sqrt(5.0) - 1);
  double x1 = b - g * (b - a), x2 = a + g * (b - a), f1 = cost(x1), f2 = cost(x2);
  for (int it = 0; it < kGoldenIterations; ++it) {
    if (f1 < f2) {
      b = x2, x2 = x1, f2 = f1, x1 = b - g * (b - a), f1 = cost(x1);
    } else {
      a = x1, x1 = x2, f1 = f2, x2 = a + g * (b - a), f2 = cost(x2);
    }
  }
  const double x = f1 < f2 ? x1 : x2, f = std::min(f1, f2);
  if (f < best.sse) best = {std::exp(x), f};
  return best;
}

}  // namespace

LagFit FitActuatorLag(const Eigen::MatrixXd& commands, const Eigen::MatrixXd& efforts,
                      double control_period, const Eigen::VectorXd& low,
                      const Eigen::VectorXd& high, const LagOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const Eigen::Index steps = efforts.rows(), nu = efforts.cols();
  if (commands.rows() != steps || commands.cols() != nu || low.size() != nu || high.size() != nu) {
    throw std::invalid_argument("actuator lag: commands, efforts and effort limits differ in size");
  }
  if (!(control_period > 0) || !std::isfinite(control_period)) {
    throw std::invalid_argument("actuator lag: the control period must be > 0");
  }
  if (options.max_delay < 0) throw std::invalid_argument("actuator lag: max_delay must be >= 0");
  if (steps < 10 || steps <= 2 * options.max_delay) {
    throw std::invalid_argument("actuator lag: " + std::to_string(steps) +
                                " steps are too few (at least 10 and twice the delays searched, " +
                                std::to_string(options.max_delay) + ")");
  }
  for (Eigen::Index t = 0; t < steps; ++t) {
    for (Eigen::Index k = 0; k < nu; ++k) {
      if (!std::isfinite(commands(t, k)) || !std::isfinite(efforts(t, k))) {
        throw std::invalid_argument("actuator lag: step " + std::to_string(t) + ": the " +
                                    (std::isfinite(commands(t, k)) ? "effort" : "command") +
                                    " of joint " + std::to_string(k) + " is not finite");
      }
    }
  }
  LagFit fit;
  fit.steps = static_cast<int>(steps);
  fit.joints.assign(nu, JointLag{});
  const int delays = options.max_delay + 1;
  std::vector<std::vector<TauFit>> per(delays, std::vector<TauFit>(nu));
  Eigen::VectorXd scale(nu);  // 1 / the sum of squares of each joint's efforts about its mean
  for (Eigen::Index k = 0; k < nu; ++k) {
    const Eigen::VectorXd y = efforts.col(k);
    const double ss = (y.array() - y.mean()).square().sum();
    scale[k] = ss > 0 ? 1 / ss : 0;
  }
  auto delayed = [&](Eigen::Index k, int d) {
    Eigen::VectorXd c = Eigen::VectorXd::Zero(steps);
    for (Eigen::Index t = d; t < steps; ++t) {
      c[t] = std::clamp(commands(t - d, k), low[k], high[k]);
    }
    return c;
  };
  fit.cost.assign(delays, 0);
  for (int d = 0; d < delays; ++d) {
    for (Eigen::Index k = 0; k < nu; ++k) {
      per[d][k] = FitTau(delayed(k, d), efforts.col(k), control_period);
      fit.cost[d] += scale[k] * per[d][k].sse;
    }
  }
  fit.delay =
      static_cast<int>(std::min_element(fit.cost.begin(), fit.cost.end()) - fit.cost.begin());
  for (Eigen::Index k = 0; k < nu; ++k) {
    JointLag& j = fit.joints[k];
    int best = 0;
    for (int d = 1; d < delays; ++d) {
      if (per[d][k].sse < per[best][k].sse) best = d;
    }
    j.best_delay = best;
    const Eigen::VectorXd c = delayed(k, fit.delay), y = efforts.col(k);
    const TauFit& f = per[fit.delay][k];
    j.tau = f.tau;
    j.residual_rms = std::sqrt(f.sse / (steps - 1));
    j.no_lag_rms = std::sqrt(OutputError(c, y, 1.0, nullptr) / (steps - 1));
    // the standard error: Gauss-Newton information in the factor b, then the delta method
    const double b = Factor(j.tau, control_period);
    Eigen::VectorXd s;
    (void)OutputError(c, y, b, &s);
    const double information = s.squaredNorm();
    const double sigma2 = f.sse / std::max<Eigen::Index>(steps - 2, 1);
    if (j.tau > 0 && information > 0) {
      const double b_se = std::sqrt(sigma2 / information);
      // tau = -h / ln(1 - b): d tau / d b = tau^2 e^(h / tau) / h
      j.tau_se = b_se * j.tau * j.tau * std::exp(control_period / j.tau) / control_period;
    } else {
      j.tau_se = j.tau > 0 ? std::numeric_limits<double>::infinity() : 0;
    }
    j.identified = j.tau > 0 && information > 0 && j.tau_se < kIdentifiedRelativeSe * j.tau;
  }
  fit.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return fit;
}

std::string LagDataFromEpisode(const sim::RecordedEpisode& episode, int nv,
                               const Eigen::VectorXd& low, const Eigen::VectorXd& high,
                               Eigen::MatrixXd* commands, Eigen::MatrixXd* efforts) {
  if (episode.actions.empty() || episode.nu == 0) {
    return "the data carry no commands (a joint-state stream alone: log the STEP requests "
           "with it)";
  }
  const bool normalized = episode.action_mode == "normalized_torque";
  if (episode.action_mode != "torque" && !normalized) {
    return "the commands are " + episode.action_mode +
           " actions; the lag fit needs the torque commands the drives received (record in "
           "torque or normalized_torque mode)";
  }
  if (episode.nu != nv) {
    return "the commands have " + std::to_string(episode.nu) + " values a step, the spec " +
           std::to_string(nv) + " joints";
  }
  int effort_at = -1, off = 0;
  for (const auto& [name, size] : episode.fields) {
    if (name == "effort" && size == nv) effort_at = off;
    off += size;
  }
  if (effort_at < 0) return "the data have no effort field of " + std::to_string(nv) + " joints";
  const size_t obs = static_cast<size_t>(episode.obs_size);
  const Eigen::Index steps = static_cast<Eigen::Index>(episode.actions.size() / nv);
  if (obs == 0 || episode.observations.size() != (steps + 1) * obs) {
    return "the data have " +
           std::to_string(episode.observations.size() / std::max<size_t>(obs, 1)) +
           " observations for " + std::to_string(steps) + " commands (one more is needed)";
  }
  commands->resize(steps, nv);
  efforts->resize(steps, nv);
  for (Eigen::Index t = 0; t < steps; ++t) {
    for (int k = 0; k < nv; ++k) {
      const double a = episode.actions[t * nv + k];
      (*commands)(t, k) = normalized ? low[k] + 0.5 * (a + 1) * (high[k] - low[k]) : a;
      (*efforts)(t, k) = episode.observations[(t + 1) * obs + effort_at + k];
    }
  }
  return "";
}

}  // namespace armenv::sysid
