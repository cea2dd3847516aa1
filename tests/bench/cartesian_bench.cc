// The Cartesian action modes (docs/action_modes.md): the env step of the paper arm in each mode
// side by side (the IK's and the OSC's cost on top of the physics), and, before the timings,
// the tracking figures of each Cartesian mode at the recommended 25 Hz: a 1 cm move along each
// axis from a bent pose (the distance left after 1, 5, 10 and 20 steps) and a 10 cm circle (the
// RMS error over its second period). Run by hand:
//   build/bin/cartesian_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
//   build/bin/cartesian_bench --arm OTHER.xml[:GAINS.yaml] ...   (more arms:
//   scripts/bench_cartesian.sh)
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include "env/sim/env.h"

namespace {

using armenv::sim::ActionMode;
using armenv::sim::ArmModel;
using armenv::sim::Env;
using armenv::sim::EnvConfig;
using armenv::sim::ResetOptions;

const std::string kArm = std::string(ARMENV_SOURCE_DIR) + "/mjcf/models/paper_arm5.xml";
const std::string kTuned =
    std::string(ARMENV_SOURCE_DIR) + "/scripts/agents/ppo_reach_controllers.yaml";
const std::vector<double> kBentPose = {0.4, 1.0, -1.2, 0.9, 0.0};

// zero-move steps from the bent reset pose before a response starts: 4 s at 25 Hz, so the
// arm is at rest (25 steps left the second drawn arm's shoulder and elbow moving at 0.02 rad/s,
// a drift that every axis's response then carried: 2.5 mm at 10 steps)
constexpr int kRestSteps = 100;

// cartesian.ik_bandwidth for every arm (--ik-bandwidth; 0 = the config's default, off)
double g_bandwidth = 0;

// () => the recommended reach config, episodes without end, the IK reference as asked
EnvConfig BenchConfig() {
  EnvConfig c = armenv::sim::RecommendedConfig("reach");
  c.max_episode_steps = 1 << 30;
  if (g_bandwidth > 0) {
    c.cartesian.ik_bandwidth = g_bandwidth;
    c.cartesian.given = true;
  }
  return c;
}

std::shared_ptr<const ArmModel> Arm(const std::string& gains) {
  return ArmModel::Load(kArm, gains, BenchConfig());
}

// cartesian.ik_bandwidth of the cost cases with the reference on (the tests' and the docs'
// figure)
constexpr double kCostBandwidth = 25;

// (reference?) => the cost benchmarks' arm (the tuned gains): the IK reference off (the config's
// default) or on at kCostBandwidth, whatever --ik-bandwidth says
std::shared_ptr<const ArmModel> CostArm(bool reference) {
  EnvConfig c = BenchConfig();
  c.cartesian.ik_bandwidth = reference ? kCostBandwidth : 0;
  c.cartesian.given = true;
  return ArmModel::Load(kArm, kTuned, c);
}

// one cost case: a mode, with or without the IK reference, and the actions: 64 uniform draws
// in [-0.3, 0.3] repeated (a delta mode's tool then wanders over the 200 steps between resets,
// faster the better it tracks, into contacts with the base), or `paired`: every draw followed
// by its negative, so a delta mode's tool swings about the reset pose in free space
struct CostCase {
  ActionMode mode;
  bool reference;
  bool paired;
};
const CostCase kCases[] = {
    {ActionMode::kNormalizedPosition, false, false},
    {ActionMode::kEeDeltaPos, false, false},
    {ActionMode::kEeDeltaPos, true, false},
    {ActionMode::kEePos, false, false},
    {ActionMode::kEeDeltaCyl, false, false},
    {ActionMode::kEeDeltaCyl, true, false},
    {ActionMode::kOscPos, false, false},
    {ActionMode::kNormalizedPosition, false, true},
    {ActionMode::kEeDeltaPos, false, true},
    {ActionMode::kEeDeltaPos, true, true},
};

// arg: index into kCases. The counters are physics, per step at its end: MuJoCo's contacts
// (ncon), constraint rows (nefc) and solver iterations of the last substep, so that a mode whose
// random actions swing the arm into more contacts shows it beside its time
void BM_EnvStep(benchmark::State& state) {
  static const auto off = CostArm(false);
  static const auto on = CostArm(true);
  const CostCase& cost = kCases[state.range(0)];
  const auto& arm = cost.reference ? on : off;
  const ActionMode mode = cost.mode;
  Env env(arm);
  ResetOptions o;
  o.qpos = kBentPose;
  env.Reset(1, o);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  std::vector<std::vector<double>> actions(64);
  for (size_t i = 0; i < actions.size(); ++i) {
    for (int k = 0; k < arm->action_spec(mode).size; ++k) {
      actions[i].push_back(cost.paired && i % 2 ? -actions[i - 1][k] : u(rng));
    }
  }
  size_t t = 0;
  double contacts = 0, rows = 0, iterations = 0;
  armenv::sim::StepResult r;
  for (auto _ : state) {
    const auto& a = actions[t++ % actions.size()];
    env.Step(mode, a.data(), static_cast<int>(a.size()), &r);
    contacts += env.data()->ncon;
    rows += env.data()->nefc;
    iterations += env.data()->solver_iter;
    if (t % 200 == 0) env.Reset(1, o);
  }
  const double n = std::max<double>(1, static_cast<double>(t));
  state.counters["ncon"] = contacts / n;
  state.counters["nefc"] = rows / n;
  state.counters["solver_iter"] = iterations / n;
  state.SetLabel(std::string(armenv::sim::ActionModeName(mode)) +
                 (cost.reference ? " +ik_bandwidth 25" : "") + (cost.paired ? " paired" : ""));
}
BENCHMARK(BM_EnvStep)
    ->DenseRange(0, static_cast<int>(std::size(kCases)) - 1)
    ->Unit(benchmark::kMicrosecond);

// (arm, mode, env, goal) => one step asking for the remaining move toward `goal`
void StepToward(const ArmModel& arm, ActionMode mode, Env* env, const double* goal) {
  const armenv::sim::CartesianConstants& c = arm.cartesian();
  const double* t = env->data()->site_xpos + 3 * arm.site_id();
  double e[3] = {goal[0] - t[0], goal[1] - t[1], goal[2] - t[2]};
  if (mode == ActionMode::kEeDeltaCyl) {
    const double x = t[0] - c.base[0], y = t[1] - c.base[1], r = std::hypot(x, y);
    const double gx = goal[0] - c.base[0], gy = goal[1] - c.base[1];
    e[0] = std::hypot(gx, gy) - r;
    // the turn in units of ee_rot_step, expressed here in units of ee_step (divided below)
    e[1] =
        std::remainder(std::atan2(gy, gx) - std::atan2(y, x), 2 * M_PI) * c.ee_step / c.ee_rot_step;
  }
  std::vector<double> a(3);
  for (int i = 0; i < 3; ++i) a[i] = std::clamp(e[i] / c.ee_step, -1.0, 1.0);
  if (mode == ActionMode::kEePos) {
    for (int i = 0; i < 3; ++i) {
      a[i] = std::clamp(
          2 * (goal[i] - c.workspace_low[i]) / (c.workspace_high[i] - c.workspace_low[i]) - 1, -1.0,
          1.0);
    }
  }
  env->Step(mode, a);
}

// (arm) => a bent pose: the paper arm's, or alternating 0.6 rad bends inside the ranges
std::vector<double> BentPose(const ArmModel& arm) {
  if (arm.nu() == static_cast<int>(kBentPose.size())) return kBentPose;
  std::vector<double> q(arm.nq(), 0.0);
  for (int k = 0; k < arm.nu(); ++k) {
    const armenv::sim::ActuatedJoint& j = arm.joints()[k];
    double v = (k % 2 ? -0.6 : 0.6);
    if (j.limited) v = std::clamp(v, j.range[0], j.range[1]);
    q[j.qpos_adr] = v;
  }
  return q;
}

// (arm, mode) => the start pose of that mode's responses and circle: the bent pose, or else the
// first of a fixed sequence of random poses (bends uniform in +-1.2 rad, inside the ranges) at
// which the arm, resting kRestSteps in the mode (zero moves), touches nothing over the rest's
// second half (a reset may start a link a millimetre inside another, pushed out within a few
// steps). A link resting on the base box is a force the mode pushes against, not its response:
// the second drawn arm's upper arm (link_02) touches its base box at the bent pose, and under
// osc_pos, whose posture term pulls toward that reset pose, it stays pressed there; its 1 cm
// steps then settled to 0.97-1.06 mm at 10 steps (0.4 mm on the other arms).
std::vector<double> StartPose(const std::shared_ptr<const ArmModel>& arm, ActionMode mode) {
  const ActionMode rest = mode == ActionMode::kEePos ? ActionMode::kEeDeltaPos : mode;
  const std::vector<double> bent = BentPose(*arm);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> bend(-1.2, 1.2);
  for (int c = 0; c <= 40; ++c) {
    std::vector<double> q(bent);
    for (const armenv::sim::ActuatedJoint& j : arm->joints()) {
      if (c > 0) q[j.qpos_adr] = bend(rng);
      if (j.limited) q[j.qpos_adr] = std::clamp(q[j.qpos_adr], j.range[0], j.range[1]);
    }
    Env env(arm);
    ResetOptions o;
    o.qpos = q;
    env.Reset(3, o);
    int touching = 0;
    for (int s = 0; s < kRestSteps; ++s) {
      env.Step(rest, {0.0, 0.0, 0.0});
      touching += s >= kRestSteps / 2 && env.data()->ncon > 0;
    }
    if (touching == 0) {
      if (c > 0) {
        std::printf("  %s starts from random pose %d (contact-free at rest):",
                    armenv::sim::ActionModeName(mode), c);
        for (const armenv::sim::ActuatedJoint& j : arm->joints())
          std::printf(" %.3f", q[j.qpos_adr]);
        std::printf("\n");
      }
      return q;
    }
    if (c == 0)
      std::printf("  %s at the bent pose: a contact at rest in %d of the last %d steps\n",
                  armenv::sim::ActionModeName(mode), touching, kRestSteps / 2);
  }
  std::printf("  %s: no contact-free start pose found, the bent pose kept\n",
              armenv::sim::ActionModeName(mode));
  return bent;
}

// a 10 cm circle in the vertical plane through the tool, one turn per 4 s, tracked by asking
// for the remaining move toward the moving point every step: the RMS error over the second turn
void PrintCircles(const std::shared_ptr<const ArmModel>& arm) {
  const double period = 4.0, radius = 0.1, dt = arm->config().control_period;
  const int steps = static_cast<int>(std::lround(period / dt));
  std::vector<std::vector<double>> starts;
  for (ActionMode mode :
       {ActionMode::kEeDeltaPos, ActionMode::kEePos, ActionMode::kEeDeltaCyl, ActionMode::kOscPos})
    if (arm->mode_unavailable(mode).empty()) starts.push_back(StartPose(arm, mode));
  std::printf("10 cm circle, 4 s a turn:");
  size_t next = 0;
  for (ActionMode mode : {ActionMode::kEeDeltaPos, ActionMode::kEePos, ActionMode::kEeDeltaCyl,
                          ActionMode::kOscPos}) {
    if (!arm->mode_unavailable(mode).empty()) continue;
    Env env(arm);
    ResetOptions o;
    o.qpos = starts[next++];
    env.Reset(3, o);
    for (int s = 0; s < kRestSteps; ++s)
      env.Step(mode == ActionMode::kEePos ? ActionMode::kEeDeltaPos : mode, {0.0, 0.0, 0.0});
    const double* t0 = env.data()->site_xpos + 3 * arm->site_id();
    const double centre[3] = {t0[0], t0[1] - radius, t0[2]};
    double sum = 0;
    for (int s = 1; s <= 2 * steps; ++s) {
      const double w = 2 * M_PI * s * dt / period;
      const double goal[3] = {centre[0], centre[1] + radius * std::cos(w),
                              centre[2] + radius * std::sin(w)};
      StepToward(*arm, mode, &env, goal);
      if (s > steps) {
        const double* p = env.data()->site_xpos + 3 * arm->site_id();
        sum += (p[0] - goal[0]) * (p[0] - goal[0]) + (p[1] - goal[1]) * (p[1] - goal[1]) +
               (p[2] - goal[2]) * (p[2] - goal[2]);
      }
    }
    std::printf("  %s RMS %.2f mm", armenv::sim::ActionModeName(mode),
                1e3 * std::sqrt(sum / steps));
  }
  std::printf("\n");
}

// the step responses, printed once before the timings
// rows "arm,gains,mode,axis,step,mm" of every step response, when --csv FILE is given
FILE* g_csv = nullptr;

void PrintStepResponses(const char* gains_name, const std::string& model,
                        const std::string& gains) {
  const auto arm = ArmModel::Load(model, gains, BenchConfig());
  const double step = arm->cartesian().ee_step;
  std::printf(
      "%s, %s gains, %.0f Hz, ee_step %.3f m, ik_bandwidth %g rad/s: mm from the goal after a "
      "1 cm move (max: the largest from step 10 to 20)\n",
      model.substr(model.find_last_of('/') + 1).c_str(), gains_name,
      1 / arm->config().control_period, step, arm->cartesian().ik_bandwidth);
  for (ActionMode mode : {ActionMode::kEeDeltaPos, ActionMode::kEePos, ActionMode::kEeDeltaCyl,
                          ActionMode::kOscPos}) {
    const std::vector<double> start = StartPose(arm, mode);
    for (int axis = 0; axis < 3; ++axis) {
      Env env(arm);
      ResetOptions o;
      o.qpos = start;
      env.Reset(3, o);
      const std::vector<double> zero(3, 0.0);
      // at rest first (ee_pos's zero is the workspace's middle: its delta mode holds instead)
      for (int s = 0; s < kRestSteps; ++s)
        env.Step(mode == ActionMode::kEePos ? ActionMode::kEeDeltaPos : mode, zero);
      const double* tool = env.data()->site_xpos + 3 * arm->site_id();
      double goal[3] = {tool[0], tool[1], tool[2]};
      if (mode == ActionMode::kEeDeltaCyl) {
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
      static const char* const kCyl[] = {"dr", "dphi", "dz"};
      static const char* const kXyz[] = {"dx", "dy", "dz"};
      std::printf("  %-13s %-4s:", armenv::sim::ActionModeName(mode),
                  mode == ActionMode::kEeDeltaCyl ? kCyl[axis] : kXyz[axis]);
      double settled = 0;
      int touching = 0;
      for (int s = 1; s <= 20; ++s) {
        StepToward(*arm, mode, &env, goal);
        const double* p = env.data()->site_xpos + 3 * arm->site_id();
        const double d =
            std::sqrt((p[0] - goal[0]) * (p[0] - goal[0]) + (p[1] - goal[1]) * (p[1] - goal[1]) +
                      (p[2] - goal[2]) * (p[2] - goal[2]));
        if (s == 1 || s == 5 || s == 10 || s == 20) std::printf("  %2d: %6.3f", s, 1e3 * d);
        if (s >= 10) settled = std::max(settled, 1e3 * d);
        touching += env.data()->ncon > 0;
        if (g_csv) {
          std::fprintf(g_csv, "%s,%s,%s,%s,%d,%.6f\n",
                       model.substr(model.find_last_of('/') + 1).c_str(),
                       (std::string(gains.empty() ? "mjcf" : "tuned") +
                        (arm->cartesian().ik_bandwidth > 0 ? "+ref" : ""))
                           .c_str(),
                       armenv::sim::ActionModeName(mode),
                       mode == ActionMode::kEeDeltaCyl ? kCyl[axis] : kXyz[axis], s, 1e3 * d);
        }
      }
      std::printf("  max: %6.3f  contacts in %d of 20\n", settled, touching);
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  // --arm MJCF[:GAINS] (repeatable): more arms for the tracking figures
  std::vector<std::pair<std::string, std::string>> arms;
  std::vector<char*> rest = {argv[0]};
  bool responses = true;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--no-responses") {
      responses = false;  // the timings only (a profiler then sees only the env steps)
    } else if (a == "--csv" && i + 1 < argc) {
      g_csv = std::fopen(argv[++i], "w");
      if (!g_csv) {
        std::fprintf(stderr, "cartesian_bench: cannot write %s\n", argv[i]);
        return 1;
      }
      std::fprintf(g_csv, "arm,gains,mode,axis,step,mm\n");
    } else if (a == "--ik-bandwidth" && i + 1 < argc) {
      g_bandwidth = std::atof(argv[++i]);
    } else if (a == "--arm" && i + 1 < argc) {
      const std::string v = argv[++i];
      const size_t colon = v.find(':');
      arms.emplace_back(v.substr(0, colon), colon == std::string::npos ? "" : v.substr(colon + 1));
    } else {
      rest.push_back(argv[i]);
    }
  }
  if (responses) {
    PrintStepResponses("tuned (scripts/agents/ppo_reach_controllers.yaml)", kArm, kTuned);
    PrintCircles(Arm(kTuned));
    PrintStepResponses("the MJCF's (the paper's Table 6)", kArm, "");
    PrintCircles(Arm(""));
  }
  for (const auto& [model, gains] : arms) {
    try {
      PrintStepResponses(gains.empty() ? "the MJCF's" : gains.c_str(), model, gains);
      PrintCircles(ArmModel::Load(model, gains, BenchConfig()));
    } catch (const std::exception& e) {
      std::fprintf(stderr, "cartesian_bench: %s: %s\n", model.c_str(), e.what());
      return 1;
    }
  }
  if (g_csv) std::fclose(g_csv);
  argc = static_cast<int>(rest.size());
  argv = rest.data();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
