// The actuator model in the env's substep loop (controller.h): a first-order lag, a delay of k
// control steps and a torque-speed limit, each against its closed form on a single joint
// (J ω̇ = effort, no gravity, no damping), and the env config's `actuators:` section.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "env/sim/env.h"

namespace armenv::sim {
namespace {

// the joint's inertia about its axis, kg·m²
constexpr double kJ = 0.5;
// relative tolerance of a lag or speed value against its exact recurrence (rounding only)
constexpr double kRoundingTol = 1e-12;

// one hinge, inertia kJ, effort limit ±10 N·m, PID gains as MJCF numerics
std::string OneJoint() {
  return R"(<mujoco>
  <option timestep="0.001" gravity="0 0 0" integrator="Euler"/>
  <custom><numeric name="armenv_pid_j" data="20 0 2 0 0 1"/></custom>
  <worldbody>
    <body name="link">
      <joint name="j" type="hinge" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="1" diaginertia="1 1 0.5"/>
      <site name="tool" pos="0.1 0 0"/>
    </body>
  </worldbody>
  <actuator><motor name="j" joint="j" ctrlrange="-10 10" ctrllimited="true"/></actuator>
</mujoco>)";
}

std::shared_ptr<const ArmModel> Joint(const EnvConfig& c = {}) {
  return ArmModel::FromStrings(OneJoint(), "", c);
}

TEST(SimActuator, LagFollowsItsClosedFormOnATorqueStep) {
  EnvConfig c;
  c.actuators.lag.given = true;
  c.actuators.lag.all = 0.02;  // τ, s
  auto arm = Joint(c);
  Env env(arm);
  env.Reset(0);
  // a zero command starts the filter at rest, then a step of u
  constexpr double kU = 4.0;
  env.Step(ActionMode::kTorque, {0.0});
  EXPECT_EQ(env.effort()[0], 0.0);
  const int substeps = arm->substeps();
  double omega_sum = 0;  // the recurrence's velocity: dt/J Σ effort
  for (int step = 1; step <= 10; ++step) {
    env.Step(ActionMode::kTorque, {kU});
    const double t = step * substeps * c.timestep;
    const double closed = kU * (1 - std::exp(-t / 0.02));
    EXPECT_NEAR(env.effort()[0], closed, kRoundingTol * kU) << "step " << step;
    for (int s = 1; s <= substeps; ++s) {
      omega_sum +=
          c.timestep / kJ * kU * (1 - std::exp(-((step - 1) * substeps + s) * c.timestep / 0.02));
    }
    EXPECT_NEAR(env.data()->qvel[0], omega_sum, 1e-9) << "step " << step;
    // the continuous closed form u/J (t - τ(1 - e^(-t/τ))), within the Euler sum's O(u dt / J)
    const double continuous = kU / kJ * (t - 0.02 * (1 - std::exp(-t / 0.02)));
    EXPECT_NEAR(env.data()->qvel[0], continuous, kU * c.timestep / kJ) << "step " << step;
  }
}

TEST(SimActuator, DelayShiftsTheCommandsByKControlSteps) {
  constexpr int kDelay = 3;
  EnvConfig c;
  c.actuators.action_delay = kDelay;
  Env delayed(Joint(c));
  Env plain(Joint());
  // torque mode: the first k steps apply zero torque, then the commands k steps late
  delayed.Reset(4);
  plain.Reset(4);
  std::vector<double> given;
  for (int n = 0; n < 20; ++n) given.push_back(5 * std::sin(0.7 * n));
  for (int n = 0; n < 20; ++n) {
    delayed.Step(ActionMode::kTorque, {given[n]});
    plain.Step(ActionMode::kTorque, {n < kDelay ? 0.0 : given[n - kDelay]});
    ASSERT_EQ(delayed.data()->qpos[0], plain.data()->qpos[0]) << "step " << n;
    ASSERT_EQ(delayed.data()->qvel[0], plain.data()->qvel[0]) << "step " << n;
  }
  // position mode: the first k steps hold the episode's start, a reset empties the line
  delayed.Reset(5);
  plain.Reset(5);
  const double q0 = plain.data()->qpos[0];
  for (int n = 0; n < 20; ++n) {
    const double target = 0.3 * std::cos(0.4 * n);
    const double late = n < kDelay ? q0 : 0.3 * std::cos(0.4 * (n - kDelay));
    delayed.Step(ActionMode::kPosition, {target});
    plain.Step(ActionMode::kPosition, {late});
    ASSERT_EQ(delayed.data()->qpos[0], plain.data()->qpos[0]) << "step " << n;
    ASSERT_EQ(delayed.Observe(), plain.Observe()) << "step " << n;
  }
}

TEST(SimActuator, TorqueSpeedLimitFollowsTheMotorLine) {
  constexpr double kW0 = 2.0;    // no-load speed, rad/s
  constexpr double kStall = 10;  // the effort limit
  EnvConfig c;
  c.control_period = c.timestep;  // every substep observed
  c.max_episode_steps = 5000;
  c.actuators.no_load_speed.given = true;
  c.actuators.no_load_speed.all = kW0;
  Env env(Joint(c));
  env.Reset(0);
  // full torque forward: J ω̇ = stall (1 - ω/ω0), Euler: ω_n = ω0 (1 - r^n)
  const double r = 1 - c.timestep * kStall / (kJ * kW0);
  for (int n = 1; n <= 2000; ++n) {
    env.Step(ActionMode::kTorque, {kStall});
    const double exact = kW0 * (1 - std::pow(r, n));
    ASSERT_NEAR(env.data()->qvel[0], exact, 1e-9) << "step " << n;
    // the effort of step n was the limit at ω_(n-1)
    const double w_before = kW0 * (1 - std::pow(r, n - 1));
    ASSERT_NEAR(env.effort()[0], kStall * (1 - w_before / kW0), kRoundingTol * kStall * 1e3);
    // the continuous closed form, within the Euler step's O(dt) relative error
    const double t = n * c.timestep;
    const double continuous = kW0 * (1 - std::exp(-t * kStall / (kJ * kW0)));
    ASSERT_NEAR(env.data()->qvel[0], continuous, kW0 * 0.01) << "step " << n;
  }
  EXPECT_LT(env.data()->qvel[0], kW0);
  EXPECT_GT(env.data()->qvel[0], 0.99 * kW0);
  // braking keeps the whole limit
  env.Step(ActionMode::kTorque, {-kStall});
  EXPECT_EQ(env.effort()[0], -kStall);
}

TEST(SimActuator, ConfigSectionRoundTripsAndNamesBadJoints) {
  const EnvConfig c = ParseEnvConfigYaml(
      "actuators:\n  lag: {all: 0.01, j: 0.03}\n  no_load_speed: 4\n  action_delay: 2\n");
  EXPECT_EQ(c.actuators.lag.For("j"), 0.03);
  EXPECT_EQ(c.actuators.lag.For("other"), 0.01);
  EXPECT_EQ(c.actuators.action_delay, 2);
  const EnvConfig back = ParseEnvConfigYaml(WriteEnvConfigYaml(c));
  EXPECT_EQ(WriteEnvConfigYaml(back), WriteEnvConfigYaml(c));
  auto arm = Joint(c);
  EXPECT_EQ(arm->controller().actuator_lag, std::vector<double>{0.03});
  EXPECT_EQ(arm->controller().no_load_speed, std::vector<double>{4});
  EXPECT_EQ(arm->controller().action_delay, 2);
  // without the section the config text is today's
  EXPECT_EQ(WriteEnvConfigYaml(EnvConfig()).find("actuators"), std::string::npos);
  try {
    (void)Joint(ParseEnvConfigYaml("actuators: {lag: {nope: 0.1}}\n"));
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'nope'"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)Joint(ParseEnvConfigYaml("actuators: {action_delay: -1}\n")),
               std::invalid_argument);
  EXPECT_THROW((void)Joint(ParseEnvConfigYaml("actuators: {lag: -0.1}\n")), std::invalid_argument);
  try {
    (void)ParseEnvConfigYaml("actuators:\n  lagg: 1\n", "a.yaml");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("a.yaml:2"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace armenv::sim
