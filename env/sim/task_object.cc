// The object tasks' shared part (task_object.h): settings, the goal draws, Fetch's goal reward,
// the start pose, and the table and object fitted to the arm.
#include "env/sim/task_object.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>
#include <vector>

#include "base/io/text_io.h"
#include "base/mujoco/mujoco_handles.h"
#include "env/sim/random.h"

namespace armenv::sim {

const char* const kPushKeys[] = {"success_threshold", "reward",       "terminate_on_success",
                                 "goal_min_distance", "start_height", nullptr};
const char* const kPickPlaceKeys[] = {
    "success_threshold", "reward",      "terminate_on_success", "goal_min_distance",
    "air_probability",   "goal_height", "start_height",         nullptr};
const char* const kLiftKeys[] = {"success_threshold", "reward",       "terminate_on_success",
                                 "lift_height",       "start_height", nullptr};

namespace {

// the start pose's damped least squares: iterations at most, damping (m), the longest move
// per iteration (m, rad), and the residual (position m + rotation rad) it must reach
constexpr int kIkIterations = 400;
constexpr double kIkDamping = 0.01;
constexpr double kIkMaxMove = 0.05;
constexpr double kIkTolerance = 1e-6;
// penetration of the start pose into the scene that counts as touching it, m
constexpr double kTouch = 1e-9;
// the fitted scene: cube edge per gripper stroke (a 5 cm cube in the desk arm's 8 cm stroke,
// Fetch's and panda-gym's size), per stretched length without a gripper; the object region's
// half-width per stretched length (Fetch's 0.15 m on its ~0.8 m reach); the table tops tried,
// as fractions of the shoulder's height, highest first; radii probed for the reachable ring
constexpr double kCubePerStroke = 0.625;
constexpr double kCubePerLength = 1.0 / 16;
constexpr double kRegionPerLength = 0.19;
constexpr double kTableHeights[] = {0.5, 0.4, 0.3, 0.2, 0.1};
constexpr int kRadiusProbes = 100;
constexpr double kFittedDensity = 1000;  // kg/m^3 (MuJoCo's default; water)
constexpr double kTableGap = 0.001;      // m between the base and the fitted table
// the fitted table's and cube's sliding friction (wood on wood, about; MuJoCo's default is 1).
// Pushed by the gripper's closed fingers, which are longer than the cube and touch it at its
// top edge once the wrist gives (the tips trail), the cube is pressed down by the fingers'
// friction (1, with priority) as hard as it is pushed on, and more by the tilted face: it
// slides only while the table's friction times (1 + the tilt, about 0.12 rad) stays under 1,
// so at 1 it jams (docs/env.md "Grasp physics"); at 0.5 it slides once pushed with 1.14 times
// its weight. A grasp (the pads' own friction) is unchanged
constexpr double kFittedFriction = 0.5;
struct ObjectSettings {
  double success_threshold = 0;  // m; 0: the object's height
  GoalReward reward = GoalReward::kSparse;
  bool terminate_on_success = false;
  double goal_min_distance = -1;  // m; < 0: twice the object's height
  double air_probability = 0.5;
  double goal_height = 0;   // m; 0: four times the object's height
  double lift_height = 0;   // m; 0: twice the object's height
  double start_height = 0;  // m; 0: 2.5 times the object's height
};

bool Has(ObjectTaskKind kind, const char* key) {
  const char* const* keys = kind == ObjectTaskKind::kPush        ? kPushKeys
                            : kind == ObjectTaskKind::kPickPlace ? kPickPlaceKeys
                                                                 : kLiftKeys;
  for (const char* const* k = keys; *k; ++k) {
    if (std::string(*k) == key) return true;
  }
  return false;
}

ObjectSettings Read(ObjectTaskKind kind, const TaskConfig& config) {
  const TaskParamReader r(config);
  ObjectSettings s;
  // (key, value) => value > 0
  auto positive = [&](const char* key, double fallback) {
    const double v = r.Number(key, fallback);
    if (r.Find(key) && !(v > 0)) r.Fail(key, "must be > 0, got " + FormatDouble(v));
    return v;
  };
  s.success_threshold = positive("success_threshold", 0);
  const std::string reward = r.Text("reward", "sparse");
  if (!ParseGoalReward(reward, &s.reward) || s.reward == GoalReward::kTask) {
    r.Fail("reward", "must be sparse or dense, got '" + reward + "'");
  }
  s.terminate_on_success = r.Bool("terminate_on_success", false);
  s.start_height = positive("start_height", 0);
  if (Has(kind, "goal_min_distance")) {
    s.goal_min_distance = r.Number("goal_min_distance", -1);
    if (r.Find("goal_min_distance") && s.goal_min_distance < 0) {
      r.Fail("goal_min_distance", "must be >= 0, got " + FormatDouble(s.goal_min_distance));
    }
  }
  if (Has(kind, "air_probability")) {
    s.air_probability = r.Number("air_probability", 0.5);
    if (!(s.air_probability >= 0 && s.air_probability <= 1)) {
      r.Fail("air_probability", "must be in [0, 1], got " + FormatDouble(s.air_probability));
    }
    s.goal_height = positive("goal_height", 0);
  }
  if (Has(kind, "lift_height")) s.lift_height = positive("lift_height", 0);
  return s;
}

// (model, geom) => its height when upright, m (box: z edge, cylinder: height, sphere: diameter)
double GeomHeight(const mjModel* m, int g) {
  const double* size = m->geom_size + 3 * g;
  switch (m->geom_type[g]) {
    case mjGEOM_BOX:
      return 2 * size[2];
    case mjGEOM_CYLINDER:
      return 2 * size[1];
    default:
      return 2 * size[0];
  }
}

// (goal quaternion, tool quaternion) => the world-frame axis-angle turning the tool onto it
void RotationError(const double* goal, const double* tool, double* e) {
  double inv[4], q[4];
  mju_negQuat(inv, tool);
  mju_mulQuat(q, goal, inv);
  if (q[0] < 0) {
    for (double& v : q) v = -v;
  }
  mju_quat2Vel(e, q, 1.0);
}

// (model, data at some pose, site) => the site's orientation turned the shortest way so that its
// z axis points along -z world (a tool pointing down)
void DownQuat(const mjModel* m, const mjData* d, int site, double* quat) {
  const double* r = d->site_xmat + 9 * site;
  const double z[3] = {r[2], r[5], r[8]}, down[3] = {0, 0, -1};
  double axis[3];
  mju_cross(axis, z, down);
  const double s = mju_normalize3(axis), c = mju_dot3(z, down);
  double turn[4] = {1, 0, 0, 0}, tool[4];
  if (s > 1e-12) {
    mju_axisAngle2Quat(turn, axis, std::atan2(s, c));
  } else if (c < 0) {
    const double x[3] = {1, 0, 0};
    mju_axisAngle2Quat(turn, x, M_PI);
  }
  mju_mat2Quat(tool, r);
  mju_mulQuat(quat, turn, tool);
  mju_normalize4(quat);
  (void)m;
}

// (model, scratch data, site, actuated joints, gripper index, goal position, goal orientation,
// q (nu): the start in, the solution out) => the residual |position error| + |rotation error|
// of damped least squares over the arm's joints (the gripper's finger left where it is), joint
// limits held
double SolvePose(const mjModel* m, mjData* d, int site, const std::vector<ActuatedJoint>& joints,
                 int gripper, const double* pos, const double* quat, double* q) {
  const int nu = static_cast<int>(joints.size()), nv = m->nv;
  std::vector<double> jacp(3 * nv), jacr(3 * nv);
  Eigen::MatrixXd jac(6, nu);
  Eigen::VectorXd e(6);
  double residual = 0;
  // (q) => e at q, the residual
  auto error = [&]() {
    for (int k = 0; k < nu; ++k) d->qpos[joints[k].qpos_adr] = q[k];
    mj_kinematics(m, d);
    mj_comPos(m, d);
    const double* x = d->site_xpos + 3 * site;
    double tool[4], rot[3];
    mju_mat2Quat(tool, d->site_xmat + 9 * site);
    RotationError(quat, tool, rot);
    for (int i = 0; i < 3; ++i) e[i] = pos[i] - x[i], e[3 + i] = rot[i];
    residual = e.head(3).norm() + e.tail(3).norm();
  };
  for (int it = 0; it < kIkIterations; ++it) {
    error();
    if (residual < kIkTolerance) return residual;
    mj_jacSite(m, d, jacp.data(), jacr.data(), site);
    for (int k = 0; k < nu; ++k) {
      const int dof = joints[k].dof_adr;
      for (int r = 0; r < 3; ++r) {
        jac(r, k) = k == gripper ? 0.0 : jacp[r * nv + dof];
        jac(3 + r, k) = k == gripper ? 0.0 : jacr[r * nv + dof];
      }
    }
    const double n = e.norm();
    if (n > kIkMaxMove) e *= kIkMaxMove / n;
    const Eigen::MatrixXd a =
        jac * jac.transpose() + kIkDamping * kIkDamping * Eigen::MatrixXd::Identity(6, 6);
    const Eigen::VectorXd dq = jac.transpose() * a.ldlt().solve(e);
    for (int k = 0; k < nu; ++k) {
      q[k] += dq[k];
      if (joints[k].limited) q[k] = std::clamp(q[k], joints[k].range[0], joints[k].range[1]);
    }
  }
  error();
  return residual;
}

// (model, data, geom) => how far the geom reaches along world x from its centre, m
double GeomExtentX(const mjModel* m, const mjData* d, int g) {
  const double* r = d->geom_xmat + 9 * g;  // rows: world axes; columns: the geom's
  const double* size = m->geom_size + 3 * g;
  const double zx = std::abs(r[2]);
  switch (m->geom_type[g]) {
    case mjGEOM_BOX:
      return std::abs(r[0]) * size[0] + std::abs(r[1]) * size[1] + zx * size[2];
    case mjGEOM_CYLINDER:
      return zx * size[1] + std::sqrt(std::max(0.0, 1 - zx * zx)) * size[0];
    case mjGEOM_CAPSULE:
      return zx * size[1] + size[0];
    case mjGEOM_SPHERE:
      return size[0];
    default:
      return m->geom_rbound[g];
  }
}

// (model, scratch data, site, joints, gripper, base point, table top, cube, stretched length,
// the tool's down orientation) => the widest run [lo, hi] of radii along +x from the base at
// which the tool reaches, pointing down, both the cube's middle on the table and 4 cubes above
// it (pick_place's highest goals): probed at kRadiusProbes radii outward with warm starts
std::pair<double, double> ReachableRing(const mjModel* m, mjData* d, int site,
                                        const std::vector<ActuatedJoint>& joints, int gripper,
                                        const double* base, double top, double cube, double length,
                                        const double* quat) {
  std::vector<double> q(m->nu), q_high(m->nu);
  for (int k = 0; k < m->nu; ++k) q[k] = q_high[k] = m->qpos0[joints[k].qpos_adr];
  double best_lo = 0, best_hi = -1, run_lo = -1;
  for (int i = 1; i <= kRadiusProbes; ++i) {
    const double r = length * i / kRadiusProbes;
    const double low[3] = {base[0] + r, base[1], top + cube / 2};
    const double high[3] = {base[0] + r, base[1], top + cube / 2 + 4 * cube};
    const bool ok = SolvePose(m, d, site, joints, gripper, low, quat, q.data()) < 1e-4 &&
                    SolvePose(m, d, site, joints, gripper, high, quat, q_high.data()) < 1e-4;
    if (ok && run_lo < 0) run_lo = r;
    if (ok && r - run_lo > best_hi - best_lo) best_lo = run_lo, best_hi = r;
    if (!ok) run_lo = -1;
  }
  return {best_lo, best_hi};
}

class ObjectTask : public Task {
 public:
  ObjectTask(ObjectTaskKind kind, const ObjectSettings& s, const TaskConfig& config,
             const ArmPhysics& physics)
      : kind_(kind), s_(s) {
    const char* name = this->name();
    const std::string where = config.source + ": task " + name + ": ";
    if (physics.objects.size() != 1) {
      throw std::invalid_argument(
          where + "needs exactly one scene object (the one it moves), the scene has " +
          std::to_string(physics.objects.size()) +
          " (leave scene: out for a table and a cube fitted to the arm)");
    }
    const mjModel* m = physics.mj();
    const SceneBody& o = physics.objects[0];
    object_ = o;
    const double h = GeomHeight(m, o.geom_id);
    if (s_.success_threshold <= 0) s_.success_threshold = h;
    if (s_.goal_min_distance < 0) s_.goal_min_distance = 2 * h;
    if (s_.goal_height <= 0) s_.goal_height = 4 * h;
    if (s_.lift_height <= 0) s_.lift_height = 2 * h;
    if (s_.start_height <= 0) s_.start_height = 2.5 * h;
    const TaskParamReader r(config);
    // the region must leave room for a goal that far from the object
    const double dx = o.region_high[0] - o.region_low[0], dy = o.region_high[1] - o.region_low[1];
    if (kind_ != ObjectTaskKind::kLift && s_.goal_min_distance > 0 &&
        std::hypot(dx, dy) < s_.goal_min_distance) {
      const std::string message = FormatDouble(s_.goal_min_distance) +
                                  " m is more than the object's region allows (its diagonal " +
                                  FormatDouble(std::hypot(dx, dy)) + " m; scene.objects[0].region)";
      if (r.Find("goal_min_distance")) r.Fail("goal_min_distance", message);
      throw std::invalid_argument(physics.scene_source + ":" + std::to_string(o.region_line) +
                                  ": task." + name + ": the default goal_min_distance " + message);
    }
    // every goal inside the workspace box (ee_pos's; the tool must get there)
    goal_low_[0] = o.region_low[0], goal_low_[1] = o.region_low[1], goal_low_[2] = o.region_low[2];
    goal_high_[0] = o.region_high[0], goal_high_[1] = o.region_high[1];
    goal_high_[2] = o.region_high[2] + (kind_ == ObjectTaskKind::kPickPlace ? s_.goal_height
                                        : kind_ == ObjectTaskKind::kLift    ? s_.lift_height
                                                                            : 0.0);
    const double r_box = physics.reach_radius;
    for (int a = 0; a < 3; ++a) {
      if (goal_low_[a] < -r_box || goal_high_[a] > r_box) {
        const char* key = kind_ == ObjectTaskKind::kLift ? "lift_height" : "goal_height";
        const std::string message =
            std::string("the goals reach [") + FormatDoubles(goal_high_, 3, ", ") +
            ", outside the reach radius's box (+-" + FormatDouble(r_box) + " m)";
        if (a == 2 && r.Find(key)) r.Fail(key, ": " + message);
        throw std::invalid_argument(physics.scene_source + ":" + std::to_string(o.region_line) +
                                    ": task " + name + ": " + message);
      }
    }
    // the start pose: the tool above the middle of the region, pointing down
    DataPtr d = MakeData(m);
    mj_kinematics(m, d.get());
    double quat[4];
    DownQuat(m, d.get(), physics.site_id, quat);
    const double pos[3] = {0.5 * (o.region_low[0] + o.region_high[0]),
                           0.5 * (o.region_low[1] + o.region_high[1]),
                           0.5 * (o.region_low[2] + o.region_high[2]) + s_.start_height};
    start_q_.assign(physics.nu(), 0.0);
    for (int k = 0; k < physics.nu(); ++k) start_q_[k] = m->qpos0[physics.joints[k].qpos_adr];
    const double residual = SolvePose(m, d.get(), physics.site_id, physics.joints, physics.gripper,
                                      pos, quat, start_q_.data());
    if (!(residual < 1e-4)) {
      throw std::invalid_argument(
          where + "the arm cannot put its tool " + FormatDouble(s_.start_height) +
          " m above the middle of the " + "object's region pointing down (start pose [" +
          FormatDoubles(pos, 3, ", ") + "], residual " + FormatDouble(residual) +
          "; scene.objects[0].region at " + physics.scene_source + ":" +
          std::to_string(o.region_line) + ", task.start_height)");
    }
    CheckStartPose(physics, where);
  }

  const char* name() const override {
    return kind_ == ObjectTaskKind::kPush        ? "push"
           : kind_ == ObjectTaskKind::kPickPlace ? "pick_place"
                                                 : "lift";
  }
  double success_threshold() const override { return s_.success_threshold; }
  GoalDecl goal() const override {
    return {"object_pos", "target", 3, s_.success_threshold, s_.reward, s_.terminate_on_success};
  }
  int target_size() const override { return 3; }
  int target_option_size() const override { return 3; }
  bool reads_kinematics() const override { return true; }

  std::vector<FieldDecl> ObservationFields(const ArmPhysics& physics) const override {
    const double r = physics.reach_radius;
    return {{"target", "m", std::vector<double>(3, -r), std::vector<double>(3, r)}};
  }

  void StartEpisode(const ArmPhysics& physics, mjData* d, std::mt19937_64* rng,
                    const double* given_target, bool qpos_given, bool,
                    double* target) const override {
    if (!qpos_given) {
      for (int k = 0; k < physics.nu(); ++k) {
        if (k != physics.gripper) d->qpos[physics.joints[k].qpos_adr] = start_q_[k];
      }
    }
    if (given_target) {
      std::copy(given_target, given_target + 3, target);
      return;
    }
    const double* p = d->qpos + object_.qpos_adr;
    if (kind_ == ObjectTaskKind::kLift) {
      target[0] = p[0], target[1] = p[1], target[2] = p[2] + s_.lift_height;
      return;
    }
    // x, y in the region, at least goal_min_distance from the object (bounded draws)
    for (int draw = 1;; ++draw) {
      target[0] = Uniform(rng, object_.region_low[0], object_.region_high[0]);
      target[1] = Uniform(rng, object_.region_low[1], object_.region_high[1]);
      const double dx = target[0] - p[0], dy = target[1] - p[1];
      if (dx * dx + dy * dy >= s_.goal_min_distance * s_.goal_min_distance ||
          draw >= kMaxGoalDraws) {
        break;
      }
    }
    target[2] = p[2];
    // pick_place: in the air with probability air_probability (Fetch's target_in_the_air)
    if (kind_ == ObjectTaskKind::kPickPlace && Uniform01(rng) < s_.air_probability) {
      target[2] += Uniform(rng, 0.0, s_.goal_height);
    }
  }

  TaskOutcome Evaluate(const ArmPhysics&, const mjData* d, const double*,
                       const double* target) const override {
    // the observed object_pos (Env::Observe writes xpos) against the observed target
    const double* achieved = d->xpos + 3 * object_.body_id;
    TaskOutcome out;
    out.reward = GoalRewardValue(s_.reward, s_.success_threshold, achieved, target, 3);
    out.success = GoalDistance(achieved, target, 3) < s_.success_threshold;
    out.terminated = out.success && s_.terminate_on_success;
    return out;
  }

 private:
  // (physics, message prefix) => throws when the start pose, with the object in the middle of
  // its region, has the arm touching the table, an obstacle or the object (every geom colliding
  // with every other, as ArmModel's reset check)
  void CheckStartPose(const ArmPhysics& physics, const std::string& where) const {
    const mjModel* m = physics.mj();
    ModelPtr probe(mj_copyModel(nullptr, m));
    if (!probe) throw MujocoError("task: MuJoCo could not copy the model");
    probe->opt.collision = mjCOL_ALL;
    probe->opt.disableflags &= ~mjDSBL_CONTACT;
    for (int g = 0; g < probe->ngeom; ++g) {
      probe->geom_contype[g] = probe->geom_conaffinity[g] = 1;
      probe->geom_margin[g] = 0;
    }
    DataPtr data = MakeData(probe.get());
    mjData* d = data.get();
    for (int k = 0; k < physics.nu(); ++k) d->qpos[physics.joints[k].qpos_adr] = start_q_[k];
    double* q = d->qpos + object_.qpos_adr;
    for (int a = 0; a < 3; ++a) q[a] = 0.5 * (object_.region_low[a] + object_.region_high[a]);
    mj_fwdPosition(probe.get(), d);
    for (int c = 0; c < d->ncon; ++c) {
      const mjContact& con = d->contact[c];
      if (con.dist >= -kTouch) continue;
      const bool s1 = physics.scene_geom[con.geom1], s2 = physics.scene_geom[con.geom2];
      if (s1 == s2) continue;  // the arm in itself, or the scene in itself
      const int arm = s1 ? con.geom2 : con.geom1, scene = s1 ? con.geom1 : con.geom2;
      if (m->body_weldid[m->geom_bodyid[arm]] == 0) continue;  // the arm's base
      const char* a = mj_id2name(m, mjOBJ_BODY, m->geom_bodyid[arm]);
      const char* b = mj_id2name(m, mjOBJ_GEOM, scene);
      throw std::invalid_argument(where + "at its start pose (tool " +
                                  FormatDouble(s_.start_height) +
                                  " m above the object's region, pointing down) the arm's body '" +
                                  (a ? a : "?") + "' touches the scene's '" + (b ? b : "?") +
                                  "' (scene.objects[0].region at " + physics.scene_source + ":" +
                                  std::to_string(object_.region_line) + ", task.start_height)");
    }
  }

  ObjectTaskKind kind_;
  ObjectSettings s_;
  SceneBody object_;
  std::vector<double> start_q_;  // (nu) the arm's start pose (the gripper's entry unused)
  double goal_low_[3] = {0, 0, 0}, goal_high_[3] = {0, 0, 0};
};

}  // namespace

void CheckObjectTask(ObjectTaskKind kind, const TaskConfig& config) { (void)Read(kind, config); }

std::unique_ptr<const Task> MakeObjectTask(ObjectTaskKind kind, const TaskConfig& config,
                                           const ArmPhysics& physics) {
  return std::make_unique<ObjectTask>(kind, Read(kind, config), config, physics);
}

std::string WriteObjectTask(ObjectTaskKind kind, const TaskConfig& config) {
  const ObjectSettings s = Read(kind, config);
  const TaskParamReader r(config);
  std::string out = std::string("  reward: ") + GoalRewardName(s.reward) + "\n";
  // (key, value) => its line when given (the defaults depend on the object)
  auto given = [&](const char* key, double v) {
    if (r.Find(key)) out += std::string("  ") + key + ": " + FormatDouble(v) + "\n";
  };
  given("success_threshold", s.success_threshold);
  if (s.terminate_on_success) out += "  terminate_on_success: true\n";
  given("start_height", s.start_height);
  if (Has(kind, "goal_min_distance")) given("goal_min_distance", s.goal_min_distance);
  if (Has(kind, "air_probability")) {
    out += "  air_probability: " + FormatDouble(s.air_probability) + "\n";
    given("goal_height", s.goal_height);
  }
  if (Has(kind, "lift_height")) given("lift_height", s.lift_height);
  return out;
}

void RecommendObjectTask(EnvConfig* c) {
  c->control_period = 0.04;
  c->max_episode_steps = 0;  // sized to the arm by FitObjectScene
  c->gravity_compensation = true;
  c->cartesian.hold_orientation = true;
  // the IK reference model on an arm whose PID alone is slow (the paper arm's heavy tool swings
  // into the cube without it), fitted when the arm is loaded
  c->cartesian.ik_bandwidth = kFitIkBandwidth;
  c->cartesian.given = true;
}

void FitObjectScene(EnvConfig* c, const mjModel* m, const std::string& xml_name) {
  const int site = mj_name2id(m, mjOBJ_SITE, c->site.c_str());
  if (site < 0 || m->nu < 2) return;  // the arm's own checks name what is missing
  if (c->max_episode_steps == 0) c->max_episode_steps = FittedGoalEpisodeSteps(m, site);
  if (!c->scene.empty()) return;
  const std::string where =
      xml_name + ": task " + c->task.name + ": cannot fit a table and an object to the arm: ";
  // the actuated joints and the gripper's finger (a slide another joint follows)
  std::vector<ActuatedJoint> joints(m->nu);
  for (int a = 0; a < m->nu; ++a) {
    const int j = m->actuator_trnid[2 * a];
    if (j < 0 || j >= m->njnt) return;
    joints[a].joint_id = j;
    joints[a].qpos_adr = m->jnt_qposadr[j];
    joints[a].dof_adr = m->jnt_dofadr[j];
    joints[a].limited = m->jnt_limited[j] != 0;
    joints[a].range[0] = m->jnt_range[2 * j];
    joints[a].range[1] = m->jnt_range[2 * j + 1];
  }
  int gripper = -1;
  for (int e = 0; e < m->neq; ++e) {
    if (m->eq_type[e] != mjEQ_JOINT || m->eq_obj2id[e] < 0) continue;
    for (int k = 0; k < m->nu; ++k) {
      if (joints[k].joint_id == m->eq_obj2id[e] && m->jnt_type[joints[k].joint_id] == mjJNT_SLIDE)
        gripper = k;
    }
  }
  DataPtr data = MakeData(m);
  mjData* d = data.get();
  mj_kinematics(m, d);
  const double* base = d->xanchor + 3 * joints[0].joint_id;
  const double* shoulder = d->xanchor + 3 * joints[gripper == 1 ? 2 : 1].joint_id;
  const double* tool = d->site_xpos + 3 * site;
  double rel[3];
  mju_sub3(rel, tool, shoulder);
  const double length = mju_norm3(rel);
  double u[2] = {tool[0] - base[0], tool[1] - base[1]};
  const double un = std::hypot(u[0], u[1]);
  if (!(un > 1e-9) || std::abs(u[1]) > 1e-6 * un || u[0] < 0) {
    throw std::invalid_argument(where +
                                "its tool at qpos0 does not point out along +x from the "
                                "base (give a scene:)");
  }
  const double stroke =
      gripper >= 0 ? 2 * (joints[gripper].range[1] - joints[gripper].range[0]) : 0.0;
  const double cube = gripper >= 0 ? kCubePerStroke * stroke : kCubePerLength * length;
  // how far the base's fixed geoms stand out along +x (their boxes' extent, m)
  double base_extent = 0;
  for (int g = 0; g < m->ngeom; ++g) {
    if (m->body_weldid[m->geom_bodyid[g]] != 0) continue;
    if (m->geom_contype[g] == 0 && m->geom_conaffinity[g] == 0) continue;
    base_extent = std::max(base_extent, d->geom_xpos[3 * g] - base[0] + GeomExtentX(m, d, g));
  }
  // the table's height: the highest of kTableHeights (fractions of the shoulder's) under which
  // the tool reaches a ring wide enough for the object's region pointing down, else the one
  // with the widest ring
  double quat[4];
  DownQuat(m, d, site, quat);
  double top = 0, lo = 0, hi = -1;
  for (double fraction : kTableHeights) {
    const double t = fraction * shoulder[2];
    const auto [ring_lo, ring_hi] =
        ReachableRing(m, d, site, joints, gripper, base, t, cube, length, quat);
    const double l = std::max(ring_lo, base_extent + cube) + cube, h = ring_hi - cube;
    if (h - l > hi - lo) top = t, lo = l, hi = h;
    if (hi - lo >= 2 * kRegionPerLength * length) break;
  }
  if (!(hi > lo + 2 * cube)) {
    throw std::invalid_argument(where +
                                "its tool does not reach down to a table pointing down (give a "
                                "scene:)");
  }
  const double centre = 0.5 * (lo + hi);
  double half = std::min(kRegionPerLength * length, 0.5 * (hi - lo));
  while (std::hypot(centre + half, half) > hi && half > cube) half *= 0.95;
  SceneConfig& s = c->scene;
  s.source = xml_name + " (fitted)";
  s.table.given = true;
  // the table reaches back to the base (kTableGap short of it): a gap between them would
  // take a cube pushed past its region, and one wedged in it is thrown out by the contacts
  const double near = base_extent + kTableGap;
  const double far = centre + half + 1.5 * cube;
  s.table.size[0] = far - near;
  s.table.size[1] = 2 * (half + 1.5 * cube);
  s.table.position[0] = base[0] + 0.5 * (near + far);
  s.table.position[1] = base[1];
  s.table.height = top;
  s.table.friction = kFittedFriction;
  SceneObject o;
  o.name = "cube";
  o.solid.shape = SceneShape::kBox;
  o.solid.size = {cube, cube, cube};
  o.density = kFittedDensity;
  o.solid.friction = kFittedFriction;
  o.low[0] = base[0] + centre - half, o.high[0] = base[0] + centre + half;
  o.low[1] = base[1] - half, o.high[1] = base[1] + half;
  o.low[2] = o.high[2] = top + cube / 2 + kSceneDropClearance;
  s.objects.push_back(o);
}

}  // namespace armenv::sim
