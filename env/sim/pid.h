// The joint PID of ROS 1 (control_toolbox::Pid inside effort_controllers/JointPositionController),
// as free functions over (gains, state): the gains are constant model data, the state is per env.
//
// control_toolbox rules reproduced here (docs/env.md "Gains", "Time and PID"):
//   - error = target - position; the target is first clamped to the joint limits; a limited
//     hinge uses angles::shortest_angular_distance_with_large_limits, a continuous (unlimited)
//     hinge the shortest angle, a slide joint the plain difference;
//   - p_term = p * error;
//   - d_term = d * (error - previous error) / dt, or d * velocity error when one is given;
//   - i_error += dt * error; with antiwindup, i_error is clamped to [i_min/|i|, i_max/|i|];
//     i_term = i * i_error; without antiwindup i_term is clamped to [i_min, i_max] (so a missing
//     i_clamp, which means [0, 0], makes the integral term 0 while i_error keeps growing);
//   - dt == 0 or a non-finite error => command 0 and the state is left as it was;
//   - dt < 0 => std::invalid_argument; non-finite gains are rejected by CheckPidGains.
// The env then clamps the command to the joint's effort limit.
#pragma once

#include <string>

#include "mjcf/controllers/ros_controllers.h"

namespace armenv::sim {

using armenv::PidGains;

// per-joint controller state (control_toolbox's p_error_last_, i_error_, ...)
struct PidState {
  double p_error_last = 0;  // error at the previous update (for the derivative)
  double p_error = 0;       // error at the last update
  double d_error = 0;       // error derivative used at the last update
  double i_error = 0;       // integral of the error, error·s
  double command = 0;       // last command (before the effort clamp)
};

// (gains, what) => nothing; throws std::invalid_argument naming `what` when a gain or clamp is
// not finite, or i_clamp_min > 0, or i_clamp_max < 0.
void CheckPidGains(const PidGains& gains, const std::string& what);

// (gains, state, error, dt) => command; the derivative is the finite difference of the error
// (control_toolbox::Pid::computeCommand(error, dt)). Throws std::invalid_argument for dt < 0.
double PidUpdate(const PidGains& gains, double error, double dt, PidState* state);

// (gains, state, error, error_dot, dt) => command, with a given error derivative (e.g. the
// velocity error target_velocity - velocity): control_toolbox::Pid::computeCommand(error,
// error_dot, dt). Throws std::invalid_argument for dt < 0.
double PidUpdateWithDerivative(const PidGains& gains, double error, double error_dot, double dt,
                               PidState* state);

// (angle) => the same angle in [-pi, pi) (angles::normalize_angle)
double NormalizeAngle(double angle);

// (from, to) => to - from wrapped into [-pi, pi) (angles::shortest_angular_distance)
double ShortestAngularDistance(double from, double to);

// (from, to, lower, upper) => the signed rotation from `from` to `to` (mod 2 pi) that stays within
// [lower, upper] (angles::shortest_angular_distance_with_large_limits); returns false when no
// such rotation exists or `from` is outside the limits (the shortest distance is written then).
bool ShortestAngularDistanceWithLargeLimits(double from, double to, double lower, double upper,
                                            double* distance);

}  // namespace armenv::sim
