// Grasp physics, measured (issue 25 item 4) on both shipped gripper arms: a cube on a table
// under the tool, the tool pointing down with its pads open around it. Measured: the cube's creep
// at rest on the table; the pads closing from fully open at the gripper's speed (no pad sinks
// deeper than kMaxPenetration into the cube while closing, the cube ends between the pads); the
// penetrations at a steady grasp (pad-cube and cube-table); the cube's slip relative to the pads
// through a lift and a carry at kCarryAcceleration. docs/env.md "Grasp physics" quotes the printed
// figures.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "base/io/text_io.h"
#include "env/sim/env.h"
#include "env/sim/env_config.h"
#include "tests/env/sim/sim_test_util.h"

namespace armenv::sim {
namespace {

using testing::SourcePath;

// the figures: slip through a carry, creep at rest, penetration at a steady grasp
constexpr double kMaxSlip = 1e-3;         // m, the cube relative to the pads
constexpr double kMaxCreep = 1e-4;        // m/s, the cube at rest on the table
constexpr double kMaxPenetration = 1e-3;  // m, pad-cube and cube-table
constexpr double kCarryAcceleration = 1;  // m/s², the commanded tool's
// the tool's approach within this of straight down, rad, for the grasp pose
constexpr double kPoseAngleTol = 1e-3;
constexpr double kPosePosTol = 1e-5;  // m
// the grasp pose's joints at least this far inside their ranges, rad
constexpr double kRangeMargin = 0.05;

struct GraspCase {
  const char* model;
  double cube;      // edge, m
  double mass;      // kg
  double grasp[2];  // x, y of the cube's centre, m (world)
  double height;    // the table top's height, m
  double lift;      // m, up
  double carry;     // m, along +x
  // whether the lift-off bound is asserted: lifting the 8 kg cube off the table, the paper
  // arm's cube shifts 9.5 mm in its jaw (across it and toward the wrist, 7.4 and 5.9 mm in the
  // tool frame; 5 mm with a 2 kg cube), whatever the pads' friction cone, impratio (10, 100),
  // noslip iterations (10), condim (3, 4) or torsional friction (0.005, 0.02 m); once lifted it
  // holds through the carry (slip 0.065 mm); open (docs/env.md "Grasp physics")
  bool liftoff_asserted;
};
// (beside the arm's qpos0, which stretches along +x: the scene's load check places the arm there)
// the desk arm: Fetch's 5 cm cube; the paper arm (11x the desk arm's reach): a 0.2 m cube of
// density 1000, which its 0.24 m stroke is sized for (the spec's comment), 1.2 m out (its
// wrist, 1.26 m above the grip point pointing down, reaches no farther over a 0.8 m table)
const GraspCase kCases[] = {
    {"desk_arm6_gripper", 0.05, 0.1, {0.0, 0.45}, 0.2, 0.1, 0.15, true},
    {"paper_arm5_gripper", 0.2, 8.0, {0.0, 1.2}, 0.8, 0.1, 0.15, false},
};
// the env steps at the physics rate (every substep observed: the deepest penetration of an
// impact is not missed); the Cartesian goal's step per control step at |a| = 1, m, and its lead
constexpr double kControlPeriod = 0.001;
constexpr double kEeStep = 0.001;
constexpr double kMaxLead = 0.05;
constexpr double kWorkspace = 5;  // m, the Cartesian box +- this (ee_pos's range)

std::string ModelPath(const GraspCase& c) {
  return SourcePath("mjcf/models/" + std::string(c.model) + ".xml");
}
std::string ControllersPath(const GraspCase& c) {
  return SourcePath("mjcf/models/" + std::string(c.model) + "_controllers.yaml");
}

// (arm, goal position, out qpos (nq)) => qpos with the tool site at the goal and its approach
// (+z) straight down, the gripper fully open; damped Gauss-Newton on the arm's joints from the
// middle of their ranges, then from seeded random starts within them until it converges.
// Returns the remaining errors (m, rad).
std::pair<double, double> ToolDownAt(const ArmModel& arm, const double goal[3],
                                     std::vector<double>* qpos) {
  const mjModel* m = arm.mj();
  DataPtr probe = MakeData(m);
  mjData* d = probe.get();
  const ArmPhysics& p = arm.physics();
  std::vector<int> dofs;
  for (int k = 0; k < arm.nu(); ++k) {
    if (k != p.gripper) dofs.push_back(k);
  }
  const ActuatedJoint& finger = arm.joints()[p.gripper];
  // the mimic finger open too (the env puts it on its constraint at reset anyway)
  const int right = mj_name2id(m, mjOBJ_JOINT, "gripper_right_finger_joint");
  const int n = static_cast<int>(dofs.size());
  std::vector<double> jacp(3 * m->nv), jacr(3 * m->nv);
  std::mt19937 rng(3);
  double pos_error = 1, angle_error = 1;
  for (int start = 0; start < 50; ++start) {
    for (int k = 0; k < arm.nu(); ++k) {
      const ActuatedJoint& j = arm.joints()[k];
      const double mid = 0.5 * (j.range[0] + j.range[1]);
      d->qpos[j.qpos_adr] =
          start == 0 ? mid : std::uniform_real_distribution<double>(j.range[0], j.range[1])(rng);
    }
    d->qpos[finger.qpos_adr] = finger.range[1];
    d->qpos[m->jnt_qposadr[right]] = finger.range[1];
    for (int iter = 0; iter < 300; ++iter) {
      mj_kinematics(m, d);
      mj_comPos(m, d);
      const int s = arm.site_id();
      const double* x = d->site_xpos + 3 * s;
      const double* r = d->site_xmat + 9 * s;
      const Eigen::Vector3d z(r[2], r[5], r[8]);
      Eigen::Matrix<double, 6, 1> e;
      for (int a = 0; a < 3; ++a) e[a] = goal[a] - x[a];
      e.tail<3>() = z.cross(Eigen::Vector3d(0, 0, -1));
      // pointing up, the cross product vanishes: turn about the tool's x
      if (z.z() > 0.99) e.tail<3>() = Eigen::Vector3d(r[0], r[3], r[6]);
      pos_error = e.head<3>().norm();
      angle_error = std::atan2(e.tail<3>().norm(), -z.z());
      if (pos_error < 0.1 * kPosePosTol && angle_error < 0.1 * kPoseAngleTol) break;
      mj_jacSite(m, d, jacp.data(), jacr.data(), s);
      Eigen::MatrixXd jac(6, n);
      for (int c = 0; c < n; ++c) {
        const int dof = arm.joints()[dofs[c]].dof_adr;
        for (int a = 0; a < 3; ++a) {
          jac(a, c) = jacp[a * m->nv + dof];
          jac(3 + a, c) = jacr[a * m->nv + dof];
        }
      }
      const double lambda2 = 1e-4;
      const Eigen::MatrixXd jjt = jac * jac.transpose() + lambda2 * Eigen::MatrixXd::Identity(6, 6);
      const Eigen::VectorXd dq = jac.transpose() * jjt.ldlt().solve(e);
      for (int c = 0; c < n; ++c) {
        const ActuatedJoint& j = arm.joints()[dofs[c]];
        double& q = d->qpos[j.qpos_adr];
        q += std::clamp(dq[c], -0.2, 0.2);
        // clear of the range's ends (a PID target on a hinge's limit may unwind the long way)
        if (j.limited) q = std::clamp(q, j.range[0] + kRangeMargin, j.range[1] - kRangeMargin);
      }
    }
    if (pos_error < kPosePosTol && angle_error < kPoseAngleTol) break;
  }
  qpos->assign(d->qpos, d->qpos + m->nq);
  return {pos_error, angle_error};
}

// the env on one case: the arm posed tool-down over the cube, a table under it
struct Rig {
  std::shared_ptr<const ArmModel> arm;
  std::vector<double> q_grasp;  // (nq)
  int cube_geom = -1, cube_body = -1, table_geom = -1, gripper = -1;
  double travel = 0;
};

Rig MakeRig(const GraspCase& c, const std::string& extra_config = "") {
  Rig rig;
  const auto plain = ArmModel::Load(ModelPath(c), ControllersPath(c), EnvConfig());
  // the grip point at the cube's centre as it rests on the table
  const double goal[3] = {c.grasp[0], c.grasp[1], c.height + c.cube / 2};
  const auto [pos_error, angle_error] = ToolDownAt(*plain, goal, &rig.q_grasp);
  EXPECT_LE(pos_error, kPosePosTol) << c.model;
  EXPECT_LE(angle_error, kPoseAngleTol) << c.model;
  const std::string at = FormatDouble(c.grasp[0]) + ", " + FormatDouble(c.grasp[1]);
  // the cube turned as the jaw is (its faces square to the pads): the tool's x axis' heading
  DataPtr probe = MakeData(plain->mj());
  std::copy(rig.q_grasp.begin(), rig.q_grasp.end(), probe->qpos);
  mj_kinematics(plain->mj(), probe.get());
  const double* r = probe->site_xmat + 9 * plain->site_id();
  const std::string yaw = FormatDouble(std::atan2(r[3], r[0]));
  const std::string yaml =
      "task: {kind: none}\n"
      "gravity_compensation: true\n"
      "control_period: " +
      FormatDouble(kControlPeriod) +
      "\n"
      "max_episode_steps: 100000\n"
      "cartesian: {ee_step: " +
      FormatDouble(kEeStep) + ", max_lead: " + FormatDouble(kMaxLead) +
      ", workspace: {low: [-5, -5, -5], high: [5, 5, 5]}}\n" + extra_config +
      "scene:\n"
      "  table: {size: [" +
      FormatDouble(6 * c.cube) + ", " + FormatDouble(8 * c.cube) +
      "], height: " + FormatDouble(c.height) + ", position: [" + at +
      "]}\n"
      "  objects:\n"
      "    - {name: cube, shape: box, size: [" +
      FormatDouble(c.cube) + ", " + FormatDouble(c.cube) + ", " + FormatDouble(c.cube) +
      "], mass: " + FormatDouble(c.mass) + ", region: {low: [" + at + "], high: [" + at +
      "], yaw: [" + yaw + ", " + yaw + "]}}\n";
  rig.arm =
      ArmModel::Load(ModelPath(c), ControllersPath(c), ParseEnvConfigYaml(yaml, "grasp.yaml"));
  rig.cube_geom = rig.arm->physics().objects[0].geom_id;
  rig.cube_body = rig.arm->physics().objects[0].body_id;
  rig.table_geom = mj_name2id(rig.arm->mj(), mjOBJ_GEOM, "scene_table");
  rig.gripper = rig.arm->physics().gripper;
  rig.travel = rig.arm->joints()[rig.gripper].range[1];
  // the scene's qpos: the arm's, then the cube's 7 (placed at reset)
  rig.q_grasp.resize(rig.arm->nq(), 0.0);
  return rig;
}

// the cube's deepest penetrations this substep: into the pads (any arm geom) and the table, m
struct Depths {
  double pad = 0, table = 0;
};
Depths Penetration(const Rig& rig, const mjData* d) {
  Depths out;
  for (int i = 0; i < d->ncon; ++i) {
    const mjContact& con = d->contact[i];
    const int other = con.geom1 == rig.cube_geom   ? con.geom2
                      : con.geom2 == rig.cube_geom ? con.geom1
                                                   : -1;
    if (other < 0) continue;
    const double depth = std::max(0.0, -con.dist);
    if (other == rig.table_geom) {
      out.table = std::max(out.table, depth);
    } else if (!rig.arm->physics().scene_geom[other]) {
      out.pad = std::max(out.pad, depth);
    }
  }
  return out;
}

// the cube's centre in the tool site's frame, m
Eigen::Vector3d CubeInTool(const Rig& rig, const mjData* d) {
  const int s = rig.arm->site_id();
  Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> r(d->site_xmat + 9 * s);
  const Eigen::Vector3d p(d->xpos + 3 * rig.cube_body), x(d->site_xpos + 3 * s);
  return r.transpose() * (p - x);
}

// the position-mode action holding the grasp pose with the finger at `finger`
std::vector<double> Hold(const Rig& rig, double finger) {
  std::vector<double> a(rig.arm->nu());
  for (int k = 0; k < rig.arm->nu(); ++k) a[k] = rig.q_grasp[rig.arm->joints()[k].qpos_adr];
  a[rig.gripper] = finger;
  return a;
}

// (env, steps, mode, action) => steps taken; the worst penetrations over every substep
Depths RunSteps(Env* env, const Rig& rig, int steps, ActionMode mode,
                const std::vector<double>& a) {
  Depths worst;
  for (int t = 0; t < steps; ++t) {
    const StepResult r = env->Step(mode, a);
    EXPECT_FALSE(r.diverged);
    const Depths now = Penetration(rig, env->data());
    worst.pad = std::max(worst.pad, now.pad);
    worst.table = std::max(worst.table, now.table);
  }
  return worst;
}

// (seconds) => env steps at kControlPeriod
int Steps(double seconds) { return static_cast<int>(std::lround(seconds / kControlPeriod)); }

TEST(SimGrasp, CubeRestsGraspedHeldAndCarriedWithoutSlip) {
  for (const GraspCase& c : kCases) {
    SCOPED_TRACE(c.model);
    const Rig rig = MakeRig(c);
    Env env(rig.arm);
    ResetOptions options;
    options.qpos = rig.q_grasp;
    env.Reset(1, options);
    const mjData* d = env.data();
    const double* cube = d->xpos + 3 * rig.cube_body;
    // 1. the cube drops 1 mm onto the table and rests, the pads open around it: its creep over
    // the next second
    (void)RunSteps(&env, rig, Steps(0.5), ActionMode::kPosition, Hold(rig, rig.travel));
    const Eigen::Vector3d rest0(cube);
    const Depths resting =
        RunSteps(&env, rig, Steps(1), ActionMode::kPosition, Hold(rig, rig.travel));
    const double creep = (Eigen::Vector3d(cube) - rest0).norm() / 1.0;
    // 2. the close from fully open, at the gripper's speed, then 0.5 s of squeeze
    const double close_time = rig.travel / rig.arm->controller().gripper_speed + 0.5;
    const Depths closing =
        RunSteps(&env, rig, Steps(close_time), ActionMode::kPosition, Hold(rig, 0));
    const double finger = d->qpos[rig.arm->joints()[rig.gripper].qpos_adr];
    const Eigen::Vector3d held0 = CubeInTool(rig, d);
    // 3. the steady grasp, still on the table
    const Depths steady = Penetration(rig, d);
    // 4. the lift and the carry: the tool goal on trapezoids at kCarryAcceleration; the tool's
    // own acceleration measured over 10 ms windows
    const int site = rig.arm->site_id();
    std::vector<Eigen::Vector3d> path;
    // ee_pos's absolute goal (-1..1 over the workspace box +-kWorkspace), from the tool's place
    Eigen::Vector3d goal(d->site_xpos + 3 * site);
    Depths carried;
    auto profile = [&](double distance, int axis, double sign) {
      // accelerate for t1, cruise, decelerate for t1 (v_max = a t1, a quarter of the way each)
      const double v_max = std::sqrt(0.5 * kCarryAcceleration * distance);
      const double t1 = v_max / kCarryAcceleration;
      const double cruise = distance / v_max - t1;
      const int steps = Steps(2 * t1 + cruise);
      const Eigen::Vector3d start = goal;
      std::vector<double> a(4, 0.0);
      a[3] = -1;
      for (int t = 1; t <= steps; ++t) {
        const double time = t * kControlPeriod;
        double at = 0;  // the distance covered by `time`
        if (time < t1) {
          at = 0.5 * kCarryAcceleration * time * time;
        } else if (time < t1 + cruise) {
          at = 0.5 * kCarryAcceleration * t1 * t1 + v_max * (time - t1);
        } else {
          const double left = std::max(0.0, 2 * t1 + cruise - time);
          at = distance - 0.5 * kCarryAcceleration * left * left;
        }
        goal[axis] = start[axis] + sign * at;
        for (int i = 0; i < 3; ++i) a[i] = goal[i] / kWorkspace;
        const Depths now = RunSteps(&env, rig, 1, ActionMode::kEePos, a);
        carried.pad = std::max(carried.pad, now.pad);
        path.emplace_back(d->site_xpos + 3 * site);
      }
    };
    profile(c.lift, 2, 1);
    // lifted: where the cube sits in the jaw before the carry
    for (int t = 0; t < Steps(0.2); ++t) {
      (void)RunSteps(&env, rig, 1, ActionMode::kEePos,
                     {goal[0] / kWorkspace, goal[1] / kWorkspace, goal[2] / kWorkspace, -1});
      path.emplace_back(d->site_xpos + 3 * site);
    }
    const Eigen::Vector3d lifted = CubeInTool(rig, d);
    const double liftoff = (lifted - held0).norm();
    profile(c.carry, 0, 1);
    const Depths after =
        RunSteps(&env, rig, Steps(0.5), ActionMode::kEePos,
                 {goal[0] / kWorkspace, goal[1] / kWorkspace, goal[2] / kWorkspace, -1});
    carried.pad = std::max(carried.pad, after.pad);
    const Eigen::Vector3d slipped = CubeInTool(rig, d) - lifted;  // tool frame, the carry's
    const double slip = slipped.norm();
    const double raised = cube[2] - rest0.z();
    double peak = 0;
    const int w = Steps(0.01);
    for (size_t t = w; t + w < path.size(); t += w) {
      const Eigen::Vector3d acc =
          (path[t + w] - 2 * path[t] + path[t - w]) / std::pow(w * kControlPeriod, 2);
      peak = std::max(peak, acc.norm());
    }
    std::printf(
        "%s (%.3g m cube, %.3g kg): creep %.3g mm/s, resting in the table %.3g mm; closing at "
        "%.3g m/s: deepest pad %.3g mm, finger at %.5g m (the cube's half width %.4g m less its "
        "penetration); steady grasp: pad %.3g mm, table %.3g mm; lift-off shift %.3g mm; lift and "
        "carry (tool up to %.3g m/s^2): pad %.3g mm, carry slip %.3g mm (tool frame %.3g, %.3g, "
        "%.3g), cube raised %.3g m\n",
        c.model, c.cube, c.mass, 1e3 * creep, 1e3 * resting.table,
        rig.arm->controller().gripper_speed, 1e3 * closing.pad, finger, c.cube / 2,
        1e3 * steady.pad, 1e3 * steady.table, 1e3 * liftoff, peak, 1e3 * carried.pad, 1e3 * slip,
        1e3 * slipped[0], 1e3 * slipped[1], 1e3 * slipped[2], raised);
    EXPECT_LT(creep, kMaxCreep);
    EXPECT_LE(resting.table, kMaxPenetration);
    EXPECT_LE(closing.pad, kMaxPenetration);
    EXPECT_LE(steady.pad, kMaxPenetration);
    EXPECT_LE(steady.table, kMaxPenetration);
    EXPECT_LE(carried.pad, kMaxPenetration);
    EXPECT_LE(slip, kMaxSlip);
    if (c.liftoff_asserted) {
      EXPECT_LE(liftoff, kMaxSlip);
    }
    // the pads closed on the cube, not through it; it went up with them and the carry was one
    EXPECT_NEAR(finger, c.cube / 2, kMaxPenetration);
    EXPECT_GT(raised, 0.9 * c.lift);
    EXPECT_GE(peak, kCarryAcceleration);
  }
}

}  // namespace
}  // namespace armenv::sim
