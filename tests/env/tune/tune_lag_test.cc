// The actuator-lag model of arm_plant.h on a single MuJoCo hinge with known inertia J and
// damping and no gravity, where the loop has closed forms. The lag τ filters everything the
// tested joint's controller commands, the inner damping D included (the YAML's d gain is D + Kp·Td
// and runs behind the same actuator); the joint's own (MJCF) damping b_j acts directly. With
// b = b_j + D the P-only loop's characteristic equation is
//   J τ s³ + (J + b_j τ) s² + b s + K = 0,
// marginal at ωu = √(b / (J τ)), Tu = 2π / ωu, Ku = b (J + b_j τ) / (J τ); with D = 0 this is the
// plant J s² + b s behind the lag, Ku = b (J + b τ) / (J τ). The open loop (a torque step du)
// ramps at du / b with its asymptote delayed by (J + b_j τ) / b. The lagged loop, run by hand in
// torque mode, reduces to env/sim's position mode as τ -> 0.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <complex>
#include <fstream>
#include <sstream>
#include <string>

#include "env/tune/arm_plant.h"
#include "env/tune/reaction_curve.h"
#include "env/tune/tuner.h"
#include "mjcf/controllers/ros_controllers.h"

namespace armenv::tune {
namespace {

constexpr double kInertia = 1.0;     // kg·m², J about the hinge axis
constexpr double kLag = 0.02;        // s
constexpr double kTimestep = 0.001;  // s
constexpr double kPi = 3.14159265358979323846;

// Ku and Tu of the sampled loop against the continuous closed form. The loop runs at the physics
// step (the lag held over each step, MuJoCo's semi-implicit Euler with implicit joint damping), so
// it is not the continuous loop: measured at dt = 1 ms (ωu dt = 0.022) Ku is 3.0 % (D = 0) and
// 2.6 % (D = 9.5) high and Tu 1.25 % short. The tolerances leave room around that.
constexpr double kUltimateGainRelTol = 0.04;
constexpr double kUltimatePeriodRelTol = 0.02;
// the shift is the sampling's, not noise: it is first order in dt (measured: a quarter of the step,
// a quarter of the shift); this bound says at most half
constexpr double kShrinkRatio = 0.5;
// against the exact sampled loop (the same recurrence, its spectral radius = 1 by bisection) the
// finder's only error is its own: bisection to 1e-3 then interpolation of the growth rate
// (measured 6e-8 and 1e-9 relative)
constexpr double kSampledRelTol = 1e-4;
// the open-loop asymptote from sampled central differences, one physics step early (semi-implicit
// Euler moves the joint in the step the torque is applied); measured 0.95-0.97 ms at dt = 1 ms
constexpr double kCurveRelTol = 5e-3;
constexpr double kOneStep = 1.2 * kTimestep;  // s
// τ -> 0: the hand-run torque-mode loop is env/sim's position mode up to round-off
constexpr double kSameLoop = 1e-9;  // rad

struct Hinge {
  double joint_damping;  // N·m·s/rad, b_j in the MJCF
  double inner_damping;  // N·m·s/rad, D in the controller
  double b() const { return joint_damping + inner_damping; }
};
constexpr Hinge kDampedHinge{10, 0};          // the plant J s² + b s behind the lag
constexpr Hinge kInnerDampedHinge{0.5, 9.5};  // b = 10 as well, mostly from the controller

std::string HingeXml(const Hinge& h, double timestep) {
  std::ostringstream s;
  s << R"(<mujoco model="one_hinge">
  <option timestep=")"
    << timestep << R"(" integrator="Euler" gravity="0 0 0"/>
  <worldbody>
    <body name="link">
      <joint name="hinge" type="hinge" axis="0 0 1" damping=")"
    << h.joint_damping << R"("/>
      <inertial pos="0 0 0" mass="1" diaginertia=")"
    << kInertia << " " << kInertia << " " << kInertia << R"("/>
      <site name="tool" pos="0.1 0 0"/>
    </body>
  </worldbody>
  <actuator>
    <motor name="hinge" joint="hinge"/>
  </actuator>
</mujoco>
)";
  return s.str();
}

ControllersConfig HingeControllers(const Hinge& h) {
  ControllersConfig c;
  c.source = "test";
  c.joint_state_controllers.push_back({"joint_state_controller", 50, 0});
  JointPositionControllerConfig pc;
  pc.name = "joint1_position_controller";
  pc.joint = "hinge";
  pc.pid.p = 100;
  pc.pid.d = h.inner_damping;
  pc.pid.has_i_clamp = true;
  pc.pid.antiwindup = true;
  c.position_controllers.push_back(pc);
  return c;
}

ArmPlant MakeHinge(const Hinge& h, double lag, double timestep = kTimestep) {
  sim::EnvConfig config;
  config.timestep = timestep;
  ArmPlantOptions o;
  o.actuator_lag = lag;
  o.inner_damping = h.inner_damping;
  o.settle_time = 0;
  return ArmPlant(HingeXml(h, timestep), "one_hinge", HingeControllers(h), config, "hinge", o);
}

TuneOptions UltimateOptionsFor(const Hinge& h, double lag) {
  TuneOptions o;
  o.method = TuneMethod::kZnUltimate;
  o.inner_damping = h.inner_damping;
  o.actuator_lag = lag;
  o.ultimate.kp_start = 50;
  o.ultimate.kp_max = 1e6;
  o.ultimate.duration = 4;
  o.ultimate.max_duration = 16;
  return o;
}

UltimateResult FindOnHinge(const Hinge& h, double timestep) {
  ArmPlant plant = MakeHinge(h, kLag, timestep);
  return TuneJoint(plant, {50, 0, 0, 0, true}, UltimateOptionsFor(h, kLag)).ultimate;
}

struct Ultimate {
  double ku, tu;
};

// the continuous closed form
Ultimate ClosedForm(const Hinge& h) {
  const double j = kInertia, b = h.b(), tau = kLag;
  return {b * (j + h.joint_damping * tau) / (j * tau), 2 * kPi / std::sqrt(b / (j * tau))};
}

// the sampled loop exactly: state (q, v, y) with the P-only controller u = -K q - D v (the error's
// backward difference is -v in semi-implicit Euler), the lag y' = y + α (u - y), and MuJoCo's
// Euler step with implicit joint damping (J + dt b_j) v' = J v + dt y', q' = q + dt v'
Ultimate SampledLoop(const Hinge& h, double dt) {
  const double a = -std::expm1(-dt / kLag), j = kInertia, bj = h.joint_damping;
  auto dominant = [&](double k) {
    Eigen::Matrix3d m;
    const Eigen::RowVector3d y(-a * k, -a * h.inner_damping, 1 - a);
    const Eigen::RowVector3d v = (Eigen::RowVector3d(0, j, 0) + dt * y) / (j + dt * bj);
    m.row(0) = Eigen::RowVector3d(1, 0, 0) + dt * v;
    m.row(1) = v;
    m.row(2) = y;
    const Eigen::Vector3cd ev = m.eigenvalues();
    int best = 0;
    for (int i = 1; i < 3; ++i) {
      if (std::abs(ev[i]) > std::abs(ev[best])) best = i;
    }
    return ev[best];
  };
  double lo = 1, hi = 1e5;
  for (int it = 0; it < 200; ++it) {
    const double mid = 0.5 * (lo + hi);
    (std::abs(dominant(mid)) < 1 ? lo : hi) = mid;
  }
  return {lo, 2 * kPi * dt / std::abs(std::arg(dominant(lo)))};
}

void ExpectUltimate(const Hinge& h) {
  const Ultimate exact = ClosedForm(h);
  const Ultimate sampled = SampledLoop(h, kTimestep);
  const UltimateResult u = FindOnHinge(h, kTimestep);
  EXPECT_NEAR(u.ku, exact.ku, kUltimateGainRelTol * exact.ku);
  EXPECT_NEAR(u.tu, exact.tu, kUltimatePeriodRelTol * exact.tu);
  EXPECT_NEAR(u.ku, sampled.ku, kSampledRelTol * sampled.ku);
  EXPECT_NEAR(u.tu, sampled.tu, kSampledRelTol * sampled.tu);
  EXPECT_GT(u.period_in_samples, 200);
  std::printf(
      "b_j %g D %g: Ku %.7g (closed form %.7g, %+.3f %%; sampled %.7g, %+.1e), Tu %.6g (%.6g, "
      "%+.3f %%)\n",
      h.joint_damping, h.inner_damping, u.ku, exact.ku, 100 * (u.ku / exact.ku - 1), sampled.ku,
      u.ku / sampled.ku - 1, u.tu, exact.tu, 100 * (u.tu / exact.tu - 1));
}

TEST(TuneLag, UltimateGainOfALaggedHingeIsTheClosedForm) { ExpectUltimate(kDampedHinge); }

TEST(TuneLag, UltimateGainWithLaggedInnerDampingIsTheClosedForm) {
  ExpectUltimate(kInnerDampedHinge);
}

TEST(TuneLag, TheDiscretisationShiftShrinksWithTheStep) {
  const Ultimate exact = ClosedForm(kDampedHinge);
  const UltimateResult coarse = FindOnHinge(kDampedHinge, kTimestep);
  const UltimateResult fine = FindOnHinge(kDampedHinge, kTimestep / 4);
  std::printf("dt %g: Ku %+.3f %%, Tu %+.3f %%\n", kTimestep / 4, 100 * (fine.ku / exact.ku - 1),
              100 * (fine.tu / exact.tu - 1));
  EXPECT_LT(std::abs(fine.ku / exact.ku - 1), kShrinkRatio * std::abs(coarse.ku / exact.ku - 1));
  EXPECT_LT(std::abs(fine.tu / exact.tu - 1), kShrinkRatio * std::abs(coarse.tu / exact.tu - 1));
}

TEST(TuneLag, WithoutLagTheHingeHasNoUltimateGain) {
  for (const Hinge& h : {kDampedHinge, kInnerDampedHinge}) {
    ArmPlant plant = MakeHinge(h, 0);
    TuneOptions o = UltimateOptionsFor(h, 0);
    o.ultimate.duration = 2;
    o.ultimate.max_duration = 4;
    EXPECT_THROW((void)TuneJoint(plant, {50, 0, 0, 0, true}, o), TuneError);
  }
}

TEST(TuneLag, OpenLoopAsymptoteIsDelayedByTheLag) {
  const double du = 1;
  for (const Hinge& h : {kDampedHinge, kInnerDampedHinge}) {
    for (double lag : {0.0, kLag}) {
      ArmPlant plant = MakeHinge(h, lag);
      const ReactionCurve c = FitReactionCurve(plant.OpenLoopStep(du, 3), du);
      const double delay = (kInertia + h.joint_damping * lag) / h.b();
      EXPECT_EQ(c.kind, ProcessKind::kIntegrating) << lag;
      EXPECT_NEAR(c.normalized_slope, 1 / h.b(), kCurveRelTol / h.b()) << lag;
      EXPECT_LE(c.delay, delay) << lag;
      EXPECT_GT(c.delay, delay - kOneStep) << lag;
    }
  }
}

TEST(TuneLag, VanishingLagIsTheEnvsPositionMode) {
  // the test arm under gravity, every joint: the hand-run loop (torque mode, τ = 1e-12 s) against
  // env/sim's position mode on the same closed-loop step
  const std::string path = std::string(ARMENV_SOURCE_DIR) + "/tests/testdata/env_arm5.xml";
  std::ifstream in(path, std::ios::binary);
  std::ostringstream xml;
  xml << in.rdbuf();
  const ControllersConfig start = StartingControllers(path, "");
  ArmPlantOptions o;
  o.operating_point = {0.3, 0.4, -0.5, 0.6, 0.1};
  o.settle_time = 0.2;
  for (const auto& c : start.position_controllers) {
    ArmPlant plain(xml.str(), path, start, {}, c.joint, o);
    ArmPlantOptions lagged_options = o;
    lagged_options.actuator_lag = 1e-12;
    ArmPlant lagged(xml.str(), path, start, {}, c.joint, lagged_options);
    const LoopGains g = ToLoopGains(c.pid);
    const Response a = plain.ClosedLoopStep(g, 0.2, 1);
    const Response b = lagged.ClosedLoopStep(g, 0.2, 1);
    ASSERT_EQ(a.output.size(), b.output.size());
    for (size_t k = 0; k < a.output.size(); ++k) {
      ASSERT_NEAR(a.output[k], b.output[k], kSameLoop) << c.joint << " at " << a.time[k];
    }
  }
}

TEST(TuneLag, BadLagIsRejected) {
  EXPECT_THROW((void)MakeHinge(kDampedHinge, -0.01), std::invalid_argument);
  EXPECT_THROW((void)MakeHinge(kDampedHinge, std::nan("")), std::invalid_argument);
}

}  // namespace
}  // namespace armenv::tune
