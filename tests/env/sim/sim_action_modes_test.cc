// The action stage chain (env/sim/action_modes.h): the joint modes' results pinned bit for bit
// across the move onto the mode registry, the Cartesian modes' properties (a tool move settles,
// limits hold, everything stays finite near singular poses), and bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "base/vocab/fnv1a.h"
#include "env/sim/arm_model.h"
#include "env/sim/env.h"
#include "tests/env/sim/sim_test_util.h"

namespace armenv::sim {
namespace {

using testing::SourcePath;

const std::string kPaperArm = SourcePath("mjcf/models/paper_arm5.xml");

// (env, digest) => the digest continued over the observation and the applied effort
uint64_t Digest(const Env& env, uint64_t h) {
  const std::vector<double> obs = env.Observe();
  h = Fnv1a64(reinterpret_cast<const uint8_t*>(obs.data()),
              static_cast<int64_t>(obs.size() * sizeof(double)), h);
  return Fnv1a64(reinterpret_cast<const uint8_t*>(env.effort()),
                 static_cast<int64_t>(env.model().nu() * sizeof(double)), h);
}

// (model, mode, seed) => the digest of 3 episodes of 40 seeded random actions in the mode's
// bounds (a delay and a lag so every stage runs)
uint64_t Trajectory(const std::shared_ptr<const ArmModel>& model, ActionMode mode, uint64_t seed) {
  Env env(model);
  std::mt19937_64 rng(seed);
  const ActionSpec& spec = model->action_spec(mode);
  uint64_t h = kFnv1aOffset;
  env.Reset(seed);
  for (int step = 0; step < 120; ++step) {
    std::vector<double> a(spec.size);
    for (int k = 0; k < spec.size; ++k) {
      const double lo = std::isfinite(spec.low[k]) ? spec.low[k] : -50.0;
      const double hi = std::isfinite(spec.high[k]) ? spec.high[k] : 50.0;
      a[k] = lo + (hi - lo) * std::uniform_real_distribution<double>(-0.1, 1.1)(rng);
    }
    const StepResult r = env.Step(mode, a);
    h = Digest(env, h);
    h ^= static_cast<uint64_t>(r.reward * 1e6) + (r.action_clipped ? 7 : 0);
    if (step % 40 == 39) env.ResetUnseeded();
  }
  return h;
}

EnvConfig PinnedConfig() {
  EnvConfig c;
  c.task.name = "reach";
  c.actuators.action_delay = 2;
  c.gravity_compensation = true;
  return c;
}

// The four joint modes give the trajectories they gave before the stage chain (the digests
// were recorded on commit 20136b4, before env.cc lost its per-mode branches).
TEST(SimActionModes, JointModesAreBitIdenticalToBeforeTheStageChain) {
  const auto model = ArmModel::Load(kPaperArm, "", PinnedConfig());
  const struct {
    ActionMode mode;
    uint64_t digest;
  } kPinned[] = {
      {ActionMode::kTorque, 0xd00b855696e91a06ull},
      {ActionMode::kPosition, 0xe10fd18f76141497ull},
      {ActionMode::kNormalizedTorque, 0xbf00227b379b0229ull},
      {ActionMode::kNormalizedPosition, 0x421e89127fcfec7eull},
  };
  for (const auto& p : kPinned) {
    const uint64_t got = Trajectory(model, p.mode, 17);
    EXPECT_EQ(got, p.digest) << ActionModeName(p.mode);
  }
}

// ---------------------------------------------------------------------------------------------
// the Cartesian modes

// the paper arm as the reach learner runs it: the tuned PID gains, gravity compensation
std::shared_ptr<const ArmModel> PaperArm(EnvConfig c = EnvConfig()) {
  c.task.name = "reach";
  c.gravity_compensation = true;
  return ArmModel::Load(kPaperArm, SourcePath("scripts/agents/ppo_reach_controllers.yaml"), c);
}

const double* Tool(const Env& env) { return env.data()->site_xpos + 3 * env.model().site_id(); }

double Distance(const double* a, const double* b) {
  return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                   (a[2] - b[2]) * (a[2] - b[2]));
}

// a pose away from the singular stretched-out qpos0: shoulder raised, elbow and wrist bent
const std::vector<double> kBentPose = {0.4, 1.0, -1.2, 0.9, 0.0};

// a 1 cm move settles within kSettle m in kSettleSteps control steps at 25 Hz. (How many steps
// it takes is a benchmark figure, `armenv bench --cartesian`, docs/action_modes.md: the joint
// PID's gains bound it; this is the property that it settles and stays.)
constexpr double kSettle = 1e-3;  // m
constexpr int kSettleSteps = 30;
constexpr double kRecommendedPeriod = 0.04;  // s
constexpr double kIkBandwidth = 25;          // rad/s, cartesian.ik_bandwidth in the tests

TEST(SimActionModes, EveryModeDeclaresItsLengthAndWhyNot) {
  const auto arm = PaperArm();
  const struct {
    ActionMode mode;
    int size;
  } kSizes[] = {{ActionMode::kTorque, 5},           {ActionMode::kPosition, 5},
                {ActionMode::kNormalizedTorque, 5}, {ActionMode::kNormalizedPosition, 5},
                {ActionMode::kEeDeltaPos, 3},       {ActionMode::kEePos, 3},
                {ActionMode::kEeDeltaPose, 6},      {ActionMode::kEeDeltaCyl, 3},
                {ActionMode::kOscPos, 3},           {ActionMode::kOscPose, 6}};
  for (const auto& s : kSizes) {
    EXPECT_EQ(arm->action_spec(s.mode).size, s.size) << ActionModeName(s.mode);
    EXPECT_EQ(arm->action_spec(s.mode).low.size(), static_cast<size_t>(s.size));
    // the vocabulary's length (what a dataset's replay uses) is the registry's
    EXPECT_EQ(ActionModeLength(s.mode, arm->nu()), s.size) << ActionModeName(s.mode);
  }
  EXPECT_EQ(ActionModeRegistry().size(), std::size(kSizes));
  // five joints: no pose modes, and the reason names the mode and the joint count
  const std::vector<ActionMode>& offered = arm->offered_modes();
  EXPECT_EQ(std::count(offered.begin(), offered.end(), ActionMode::kEeDeltaPose), 0);
  EXPECT_EQ(std::count(offered.begin(), offered.end(), ActionMode::kEeDeltaPos), 1);
  EXPECT_NE(arm->mode_unavailable(ActionMode::kEeDeltaPose)
                .find("ee_delta_pose mode needs at "
                      "least 6 actuated joints"),
            std::string::npos)
      << arm->mode_unavailable(ActionMode::kEeDeltaPose);
  // without gains no IK mode (the test arm's MJCF without its armenv_pid numerics)
  std::string xml = testing::TestArmXml("armenv_pid_", "unused_pid_");
  const auto bare = ArmModel::FromStrings(xml, "", EnvConfig());
  EXPECT_NE(bare->mode_unavailable(ActionMode::kEeDeltaPos).find("ee_delta_pos mode needs PID"),
            std::string::npos);
}

// (env, mode, goal) => the tool's distance from `goal` after each of `steps` steps, each step
// asking for the remaining move (a = error / ee_step, clipped: in the mode's coordinates)
std::vector<double> StepResponse(Env* env, ActionMode mode, const double* goal, int steps) {
  const CartesianConstants& c = env->model().cartesian();
  std::vector<double> out;
  for (int s = 0; s < steps; ++s) {
    const double* tool = Tool(*env);
    double e[3] = {goal[0] - tool[0], goal[1] - tool[1], goal[2] - tool[2]};
    if (mode == ActionMode::kEeDeltaCyl) {
      const double x = tool[0] - c.base[0], y = tool[1] - c.base[1], r = std::hypot(x, y);
      const double gx = goal[0] - c.base[0], gy = goal[1] - c.base[1];
      const double dphi = std::remainder(std::atan2(gy, gx) - std::atan2(y, x), 2 * M_PI);
      e[0] = std::hypot(gx, gy) - r;
      e[1] = dphi * c.ee_step / c.ee_rot_step;  // a turn, in units of ee_rot_step below
    }
    std::vector<double> a(3);
    for (int i = 0; i < 3; ++i) a[i] = std::clamp(e[i] / c.ee_step, -1.0, 1.0);
    env->Step(mode, a);
    out.push_back(Distance(Tool(*env), goal));
  }
  return out;
}

// (arm, steps) => every axis of every Cartesian position mode, from a bent pose: a 1 cm move is
// within kSettle of its goal from step `steps` on (30 more steps checked)
void ExpectCentimetreMovesSettle(const std::shared_ptr<const ArmModel>& arm, int steps) {
  for (ActionMode mode : {ActionMode::kEeDeltaPos, ActionMode::kEeDeltaCyl, ActionMode::kOscPos}) {
    for (int axis = 0; axis < 3; ++axis) {
      Env env(arm);
      // a bent, well-conditioned pose (qpos0, the arm stretched out, is singular)
      ResetOptions o;
      o.qpos = kBentPose;
      env.Reset(3, o);
      // settle the reset pose first (zero moves hold the tool where it is)
      for (int s = 0; s < 25; ++s) env.Step(mode, std::vector<double>(3, 0.0));
      const double* tool = Tool(env);
      double goal[3] = {tool[0], tool[1], tool[2]};
      if (mode == ActionMode::kEeDeltaCyl) {
        // radius, turn, height: 1 cm along the radial, tangential or vertical direction
        const double* base = arm->cartesian().base;
        const double x = goal[0] - base[0], y = goal[1] - base[1], r = std::hypot(x, y);
        const double phi = std::atan2(y, x) + (axis == 1 ? 0.01 / r : 0.0);
        const double rr = r + (axis == 0 ? 0.01 : 0.0);
        goal[0] = base[0] + rr * std::cos(phi);
        goal[1] = base[1] + rr * std::sin(phi);
        goal[2] += axis == 2 ? 0.01 : 0.0;
      } else {
        goal[axis] += 0.01;
      }
      const std::vector<double> d = StepResponse(&env, mode, goal, steps + 30);
      SCOPED_TRACE(std::string(ActionModeName(mode)) + " axis " + std::to_string(axis));
      // settled: within kSettle from step `steps` on
      for (size_t s = steps - 1; s < d.size(); ++s) {
        EXPECT_LT(d[s], kSettle) << "step " << s + 1;
      }
      std::printf(
          "%s axis %d: %.2f mm after 1 step, %.3f after 10, %.3f after %d, %.3f after %zu\n",
          ActionModeName(mode), axis, 1e3 * d[0], 1e3 * d[9], 1e3 * d[steps - 1], steps,
          1e3 * d.back(), d.size());
    }
  }
}

TEST(SimActionModes, ACentimetreMoveSettlesWithinAMillimetre) {
  // at the reach task's recommended 25 Hz (Fetch's control rate), without the IK reference
  // model (cartesian.ik_bandwidth 0, the default): the PID alone tracks the IK's target step,
  // which takes up to kSettleSteps
  EnvConfig cfg;
  cfg.control_period = kRecommendedPeriod;
  ExpectCentimetreMovesSettle(PaperArm(cfg), kSettleSteps);
}

TEST(SimActionModes, TheIkReferenceSettlesACentimetreInTenSteps) {
  // the target: within 1 mm in at most 10 control steps, with the IK reference model
  // and its feed-forward, both with the tuned gains and with the paper's Table 6 gains (the
  // MJCF's); without it, 4 of 6 IK axes (tuned) and none (Table 6) make it
  for (const char* gains : {"scripts/agents/ppo_reach_controllers.yaml", ""}) {
    SCOPED_TRACE(*gains ? gains : "the MJCF's gains (Table 6)");
    EnvConfig cfg;
    cfg.control_period = kRecommendedPeriod;
    cfg.task.name = "reach";
    cfg.gravity_compensation = true;
    cfg.cartesian.ik_bandwidth = kIkBandwidth;
    ExpectCentimetreMovesSettle(
        ArmModel::Load(kPaperArm, *gains ? SourcePath(gains) : std::string(), cfg), 10);
  }
}

// what the OSC's projected posture torque may leave of a task acceleration, relative to the
// posture's own task acceleration J q''_0 (the projector's relative damping makes it ~1e-6;
// with the task's lambda^2 in the projector it was 0.2 on the paper arm)
constexpr double kNullLeak = 1e-4;

TEST(SimActionModes, TheOscPostureTermLeavesTheTaskAlone) {
  // the tool at its goal and at rest, the posture 0.3 rad away on every joint: the effort is
  // gravity and the projected posture torque only, and it must not accelerate the tool
  const auto arm = PaperArm();
  const ArmPhysics& physics = arm->physics();
  const mjModel* m = arm->mj();
  DataPtr d = MakeData(m);
  const int nu = arm->nu();
  std::vector<double> q0(nu);
  for (int k = 0; k < nu; ++k) {
    d->qpos[arm->joints()[k].qpos_adr] = kBentPose[k];
    q0[k] = kBentPose[k] + (k % 2 ? -0.3 : 0.3);
  }
  mj_forward(m, d.get());
  for (bool pose : {false, true}) {
    if (pose && nu < 6) continue;
    ModeState state;
    state.Resize(m, nu);
    std::copy(d->site_xpos + 3 * arm->site_id(), d->site_xpos + 3 * arm->site_id() + 3,
              state.goal_pos);
    std::vector<double> effort(nu);
    OscEffort(physics, arm->cartesian(), d.get(), pose, q0.data(), &state, effort.data());
    // the joint acceleration of the effort beyond the bias force, and the posture's own
    std::vector<double> tau(m->nv, 0.0), qacc(m->nv), posture(m->nv, 0.0);
    for (int k = 0; k < nu; ++k) {
      const int dof = arm->joints()[k].dof_adr;
      tau[dof] = effort[k] - d->qfrc_bias[dof];
      posture[dof] = arm->cartesian().null_kp * (q0[k] - kBentPose[k]);
    }
    mj_solveM(m, d.get(), qacc.data(), tau.data(), 1);
    std::vector<double> jacp(3 * m->nv);
    mj_jacSite(m, d.get(), jacp.data(), nullptr, arm->site_id());
    double leak = 0, scale = 0;
    for (int r = 0; r < 3; ++r) {
      double a = 0, p = 0;
      for (int v = 0; v < m->nv; ++v) {
        a += jacp[r * m->nv + v] * qacc[v];
        p += jacp[r * m->nv + v] * posture[v];
      }
      leak += a * a;
      scale += p * p;
    }
    ASSERT_GT(scale, 0);
    EXPECT_LT(std::sqrt(leak / scale), kNullLeak);
    // the posture torque itself is there (it moves the joints in the null space)
    double moved = 0;
    for (int v = 0; v < m->nv; ++v) moved += qacc[v] * qacc[v];
    EXPECT_GT(moved, 0);
  }
}

// osc_pos's 1 cm step response on the paper arm with the posture term projected out of the
// task: within kOscSettle10 after 10 steps, kOscSettle20 from step 20 to 40 (0.36 mm and
// 0.006 mm measured; with the posture torque leaking into the task 0.58 and 0.13)
constexpr double kOscSettle10 = 0.5e-3;   // m
constexpr double kOscSettle20 = 0.05e-3;  // m

TEST(SimActionModes, OscPosSettlesWithoutThePostureTermsPull) {
  EnvConfig cfg;
  cfg.control_period = kRecommendedPeriod;
  const auto arm = PaperArm(cfg);
  for (int axis = 0; axis < 3; ++axis) {
    SCOPED_TRACE("axis " + std::to_string(axis));
    Env env(arm);
    ResetOptions o;
    o.qpos = kBentPose;
    env.Reset(3, o);
    for (int s = 0; s < 100; ++s) env.Step(ActionMode::kOscPos, std::vector<double>(3, 0.0));
    double goal[3] = {Tool(env)[0], Tool(env)[1], Tool(env)[2]};
    goal[axis] += 0.01;
    const std::vector<double> d = StepResponse(&env, ActionMode::kOscPos, goal, 40);
    EXPECT_LT(d[9], kOscSettle10);
    for (size_t s = 19; s < d.size(); ++s) EXPECT_LT(d[s], kOscSettle20) << "step " << s + 1;
  }
}

TEST(SimActionModes, AnAbsoluteGoalInTheBoxIsReached) {
  const auto arm = PaperArm();
  const CartesianConstants& c = arm->cartesian();
  Env env(arm);
  ResetOptions o;
  o.qpos = kBentPose;
  env.Reset(5, o);
  // a goal 10 cm from the start, as a point of the workspace box
  const double* tool = Tool(env);
  const double goal[3] = {tool[0] + 0.06, tool[1] - 0.05, tool[2] + 0.06};
  std::vector<double> a(3);
  for (int i = 0; i < 3; ++i) {
    a[i] = 2 * (goal[i] - c.workspace_low[i]) / (c.workspace_high[i] - c.workspace_low[i]) - 1;
  }
  double d = 0;
  for (int s = 0; s < 300; ++s) {
    env.Step(ActionMode::kEePos, a);
    d = Distance(Tool(env), goal);
    if (s % 25 == 24) std::printf("ee_pos: %.3f mm from the goal after %d steps\n", 1e3 * d, s + 1);
  }
  EXPECT_LT(d, kSettle);
}

// (env) => whether any contact involves body `body` (by name)
bool InContact(const Env& env, const char* body) {
  const mjModel* m = env.model().mj();
  const int b = mj_name2id(m, mjOBJ_BODY, body);
  for (int c = 0; c < env.data()->ncon; ++c) {
    const mjContact& con = env.data()->contact[c];
    if (m->geom_bodyid[con.geom1] == b || m->geom_bodyid[con.geom2] == b) return true;
  }
  return false;
}

TEST(SimActionModes, TheIkPostureKeepsTheUpperArmOffTheBase) {
  // the reach task as served with no YAML, from qpos0 (the upper arm level, just above the
  // base's box) toward a point lower and to the side. Without the posture term the straight
  // line's IK lowers the shoulder onto the base's top; the contact's friction then holds the
  // base joint (its PID's effort stays under the friction torque) and the tool stalls about
  // 1.7 m away: the scripted reach's failures at ik_posture 0 (0.64 success, docs/action_modes.md).
  // With the term the elbow takes the descent and the shoulder stays up.
  const double target[3] = {1.8, -1.7, 1.87};
  constexpr double kReached = 0.05;  // m, the recommended success threshold
  constexpr int kSteps = 150;
  double final_distance[2] = {0, 0};
  int contact_steps[2] = {0, 0};
  for (int with_posture = 0; with_posture < 2; ++with_posture) {
    EnvConfig c = RecommendedConfig("reach");
    if (!with_posture) c.cartesian.ik_posture = 0;
    const auto arm = ArmModel::Load(kPaperArm, "", c);
    const CartesianConstants& k = arm->cartesian();
    Env env(arm);
    ResetOptions o;
    o.target.assign(target, target + 3);
    env.Reset(1, o);
    for (int s = 0; s < kSteps; ++s) {
      const double* tool = Tool(env);
      std::vector<double> a(3);
      for (int i = 0; i < 3; ++i) a[i] = std::clamp((target[i] - tool[i]) / k.ee_step, -1., 1.);
      env.Step(ActionMode::kEeDeltaPos, a);
      contact_steps[with_posture] += InContact(env, "link_02") ? 1 : 0;
      if (Distance(Tool(env), target) < kReached) break;
    }
    final_distance[with_posture] = Distance(Tool(env), target);
    std::printf("ik_posture %s: %.3f m from the target, %d steps with link_02 in contact\n",
                with_posture ? "default" : "0", final_distance[with_posture],
                contact_steps[with_posture]);
  }
  EXPECT_LT(final_distance[1], kReached);
  EXPECT_EQ(contact_steps[1], 0);
  // the failure the term removes, so this test shows why it exists
  EXPECT_GT(final_distance[0], 1.0);
  EXPECT_GT(contact_steps[0], 0);
}

// (env, targets out) => the tool where the env's joint targets (qpos + pid_error) would put it
std::vector<double> ToolAtTargets(const Env& env, std::vector<double>* targets) {
  const ArmModel& arm = env.model();
  const std::vector<double> obs = env.Observe();
  const int nu = arm.nu();
  // the observation's layout: qpos (nu), qvel (nu), effort (nu), pid_error (nu), ...
  targets->assign(nu, 0.0);
  mjData* d = mj_makeData(arm.mj());
  mju_copy(d->qpos, env.data()->qpos, arm.nq());
  for (int k = 0; k < nu; ++k) {
    (*targets)[k] = obs[k] + obs[3 * nu + k];
    d->qpos[arm.joints()[k].qpos_adr] = (*targets)[k];
  }
  mj_kinematics(arm.mj(), d);
  std::vector<double> tool(d->site_xpos + 3 * arm.site_id(), d->site_xpos + 3 * arm.site_id() + 3);
  mj_deleteData(d);
  return tool;
}

TEST(SimActionModes, TheIkPostureMovesTheTargetsInTheNullSpaceOnly) {
  // one move from the same settled pose with the posture term off and at its default: the
  // targets put the tool at the same place (to the damping's leak and second order), while the
  // limited joints' targets end nearer the middles of their ranges with the term.
  // The move is (ee_step, 0, -ee_step), 0.27 m; the term may shift the targets' tool by 1 % of
  // it (measured 0.8 %: 2.1 mm)
  constexpr double kLeakFraction = 0.01;
  double move = 0;
  std::vector<double> tool[2], q[2];
  double off_middle[2] = {0, 0};  // |q - middle| over the limited joints, rad
  for (int on = 0; on < 2; ++on) {
    EnvConfig c = RecommendedConfig("reach");
    if (!on) c.cartesian.ik_posture = 0;
    const auto arm = ArmModel::Load(kPaperArm, "", c);
    move = std::sqrt(2.0) * arm->cartesian().ee_step;
    Env env(arm);
    ResetOptions o;
    o.qpos = kBentPose;
    env.Reset(2, o);
    for (int s = 0; s < 25; ++s) env.Step(ActionMode::kEeDeltaPos, std::vector<double>(3, 0.0));
    env.Step(ActionMode::kEeDeltaPos, {1.0, 0.0, -1.0});
    tool[on] = ToolAtTargets(env, &q[on]);
    for (int k = 0; k < arm->nu(); ++k) {
      const ActuatedJoint& j = arm->joints()[k];
      if (!j.limited) continue;
      const double e = q[on][k] - 0.5 * (j.range[0] + j.range[1]);
      off_middle[on] += e * e;
    }
    off_middle[on] = std::sqrt(off_middle[on]);
  }
  const double d = Distance(tool[0].data(), tool[1].data());
  std::printf(
      "posture: the targets' tool %.3f mm apart; off the middles %.4f rad (off), %.4f "
      "(on)\n",
      1e3 * d, off_middle[0], off_middle[1]);
  EXPECT_LT(d, kLeakFraction * move);
  EXPECT_LT(off_middle[1], off_middle[0] - 0.01);
}

TEST(SimActionModes, ABadPostureGainNamesTheKeyAndLine) {
  for (const char* value : {"1.5", "-0.1", ".nan"}) {
    const std::string text =
        std::string("control_period: 0.04\ncartesian:\n  ik_posture: ") + value + "\n";
    try {
      (void)ParseEnvConfigYaml(text, "c.yaml");
      ADD_FAILURE() << value << ": accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("c.yaml:3"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("cartesian.ik_posture"), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(ParseEnvConfigYaml("cartesian: {ik_posture: 0}\n", "c.yaml").cartesian.ik_posture, 0);
}

TEST(SimActionModes, ABadIkBandwidthNamesTheKeyAndLine) {
  for (const char* value : {"-1", ".nan", ".inf"}) {
    const std::string text =
        std::string("control_period: 0.04\ncartesian:\n  ik_bandwidth: ") + value + "\n";
    try {
      (void)ParseEnvConfigYaml(text, "c.yaml");
      ADD_FAILURE() << value << ": accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("c.yaml:3"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("cartesian.ik_bandwidth"), std::string::npos)
          << e.what();
    }
  }
  // it reads back as written (the config written next to a dataset)
  const EnvConfig c = ParseEnvConfigYaml("cartesian: {ik_bandwidth: 25}\n", "c.yaml");
  EXPECT_EQ(c.cartesian.ik_bandwidth, 25);
  EXPECT_EQ(ParseEnvConfigYaml(WriteEnvConfigYaml(c), "w.yaml").cartesian.ik_bandwidth, 25);
}

TEST(SimActionModes, TheRecommendedReachObservesTheTargetsOffset) {
  // observe_offset (on in the recommended config): target_rel_pos right after target, equal
  // to target - ee_pos after every step and reset; off by default, the layout as before
  const auto plain = ArmModel::Load(kPaperArm, "", [] {
    EnvConfig c;
    c.task.name = "reach";
    return c;
  }());
  EXPECT_EQ(plain->observation_spec().Find("target_rel_pos"), nullptr);
  const auto arm = ArmModel::Load(kPaperArm, "", RecommendedConfig("reach"));
  const ObservationSpec& spec = arm->observation_spec();
  const ObservationField* rel = spec.Find("target_rel_pos");
  const ObservationField* target = spec.Find("target");
  const ObservationField* tool = spec.Find("ee_pos");
  ASSERT_NE(rel, nullptr);
  ASSERT_EQ(rel->size, 3);
  EXPECT_EQ(rel->offset, target->offset + 3);
  EXPECT_EQ(spec.size, plain->observation_spec().size + 3);
  Env env(arm);
  env.Reset(4);
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int s = 0; s < 60; ++s) {
    const std::vector<double> o = env.Observe();
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(o[rel->offset + i], o[target->offset + i] - o[tool->offset + i]) << s;
    }
    const StepResult r = env.Step(ActionMode::kEeDeltaPos, {u(rng), u(rng), u(rng)});
    if (r.terminated || r.truncated) env.Reset(5 + s);
  }
  // a bad value names the key and the line
  try {
    (void)ParseEnvConfigYaml("task:\n  kind: reach\n  observe_offset: 3\n", "c.yaml");
    ADD_FAILURE() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("c.yaml:3"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("observe_offset"), std::string::npos) << e.what();
  }
}

TEST(SimActionModes, JointLimitsHoldAndTheOthersTakeTheMove) {
  // the test arm with its YAML gains: push the goal far out for 400 steps; every joint stays
  // inside its range (with MuJoCo's soft-limit slack), everything finite
  EnvConfig config;
  config.position_policy = PositionPolicy::kClip;
  const auto arm = testing::TestArm(config, true);
  Env env(arm);
  env.Reset(1);
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int s = 0; s < 400; ++s) {
    const std::vector<double> a = {u(rng) * 0.2 + 1.0, u(rng), u(rng) * 0.2 + 1.0};
    env.Step(ActionMode::kEeDeltaPos, a);
    for (int k = 0; k < arm->nu(); ++k) {
      const ActuatedJoint& j = arm->joints()[k];
      if (j.limited) {
        const double q = env.data()->qpos[j.qpos_adr];
        EXPECT_GE(q, j.range[0] - kJointRangeSlack) << j.name;
        EXPECT_LE(q, j.range[1] + kJointRangeSlack) << j.name;
      }
    }
    for (double v : env.Observe()) ASSERT_TRUE(std::isfinite(v));
  }
}

TEST(SimActionModes, RandomActionsNearSingularPosesStayFinite) {
  // the stretched-out arm (qpos0 of every joint at 0 is a singular pose: the elbow straight)
  // (and the IK modes again with the IK reference model, cartesian.ik_bandwidth)
  for (int variant = 0; variant < 7; ++variant) {
    const ActionMode kModes[] = {ActionMode::kEeDeltaPos, ActionMode::kEePos,
                                 ActionMode::kEeDeltaCyl, ActionMode::kOscPos};
    const ActionMode mode = kModes[variant % 4];
    EnvConfig c;
    if (variant >= 4) c.cartesian.ik_bandwidth = kIkBandwidth;
    const auto arm = PaperArm(c);
    SCOPED_TRACE(std::string(ActionModeName(mode)) + (variant >= 4 ? " with ik_bandwidth" : ""));
    Env env(arm);
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    ResetOptions o;
    o.qpos.assign(arm->nq(), 0.0);
    env.Reset(2, o);
    int diverged = 0;
    for (int s = 0; s < 10000 / 4; ++s) {
      const std::vector<double> a = {u(rng), u(rng), u(rng)};
      const StepResult r = env.Step(mode, a);
      diverged += r.diverged;
      ASSERT_TRUE(std::isfinite(r.reward));
      for (double v : env.Observe()) ASSERT_TRUE(std::isfinite(v)) << ActionModeName(mode);
      for (int k = 0; k < arm->nu(); ++k) ASSERT_TRUE(std::isfinite(env.effort()[k]));
      if (r.step_type == StepType::kLast) env.Reset(2, o);
    }
    EXPECT_EQ(diverged, 0) << ActionModeName(mode);
  }
}

TEST(SimActionModes, BadInputNamesTheModeAndChangesNothing) {
  EnvConfig config;
  const auto arm = PaperArm(config);
  Env env(arm);
  env.Reset(8);
  env.Step(ActionMode::kEeDeltaPos, {0.1, 0.0, 0.0});
  const testing::Snapshot before = testing::Snap(env);
  const struct {
    const char* what;
    ActionMode mode;
    std::vector<double> action;
    StatusCode code;
    const char* message;
  } kCases[] = {
      {"unknown mode",
       static_cast<ActionMode>(42),
       {0, 0, 0},
       StatusCode::kInvalidArgument,
       "unknown action mode 42 (known: torque=2, position=1"},
      {"pose on five joints",
       ActionMode::kEeDeltaPose,
       {0, 0, 0, 0, 0, 0},
       StatusCode::kFailedPrecondition,
       "ee_delta_pose mode needs at least 6 actuated joints"},
      {"wrong length",
       ActionMode::kEeDeltaPos,
       {0, 0},
       StatusCode::kInvalidArgument,
       "action: expected 3 values, got 2 (ee_delta_pos)"},
      {"joint-length action",
       ActionMode::kEeDeltaPos,
       {0, 0, 0, 0, 0},
       StatusCode::kInvalidArgument,
       "action: expected 3 values, got 5 (ee_delta_pos)"},
      {"NaN",
       ActionMode::kEeDeltaCyl,
       {0, NAN, 0},
       StatusCode::kInvalidArgument,
       "action[1] (dphi) is not finite"},
      {"outside the workspace",
       ActionMode::kEePos,
       {0, 1.5, 0},
       StatusCode::kInvalidArgument,
       "action[1] (y) = 1.500000 outside the ee_pos bounds [-1.000000, 1.000000]"},
  };
  for (const auto& c : kCases) {
    try {
      env.Step(c.mode, c.action);
      ADD_FAILURE() << c.what << ": accepted";
    } catch (const StatusError& e) {
      EXPECT_EQ(e.code(), c.code) << c.what;
      EXPECT_NE(std::string(e.what()).find(c.message), std::string::npos)
          << c.what << ": " << e.what();
    }
    EXPECT_TRUE(testing::Snap(env) == before) << c.what;
  }
  // the next valid step succeeds
  EXPECT_NO_THROW(env.Step(ActionMode::kEeDeltaPos, {0.0, 0.0, 0.0}));
}

TEST(SimActionModes, CartesianStepsAreDeterministicAcrossEnvs) {
  const auto arm = PaperArm();
  for (ActionMode mode : {ActionMode::kEeDeltaPos, ActionMode::kOscPos, ActionMode::kEePos}) {
    Env a(arm), b(arm);
    a.Reset(9);
    b.Reset(9);
    std::mt19937_64 rng(2);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int s = 0; s < 80; ++s) {
      const std::vector<double> x = {u(rng), u(rng), u(rng)};
      a.Step(mode, x);
      b.Step(mode, x);
      ASSERT_TRUE(testing::Snap(a) == testing::Snap(b)) << ActionModeName(mode) << " " << s;
    }
  }
}

TEST(SimActionModes, TheProgressTermIsPotentialBased) {
  // two envs on models that differ only in progress_weight: the same trajectory, and the
  // reward differs by w (gamma phi(s') - phi(s)) with phi = -|tool - target| (0 once terminal)
  EnvConfig plain;
  plain.task.params.SetBool("terminate_on_success", true);
  EnvConfig shaped = plain;
  shaped.task.progress_weight = 20;
  shaped.task.progress_gamma = 0.97;
  const auto pa = PaperArm(plain), sa = PaperArm(shaped);
  Env p(pa), s(sa);
  p.Reset(4);
  s.Reset(4);
  const ObservationField* ee = pa->observation_spec().Find("ee_pos");
  const ObservationField* target = pa->observation_spec().Find("target");
  auto phi = [&](const std::vector<double>& o) {
    return -Distance(o.data() + ee->offset, o.data() + target->offset);
  };
  std::mt19937_64 rng(6);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int checked = 0;
  for (int step = 0; step < 300; ++step) {
    const std::vector<double> before = s.Observe();
    const std::vector<double> a = {u(rng), u(rng), u(rng)};
    const StepResult rp = p.Step(ActionMode::kEeDeltaPos, a);
    const StepResult rs = s.Step(ActionMode::kEeDeltaPos, a);
    ASSERT_EQ(p.Observe(), s.Observe());
    if (rs.step_type == StepType::kFirst) continue;  // an autoreset step: reward 0 in both
    const double after = rs.terminated ? 0.0 : phi(s.Observe());
    EXPECT_NEAR(rs.reward - rp.reward, 20 * (0.97 * after - phi(before)), 1e-12);
    ++checked;
  }
  EXPECT_GT(checked, 250);
}

}  // namespace
}  // namespace armenv::sim
