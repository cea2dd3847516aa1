#include "env/sim/pid.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace armenv::sim {

namespace {

constexpr double kTwoPi = 2.0 * M_PI;

// (angle) => angle in [0, 2 pi) (angles::normalize_angle_positive)
double NormalizeAnglePositive(double angle) {
  // fast path with the same result bit for bit: fmod(a, 2pi) == a for |a| < 2pi, and for
  // x = a + 2pi in [2pi, 4pi) fmod(x, 2pi) == x - 2pi, which is exact (Sterbenz)
  if (std::abs(angle) < kTwoPi) {
    const double x = angle + kTwoPi;
    if (x < kTwoPi) return x;
    if (x < 2 * kTwoPi) return x - kTwoPi;
  }
  return std::fmod(std::fmod(angle, kTwoPi) + kTwoPi, kTwoPi);
}

// (angle) => the rotation of opposite sense reaching the same point (angles::two_pi_complement)
double TwoPiComplement(double angle) {
  if (angle > kTwoPi || angle < -kTwoPi) angle = std::fmod(angle, kTwoPi);
  if (angle < 0) return kTwoPi + angle;
  if (angle > 0) return -kTwoPi + angle;
  return kTwoPi;
}

}  // namespace

void CheckPidGains(const PidGains& g, const std::string& what) {
  const double values[] = {g.p, g.i, g.d, g.i_clamp_min, g.i_clamp_max};
  for (double v : values) {
    if (!std::isfinite(v)) throw std::invalid_argument(what + ": PID gains must be finite");
  }
  if (g.i_clamp_min > 0 || g.i_clamp_max < 0) {
    throw std::invalid_argument(what + ": need i_clamp_min <= 0 <= i_clamp_max");
  }
}

double PidUpdate(const PidGains& gains, double error, double dt, PidState* state) {
  if (dt < 0) throw std::invalid_argument("PID update with negative dt");
  // control_toolbox: no update at dt == 0 or for a non-finite error
  if (dt == 0 || !std::isfinite(error)) return 0;
  // the derivative is the finite difference of the error
  const double error_dot = (error - state->p_error_last) / dt;
  state->p_error_last = error;
  return PidUpdateWithDerivative(gains, error, error_dot, dt, state);
}

double PidUpdateWithDerivative(const PidGains& gains, double error, double error_dot, double dt,
                               PidState* state) {
  if (dt < 0) throw std::invalid_argument("PID update with negative dt");
  state->p_error = error;
  state->d_error = error_dot;
  if (dt == 0 || !std::isfinite(error) || !std::isfinite(error_dot)) return 0;

  // proportional term
  const double p_term = gains.p * error;

  // integral of the error, clamped in error·s units under antiwindup (when i != 0: with i == 0
  // control_toolbox divides by zero, which leaves i_error unclamped and the term 0 anyway)
  state->i_error += dt * error;
  if (gains.antiwindup && gains.i != 0) {
    state->i_error = std::clamp(state->i_error, gains.i_clamp_min / std::abs(gains.i),
                                gains.i_clamp_max / std::abs(gains.i));
  }
  double i_term = gains.i * state->i_error;
  // without antiwindup the term itself is clamped
  if (!gains.antiwindup) i_term = std::clamp(i_term, gains.i_clamp_min, gains.i_clamp_max);

  // derivative term and the command
  const double d_term = gains.d * error_dot;
  state->command = p_term + i_term + d_term;
  return state->command;
}

double NormalizeAngle(double angle) {
  double a = NormalizeAnglePositive(angle);
  if (a > M_PI) a -= kTwoPi;
  return a;
}

double ShortestAngularDistance(double from, double to) { return NormalizeAngle(to - from); }

bool ShortestAngularDistanceWithLargeLimits(double from, double to, double lower, double upper,
                                            double* distance) {
  // the two candidate rotations, shorter first
  double delta = ShortestAngularDistance(from, to);
  double delta_2pi = TwoPiComplement(delta);
  if (std::abs(delta) > std::abs(delta_2pi)) std::swap(delta, delta_2pi);
  // inverted limits are not handled by this rule
  if (lower > upper) {
    *distance = delta;
    return false;
  }
  // take the shorter rotation when it ends inside the limits, else the other one
  const bool from_inside = lower <= from && from <= upper;
  for (double candidate : {delta, delta_2pi}) {
    const double end = from + candidate;
    if (lower <= end && end <= upper) {
      *distance = candidate;
      return from_inside;
    }
  }
  *distance = delta;
  return false;
}

}  // namespace armenv::sim
