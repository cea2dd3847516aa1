// Task "reach": bring the end-effector site to a target point.
//
// Target: the site's position at a joint configuration drawn uniformly (limited joints in their
// range, unlimited hinges in [-pi, pi), slides at qpos0), so every target is reachable by
// construction; with collision_free_targets a configuration with contacts is drawn again (at
// most kMaxTargetDraws times, then the last one is used; the scene's objects' contacts do not
// count, the table's and obstacles' do). A reset may give the target (3
// values, m). Reward (`reward: task`, the default) -|site - target| - control_cost_weight *
// ControlCost (+ success_reward on the step that succeeds); success within success_threshold m,
// which ends the episode when terminate_on_success. A goal task (Task::goal): the achieved goal
// is the observation field ee_pos, the desired one target; with `reward: sparse` or `dense` the
// reward is GoalRewardValue of the two as observed after the step and nothing else (Fetch's
// convention: no control cost, success_reward and observe_offset refused, and the env refuses
// a progress term), so a client relabelling goals recomputes it bit for bit.
//
//   task: {kind: reach, success_threshold: 0.05, terminate_on_success: true,
//          collision_free_targets: false, success_reward: 0, observe_offset: false,
//          reward: task}
#include <cmath>

#include "base/io/text_io.h"
#include "env/sim/random.h"
#include "env/sim/task.h"

namespace armenv::sim {
namespace {

// collision_free_targets: configurations drawn per target at most (then the last one is used)
constexpr int kMaxTargetDraws = 100;

// the reach task's own keys, read and checked
struct ReachSettings {
  double success_threshold = 0.05;   // m
  bool terminate_on_success = true;  // success ends the episode (terminated, discount 0)
  // the random joint configuration a target is drawn from is drawn again (up to
  // kMaxTargetDraws times) while it has contacts (MuJoCo's collision detection: the arm in
  // itself or its base), so every target has a contact-free configuration that reaches it; off
  // by default: targets as drawn before the option existed
  bool collision_free_targets = false;
  double success_reward = 0;  // added to the reward of the step that succeeds
  // observe target - ee_pos as the field "target_rel_pos" (after "target"): the offset a policy
  // acts on, as robosuite's relative observations and the scene's object_rel_pos give; off by
  // default (the observation as before), on in the recommended config
  bool observe_offset = false;
  double control_cost_weight = 1e-3;  // TaskConfig's (shared)
  // task (the shaped reward above), sparse or dense (GoalRewardValue over ee_pos and target)
  GoalReward reward = GoalReward::kTask;
  // the fraction of each joint's range around qpos0 a target's joint configuration is drawn
  // from, in (0, 1]: 1 = the whole range (the targets as before the key existed); smaller, the
  // targets lie near the start pose (FetchReach's goals are within 0.15 m of the gripper's
  // start); randomize's target_region multiplies it
  double target_region = 1;
};

constexpr const char* kReachKeys[] = {"success_threshold",      "terminate_on_success",
                                      "collision_free_targets", "success_reward",
                                      "observe_offset",         "reward",
                                      "target_region",          nullptr};

// (config) => its reach settings; throws naming source, line and key
ReachSettings ReadReach(const TaskConfig& config) {
  const TaskParamReader r(config);
  ReachSettings s;
  s.success_threshold = r.Number("success_threshold", s.success_threshold);
  if (s.success_threshold < 0) {
    r.Fail("success_threshold", "must be >= 0, got " + FormatDouble(s.success_threshold));
  }
  s.terminate_on_success = r.Bool("terminate_on_success", s.terminate_on_success);
  s.collision_free_targets = r.Bool("collision_free_targets", s.collision_free_targets);
  s.success_reward = r.Number("success_reward", s.success_reward);
  s.observe_offset = r.Bool("observe_offset", s.observe_offset);
  s.target_region = r.Number("target_region", s.target_region);
  if (!(s.target_region > 0 && s.target_region <= 1)) {
    r.Fail("target_region", "must be in (0, 1], got " + FormatDouble(s.target_region));
  }
  s.control_cost_weight = config.control_cost_weight;
  s.reward = ReadGoalReward(config);
  if (s.reward != GoalReward::kTask) {
    // a goal reward is the goal distance's alone: nothing a relabelled goal cannot recompute
    const std::string why =
        std::string(" with the ") + GoalRewardName(s.reward) + " goal reward (task.reward): ";
    if (s.success_reward != 0) {
      r.Fail("success_reward",
             FormatDouble(s.success_reward) + why +
                 "a goal reward is 0 / -1 (sparse) or -distance (dense) and nothing else; "
                 "remove the key or use reward: task");
    }
    if (s.observe_offset) {
      r.Fail("observe_offset",
             std::string("true") + why +
                 "target_rel_pos is computed from the desired goal, which a goal env's "
                 "relabelling replaces (the goal is observed as desired_goal); remove the key or "
                 "use reward: task");
    }
  }
  return s;
}

// (physics, data after collision detection) => its contacts, without those of the scene's
// objects: they are placed after the target is drawn, so where they stand at qpos0 says nothing
// (the table and obstacles count like the arm itself)
int CountArmContacts(const ArmPhysics& physics, const mjData* d) {
  if (physics.objects.empty()) return d->ncon;
  int n = 0;
  for (int c = 0; c < d->ncon; ++c) {
    bool object = false;
    for (const SceneBody& b : physics.objects) {
      object |= d->contact[c].geom1 == b.geom_id || d->contact[c].geom2 == b.geom_id;
    }
    n += object ? 0 : 1;
  }
  return n;
}

class ReachTask : public Task {
 public:
  explicit ReachTask(const ReachSettings& config) : config_(config) {}

  const char* name() const override { return "reach"; }
  double success_threshold() const override { return config_.success_threshold; }
  GoalDecl goal() const override {
    GoalDecl g;
    g.achieved = "ee_pos";
    g.desired = "target";
    g.size = 3;
    g.threshold = config_.success_threshold;
    g.reward = config_.reward;
    g.terminates = config_.terminate_on_success;
    return g;
  }
  int target_size() const override { return 3; }
  int target_option_size() const override { return 3; }
  bool reads_kinematics() const override { return true; }

  std::vector<FieldDecl> ObservationFields(const ArmPhysics& physics) const override {
    const double r = physics.reach_radius;
    return {{"target", "m", std::vector<double>(3, -r), std::vector<double>(3, r)}};
  }

  std::vector<FieldDecl> StateFields(const ArmPhysics& physics) const override {
    if (!config_.observe_offset) return {};
    // target and tool both lie within the reach radius
    const double r = 2 * physics.reach_radius;
    return {{"target_rel_pos", "m", std::vector<double>(3, -r), std::vector<double>(3, r)}};
  }

  void ObserveState(const ArmPhysics& physics, const mjData* d, const double* target,
                    double* out) const override {
    if (!config_.observe_offset) return;
    const double* p = d->site_xpos + 3 * physics.site_id;
    for (int i = 0; i < 3; ++i) out[i] = target[i] - p[i];
  }

  void InitialiseEpisode(const ArmPhysics& physics, mjData* d, std::mt19937_64* rng,
                         const double* given_target, double* target) const override {
    InitialiseEpisodeIn(physics, d, rng, given_target, 1.0, target);
  }

  void InitialiseEpisodeIn(const ArmPhysics& physics, mjData* d, std::mt19937_64* rng,
                           const double* given_target, double region,
                           double* target) const override {
    if (given_target) {
      std::copy(given_target, given_target + 3, target);
      return;
    }
    region *= config_.target_region;  // 1 x 1 = 1 exactly: the whole-range draws as before
    const mjModel* m = physics.mj();
    // collision_free_targets: draw again while the configuration has contacts (the arm in
    // itself or its base), a bounded number of times
    for (int draw = 1;; ++draw) {
      mj_resetData(m, d);
      for (int j = 0; j < m->njnt; ++j) {
        const int adr = m->jnt_qposadr[j];
        // the whole range (region 1), or the fraction `region` of it around qpos0
        const double q0 = m->qpos0[adr];
        if (m->jnt_limited[j]) {
          const double lo = m->jnt_range[2 * j], hi = m->jnt_range[2 * j + 1];
          d->qpos[adr] = region == 1.0
                             ? Uniform(rng, lo, hi)
                             : Uniform(rng, q0 + region * (lo - q0), q0 + region * (hi - q0));
        } else if (m->jnt_type[j] == mjJNT_HINGE) {
          d->qpos[adr] = region == 1.0 ? Uniform(rng, -M_PI, M_PI)
                                       : Uniform(rng, q0 - region * M_PI, q0 + region * M_PI);
        }
      }
      if (!config_.collision_free_targets) {
        mj_kinematics(m, d);
        break;
      }
      mj_fwdPosition(m, d);  // kinematics and collision detection
      if (CountArmContacts(physics, d) == 0 || draw >= kMaxTargetDraws) break;
    }
    const double* site = d->site_xpos + 3 * physics.site_id;
    std::copy(site, site + 3, target);
  }

  double Potential(const ArmPhysics& physics, const mjData* d,
                   const double* target) const override {
    const double* p = d->site_xpos + 3 * physics.site_id;
    double distance = 0;
    for (int i = 0; i < 3; ++i) distance += (p[i] - target[i]) * (p[i] - target[i]);
    return -std::sqrt(distance);
  }

  TaskOutcome Evaluate(const ArmPhysics& physics, const mjData* d, const double* effort,
                       const double* target) const override {
    const double* p = d->site_xpos + 3 * physics.site_id;
    if (config_.reward != GoalReward::kTask) {
      // the goal reward over the achieved goal (the observation's ee_pos: the site) and the
      // desired one (target), nothing else
      TaskOutcome out;
      out.reward = GoalRewardValue(config_.reward, config_.success_threshold, p, target, 3);
      out.success = GoalDistance(p, target, 3) < config_.success_threshold;
      out.terminated = out.success && config_.terminate_on_success;
      return out;
    }
    const double cost = ControlCost(physics, effort);
    double distance = 0;
    for (int i = 0; i < 3; ++i) distance += (p[i] - target[i]) * (p[i] - target[i]);
    distance = std::sqrt(distance);
    TaskOutcome out;
    out.success = distance < config_.success_threshold;
    out.reward = -distance - config_.control_cost_weight * cost +
                 (out.success ? config_.success_reward : 0.0);
    out.terminated = out.success && config_.terminate_on_success;
    return out;
  }

 private:
  ReachSettings config_;
};

void CheckReach(const TaskConfig& config) { (void)ReadReach(config); }

std::unique_ptr<const Task> MakeReach(const TaskConfig& config, const ArmPhysics&) {
  return std::make_unique<ReachTask>(ReadReach(config));
}

// the keys as before the registry: the threshold and the termination always, the rest when
// they differ from the defaults (so the config text of existing setups, and hashes over it,
// stay)
std::string WriteReach(const TaskConfig& config) {
  const ReachSettings s = ReadReach(config);
  std::string out = "  success_threshold: " + FormatDouble(s.success_threshold) + "\n";
  out +=
      std::string("  terminate_on_success: ") + (s.terminate_on_success ? "true" : "false") + "\n";
  if (s.collision_free_targets) out += "  collision_free_targets: true\n";
  if (s.success_reward != 0) out += "  success_reward: " + FormatDouble(s.success_reward) + "\n";
  if (s.observe_offset) out += "  observe_offset: true\n";
  if (s.target_region != 1) out += "  target_region: " + FormatDouble(s.target_region) + "\n";
  if (s.reward != GoalReward::kTask)
    out += std::string("  reward: ") + GoalRewardName(s.reward) + "\n";
  return out;
}

// what a learner gets without a config (docs/action_modes.md): 25 Hz control (Fetch's and
// panda-gym's rate), 250-step episodes (10 s), gravity compensation under the position PID (a
// target is where the arm goes, not g(q)/p below it), targets with a contact-free
// configuration, success (0.05 m) ending the episode with a reward of 10, and the
// potential-based progress term at weight 20 (gamma 0.99, the learners' discount), and the
// target's offset from the tool observed (target_rel_pos). With a goal reward (the config's
// task.reward sparse or dense: `armenv serve --task reach --reward sparse`) Fetch's reach
// instead: the same timing, targets and threshold, 50-step episodes that success does not end
// (FetchReach's; HER relabels transitions of whole episodes; on an arm larger than Fetch's,
// longer by the square root of its size as the object tasks', fitted when the arm is loaded:
// FitReach), and none of the shaping (no progress term, no success reward, no target_rel_pos:
// a goal reward is the goal distance's alone)
void RecommendReach(EnvConfig* c) {
  c->control_period = 0.04;
  c->max_episode_steps = 250;
  c->gravity_compensation = true;
  c->task.params.SetBool("collision_free_targets", true);
  c->task.params.SetBool("terminate_on_success", true);
  c->task.params.Set("success_threshold", 0.05);
  if (ReadGoalReward(c->task) != GoalReward::kTask) {
    c->max_episode_steps = 0;  // sized to the arm by FitReach
    c->task.params.SetBool("terminate_on_success", false);
    return;
  }
  c->task.progress_weight = 20.0;
  c->task.progress_gamma = 0.99;
  c->task.params.Set("success_reward", 10.0);
  c->task.params.SetBool("observe_offset", true);
}

// (config, the arm alone, its MJCF's name) => the goal reach's episode length fitted to the
// arm when the config left it to the fit (0: RecommendReach with a goal reward). On the paper
// arm, 100 steps: the greedy tool move then reaches 0.89 of its targets, 0.37 in Fetch's 50
// (its base yaw, carrying the stretched arm, still turns when 50 steps end; docs/agents_her.md)
void FitReach(EnvConfig* c, const mjModel* m, const std::string&) {
  if (c->max_episode_steps != 0) return;
  const int site = mj_name2id(m, mjOBJ_SITE, c->site.c_str());
  if (site < 0 || m->nu < 1) return;  // the arm's own checks name what is missing
  c->max_episode_steps = FittedGoalEpisodeSteps(m, site);
}

}  // namespace

extern const TaskDef kReachTaskDef;
const TaskDef kReachTaskDef = {
    "reach",        "bring the tool site to a target point drawn per episode (reachable)",
    kReachKeys,     CheckReach,
    MakeReach,      WriteReach,
    RecommendReach, FitReach};

}  // namespace armenv::sim
