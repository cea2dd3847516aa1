#include "env/sim/arm_model.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "base/io/input_file.h"
#include "base/io/text_io.h"
#include "base/io/yaml_input.h"
#include "base/vocab/fnv1a.h"
#include "mjcf/controllers/ros_controllers.h"

namespace armenv::sim {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// reset position range of a joint without limits: a hinge one turn either way, rad; a slide, m
constexpr double kUnlimitedHingeReset = 2 * M_PI;
constexpr double kUnlimitedSlideReset = 1000;
// relative tolerance for "control_period is a whole number of timesteps"
constexpr double kSubstepTolerance = 1e-9;

// (path, what it is, byte limit) => file bytes (a regular file within the limit); throws
// std::invalid_argument naming the file
std::string ReadFile(const std::string& path, const char* what,
                     uint64_t limit = kMaxInputFileBytes) {
  std::string text;
  if (std::string e = ReadInputFile(path, &text, limit); !e.empty()) {
    throw std::invalid_argument(path + ": cannot read the " + what + ": " + e);
  }
  return text;
}

// (physics, gains (nu; empty: none), control period) => kFittedIkBandwidth when the PID alone is
// slow on the arm, else 0: when some arm joint's PD loop on its own inertia at qpos0 (the mass
// matrix's diagonal: M s^2 + kd s + kp, the coupling left out) decays with a
// time constant 1 / (its slowest pole's rate) over kSlowPidPeriods control periods. Then the
// tool still swings from one IK target step when the next ones come, and the reference model's
// critically damped motion with the feed-forward is what tracks them (docs/env.md "Solvability")
double FitIkBandwidth(const ArmPhysics& p, const std::vector<PidGains>& gains, double period) {
  if (gains.empty()) return 0;
  const mjModel* m = p.mj();
  DataPtr d = MakeData(m);
  mj_kinematics(m, d.get());
  mj_comPos(m, d.get());
  mj_crb(m, d.get());  // qM, armature included
  double slowest = 0;  // s
  for (int k = 0; k < p.nu(); ++k) {
    if (k == p.gripper) continue;
    const int dof = p.joints[k].dof_adr;
    const double inertia = d->qM[m->dof_Madr[dof]];
    const double kp = gains[k].p, kd = gains[k].d;
    if (!(inertia > 0) || !(kp > 0) || !(kd > 0)) continue;
    const double disc = kd * kd - 4 * inertia * kp;
    const double rate = disc < 0 ? kd / (2 * inertia) : (kd - std::sqrt(disc)) / (2 * inertia);
    slowest = std::max(slowest, 1 / rate);
  }
  return slowest > kSlowPidPeriods * period ? kFittedIkBandwidth : 0;
}

std::string Hex16(uint64_t v) {
  static const char kDigits[] = "0123456789abcdef";
  std::string out(16, '0');
  for (int k = 15; k >= 0; --k, v >>= 4) out[k] = kDigits[v & 15];
  return out;
}

double Norm3(const double* v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

void CheckFinite(double v, const std::string& what) {
  if (!std::isfinite(v)) throw std::invalid_argument("config: " + what + " must be finite");
}

// (config) => nothing; throws std::invalid_argument for values that cannot work
void ValidateConfig(const EnvConfig& c) {
  CheckFinite(c.timestep, "timestep");
  CheckFinite(c.control_period, "control_period");
  if (c.timestep <= 0) throw std::invalid_argument("config: timestep must be > 0");
  if (c.control_period <= 0) throw std::invalid_argument("config: control_period must be > 0");
  if (c.max_episode_steps <= 0) {
    throw std::invalid_argument("config: max_episode_steps must be > 0");
  }
  CheckFinite(c.reset_noise, "reset_noise");
  if (c.reset_noise < 0) throw std::invalid_argument("config: reset_noise must be >= 0");
  CheckFinite(c.divergence_reward, "divergence_reward");
  CheckFinite(c.task.control_cost_weight, "task.control_cost_weight");
  CheckFinite(c.task.progress_weight, "task.progress_weight");
  if (!(c.task.progress_gamma >= 0 && c.task.progress_gamma <= 1)) {
    throw std::invalid_argument("config: task.progress_gamma must be in [0, 1]");
  }
  if (c.task.control_cost_weight < 0) {
    throw std::invalid_argument("config: task.control_cost_weight must be >= 0");
  }
}

// (task, config, observation spec) => nothing; throws std::invalid_argument when a goal task's
// declaration (Task::goal) does not fit the observation, or when its goal reward (sparse,
// dense) would not be what a client recomputes from the observed goals: with a progress term
// on top (naming the file and line of task.progress_weight) or observation noise on a goal
// field (naming the randomize entry's)
void CheckGoal(const Task& task, const EnvConfig& config, const ObservationSpec& obs) {
  const GoalDecl g = task.goal();
  const std::string name = std::string("task ") + task.name();
  const std::string kind = GoalRewardName(g.reward);
  if (g.achieved.empty()) {
    if (g.reward != GoalReward::kTask) {
      throw std::invalid_argument(name + ": a " + kind + " goal reward without goal fields");
    }
    return;
  }
  for (const std::string* f : {&g.achieved, &g.desired}) {
    const ObservationField* field = obs.Find(*f);
    if (!field || g.size < 1 || field->size != g.size) {
      throw std::invalid_argument(
          name + ": goal field '" + *f + "' " +
          (field ? "has " + std::to_string(field->size) + " values" : "is not observed") +
          ", the goal " + std::to_string(g.size));
    }
  }
  if (!(std::isfinite(g.threshold) && g.threshold >= 0)) {
    throw std::invalid_argument(name + ": goal threshold " + FormatDouble(g.threshold) +
                                " must be finite and >= 0");
  }
  if (g.reward == GoalReward::kTask) return;
  const std::string why = " with the " + kind +
                          " goal reward (task.reward): a goal reward is the goal distance's "
                          "alone, so a client recomputes it from relabelled goals";
  if (config.task.progress_weight != 0) {
    const int line = config.task.progress_weight_line;
    throw std::invalid_argument(config.task.source + (line > 0 ? ":" + std::to_string(line) : "") +
                                ": task.progress_weight " +
                                FormatDouble(config.task.progress_weight) + why +
                                "; remove the key (or set it to 0) or use reward: task");
  }
  for (const RandEntry& e : config.randomize.entries) {
    if (e.target != RandTarget::kObservationNoise) continue;
    if (e.field != g.achieved && e.field != g.desired) continue;
    throw std::invalid_argument(config.randomize.source +
                                (e.line > 0 ? ":" + std::to_string(e.line) : "") +
                                ": randomize.observation_noise." + e.field + " with the " + kind +
                                " goal reward (task.reward): the reward is the noiseless goals', "
                                "so a client could not recompute it from the observation; drop "
                                "the noise on the goal fields or use reward: task");
  }
}

// (model, joint) => "hinge"/"slide"/... for messages
const char* JointTypeName(int type) {
  switch (type) {
    case mjJNT_FREE:
      return "free";
    case mjJNT_BALL:
      return "ball";
    case mjJNT_SLIDE:
      return "slide";
    default:
      return "hinge";
  }
}

std::string NameOf(const mjModel* m, int type, int id) {
  const char* name = mj_id2name(m, type, id);
  return name ? name : "#" + std::to_string(id);
}

}  // namespace

std::shared_ptr<const ArmModel> ArmModel::Load(const std::string& mjcf_path,
                                               const std::string& controllers_path,
                                               const EnvConfig& config) {
  return LoadWithDisabled(mjcf_path, controllers_path, config, 0);
}

std::shared_ptr<const ArmModel> ArmModel::LoadWithDisabled(const std::string& mjcf_path,
                                                           const std::string& controllers_path,
                                                           const EnvConfig& config,
                                                           int mj_disable) {
  // the file bytes feed the model hash; MuJoCo loads from the path so relative assets resolve
  const std::string xml = ReadFile(mjcf_path, "MJCF file");
  ModelPtr model = LoadModelFile(mjcf_path);
  // a scene: composed into the MJCF text and compiled again (under the file's own name, so the
  // MJCF's relative paths keep their meaning); the composed text feeds the hash
  // the task completes the config from the arm's size (an object task's table and object)
  const EnvConfig fitted = FitConfigToArm(config, model.get(), mjcf_path);
  std::string composed;
  if (!fitted.scene.empty()) {
    composed = ComposeSceneXml(xml, model.get(), fitted.scene, mjcf_path);
    model = LoadModelString(composed, mjcf_path);
  }
  std::string yaml;
  if (!controllers_path.empty()) {
    yaml = ReadFile(controllers_path, "controllers file", kMaxConfigFileBytes);
    // an empty file is a mistake, never "no gains given" (that is leaving the flag out)
    if (yaml.empty()) {
      throw ControllersError(controllers_path +
                             ": empty controllers file (leave --controllers out to use the "
                             "model's own gains)");
    }
  }
  std::string hash_input = (composed.empty() ? xml : composed) + '\0' + yaml;
  if (mj_disable != 0) {
    model->opt.disableflags |= mj_disable;
    hash_input += '\0';
    hash_input += "disableflags " + std::to_string(mj_disable);
  }
  std::shared_ptr<ArmModel> arm(new ArmModel());
  arm->Build(std::move(model), yaml, controllers_path, fitted, hash_input, MakeTask);
  return arm;
}

std::shared_ptr<const ArmModel> ArmModel::FromStrings(const std::string& mjcf_xml,
                                                      const std::string& controllers_yaml,
                                                      const EnvConfig& config,
                                                      const std::string& mjcf_name,
                                                      const std::string& controllers_name) {
  return FromStringsWithTask(mjcf_xml, controllers_yaml, config, MakeTask, mjcf_name,
                             controllers_name);
}

std::shared_ptr<const ArmModel> ArmModel::FromStringsWithTask(const std::string& mjcf_xml,
                                                              const std::string& controllers_yaml,
                                                              const EnvConfig& config,
                                                              const TaskFactory& make_task,
                                                              const std::string& mjcf_name,
                                                              const std::string& controllers_name) {
  if (!make_task) throw std::invalid_argument("ArmModel: no task factory");
  ModelPtr model = LoadModelString(mjcf_xml, mjcf_name);
  std::string xml = mjcf_xml;
  const EnvConfig fitted = FitConfigToArm(config, model.get(), mjcf_name);
  if (!fitted.scene.empty()) {
    xml = ComposeSceneXml(mjcf_xml, model.get(), fitted.scene, mjcf_name);
    model = LoadModelString(xml, mjcf_name);
  }
  std::shared_ptr<ArmModel> arm(new ArmModel());
  arm->Build(std::move(model), controllers_yaml, controllers_yaml.empty() ? "" : controllers_name,
             fitted, xml + '\0' + controllers_yaml, make_task);
  return arm;
}

void ArmModel::Build(ModelPtr model, const std::string& controllers_yaml,
                     const std::string& controllers_name, const EnvConfig& config,
                     const std::string& hash_input, const TaskFactory& make_task) {
  ValidateConfig(config);
  physics_.model = std::move(model);
  config_ = config;
  mjModel* m = physics_.model.get();
  model_hash_ = Hex16(Fnv1a64(hash_input));

  // timing: the env's timestep replaces the MJCF's; the control period must divide exactly
  m->opt.timestep = config.timestep;
  const double ratio = config.control_period / config.timestep;
  const int substeps = static_cast<int>(std::llround(ratio));
  if (substeps < 1 || std::abs(substeps * config.timestep - config.control_period) >
                          kSubstepTolerance * config.control_period) {
    throw std::invalid_argument("config: control_period " + FormatDouble(config.control_period) +
                                " s is not a whole number of timesteps " +
                                FormatDouble(config.timestep) + " s");
  }
  physics_.substeps = substeps;

  // joints: hinge or slide, and free joints of unactuated bodies (scene objects; checked with
  // the actuators below)
  for (int j = 0; j < m->njnt; ++j) {
    if (m->jnt_type[j] != mjJNT_HINGE && m->jnt_type[j] != mjJNT_SLIDE &&
        m->jnt_type[j] != mjJNT_FREE) {
      throw std::invalid_argument("model: joint '" + NameOf(m, mjOBJ_JOINT, j) + "' is a " +
                                  JointTypeName(m->jnt_type[j]) +
                                  " joint; armenv supports hinge and slide joints, and free "
                                  "joints of unactuated bodies");
    }
  }
  if (m->nu == 0) throw std::invalid_argument("model: no actuators");

  // actuators: plain motors on one joint each, in actuator order
  std::vector<ActuatedJoint>& joints = physics_.joints;
  joints.clear();
  for (int a = 0; a < m->nu; ++a) {
    const std::string aname = NameOf(m, mjOBJ_ACTUATOR, a);
    if (m->actuator_trntype[a] != mjTRN_JOINT) {
      throw std::invalid_argument("model: actuator '" + aname + "' does not act on a joint");
    }
    if (m->actuator_dyntype[a] != mjDYN_NONE || m->actuator_gaintype[a] != mjGAIN_FIXED ||
        m->actuator_biastype[a] != mjBIAS_NONE || m->actuator_gainprm[a * mjNGAIN] != 1 ||
        m->actuator_gear[a * 6] != 1) {
      throw std::invalid_argument("model: actuator '" + aname +
                                  "' must be a <motor> with gear 1 (armenv writes joint efforts "
                                  "to ctrl)");
    }
    if (m->jnt_type[m->actuator_trnid[2 * a]] == mjJNT_FREE) {
      throw std::invalid_argument("model: actuator '" + aname + "' drives the free joint '" +
                                  NameOf(m, mjOBJ_JOINT, m->actuator_trnid[2 * a]) +
                                  "'; free joints are for unactuated bodies");
    }
    ActuatedJoint aj;
    aj.joint_id = m->actuator_trnid[2 * a];
    aj.actuator_id = a;
    aj.name = NameOf(m, mjOBJ_JOINT, aj.joint_id);
    for (const auto& other : joints) {
      if (other.joint_id == aj.joint_id) {
        throw std::invalid_argument("model: joint '" + aj.name + "' has two actuators");
      }
    }
    aj.qpos_adr = m->jnt_qposadr[aj.joint_id];
    aj.dof_adr = m->jnt_dofadr[aj.joint_id];
    aj.slide = m->jnt_type[aj.joint_id] == mjJNT_SLIDE;
    aj.limited = m->jnt_limited[aj.joint_id] != 0;
    aj.range[0] = m->jnt_range[2 * aj.joint_id];
    aj.range[1] = m->jnt_range[2 * aj.joint_id + 1];
    // effort limits: ctrlrange, then forcerange (gear is 1)
    aj.effort_low = -kInf;
    aj.effort_high = kInf;
    if (m->actuator_ctrllimited[a]) {
      aj.effort_low = m->actuator_ctrlrange[2 * a];
      aj.effort_high = m->actuator_ctrlrange[2 * a + 1];
    }
    if (m->actuator_forcelimited[a]) {
      aj.effort_low = std::max(aj.effort_low, m->actuator_forcerange[2 * a]);
      aj.effort_high = std::min(aj.effort_high, m->actuator_forcerange[2 * a + 1]);
    }
    if (!(aj.effort_low <= 0 && 0 <= aj.effort_high)) {
      throw std::invalid_argument("model: actuator '" + aname + "' effort range must contain 0");
    }
    joints.push_back(aj);
  }
  // the gripper: an actuated slide that an unactuated joint follows by a joint equality; the
  // follower moves by its constraint alone
  physics_.gripper = -1;
  for (int e = 0; e < m->neq; ++e) {
    if (m->eq_type[e] != mjEQ_JOINT || m->eq_obj2id[e] < 0) continue;
    const int follower = m->eq_obj1id[e], leader = m->eq_obj2id[e];
    int k_leader = -1;
    for (int k = 0; k < static_cast<int>(joints.size()); ++k) {
      if (joints[k].joint_id == follower) {
        throw std::invalid_argument("model: joint '" + joints[k].name + "' follows joint '" +
                                    NameOf(m, mjOBJ_JOINT, leader) +
                                    "' by an equality and has an actuator too");
      }
      if (joints[k].joint_id == leader) k_leader = k;
    }
    if (k_leader < 0 || !joints[k_leader].slide) continue;
    if (physics_.gripper >= 0 && physics_.gripper != k_leader) {
      throw std::invalid_argument("model: two gripper fingers are driven ('" +
                                  joints[physics_.gripper].name + "' and '" +
                                  joints[k_leader].name + "'); armenv drives one gripper");
    }
    if (!joints[k_leader].limited) {
      throw std::invalid_argument("model: gripper joint '" + joints[k_leader].name +
                                  "' has no range (its opening maps onto the range)");
    }
    physics_.gripper = k_leader;
  }

  physics_.effort_limited = true;
  for (const auto& aj : joints) {
    physics_.effort_limited &= std::isfinite(aj.effort_low) && std::isfinite(aj.effort_high);
  }

  // end-effector site
  const int site_id = mj_name2id(m, mjOBJ_SITE, config.site.c_str());
  if (site_id < 0) {
    throw std::invalid_argument("model: end-effector site '" + config.site +
                                "' not found (config: site)");
  }
  physics_.site_id = site_id;

  // the controller's defaults: gains from the controllers YAML, else MJCF numerics, else none
  LoadGains(controllers_yaml, controllers_name);
  controller_.gravity_compensation = config.gravity_compensation;
  // the gripper's speed: the config's, else the finger's velocity limit in the MJCF
  if (physics_.gripper >= 0) {
    controller_.gripper_speed = config.gripper_speed;
    const std::string key = "armenv_velocity_limit_" + joints[physics_.gripper].name;
    const int id = mj_name2id(m, mjOBJ_NUMERIC, key.c_str());
    if (config.gripper_speed == 0 && id >= 0 && m->numeric_size[id] >= 1) {
      controller_.gripper_speed = m->numeric_data[m->numeric_adr[id]];
    }
  }
  ResolveActuators(config.actuators);

  // reach radius: the site's chain of body offsets, joint-axis offsets and slide travel
  double reach = Norm3(m->site_pos + 3 * site_id);
  for (int b = m->site_bodyid[site_id]; b > 0; b = m->body_parentid[b]) {
    reach += Norm3(m->body_pos + 3 * b);
    for (int j = m->body_jntadr[b]; j >= 0 && j < m->body_jntadr[b] + m->body_jntnum[b]; ++j) {
      if (m->jnt_type[j] == mjJNT_SLIDE) {
        reach += m->jnt_limited[j]
                     ? std::max(std::abs(m->jnt_range[2 * j]), std::abs(m->jnt_range[2 * j + 1]))
                     : kInf;
      } else {
        reach += 2 * Norm3(m->jnt_pos + 3 * j);
      }
    }
  }
  physics_.reach_radius = reach;

  // the scene's objects and geoms
  ResolveScene(config.scene);

  // the scene's placements checked (in the Cartesian modes' workspace), then the task (an
  // object task checks its start pose against the scene), then the spec of physics,
  // controller and task
  if (config_.cartesian.ik_bandwidth < 0) {
    config_.cartesian.ik_bandwidth =
        FitIkBandwidth(physics_, controller_.gains, config_.control_period);
  }
  cartesian_ = ResolveCartesian(config_.cartesian, config_, physics_);
  CheckScenePlacement(config.scene);
  task_ = make_task(config.task, physics_);
  if (!task_) throw std::invalid_argument("ArmModel: the task factory made no task");
  DeclareSpec();

  // the randomisation plan and its drawn values' fields, after every other field
  randomize_plan_ = RandomizePlan(config.randomize, physics_, has_gains(), obs_spec_);
  for (const FieldDecl& f : randomize_plan_.fields()) obs_spec_.Append(f);
  // a goal task's fields, and a goal reward that its goals alone give
  CheckGoal(*task_, config, obs_spec_);
}

void ArmModel::ResolveActuators(const ActuatorConfig& a) {
  const auto& joints = physics_.joints;
  // (values, key) => one value per actuated joint; an unknown joint name is an error
  auto resolve = [&](const JointValues& v, const char* key) {
    std::vector<double> out;
    if (!v.given) return out;
    for (const auto& [name, unused] : v.joints) {
      bool known = false;
      for (const auto& j : joints) known |= j.name == name;
      if (!known) {
        throw std::invalid_argument(std::string("config: actuators.") + key + ": joint '" + name +
                                    "' is not an actuated joint of the model");
      }
    }
    for (const auto& j : joints) out.push_back(v.For(j.name));
    return out;
  };
  controller_.actuator_lag = resolve(a.lag, "lag");
  controller_.no_load_speed = resolve(a.no_load_speed, "no_load_speed");
  controller_.action_delay = a.action_delay;
  CheckControllerParams(physics_, controller_, "config: actuators");
}

void ArmModel::LoadGains(const std::string& controllers_yaml, const std::string& controllers_name) {
  const mjModel* m = physics_.mj();
  const std::vector<ActuatedJoint>& joints = physics_.joints;
  warnings_.clear();
  controller_.gains.clear();
  gains_source_ = "none";
  if (!controllers_yaml.empty()) {
    ControllersConfig cc = ParseControllersYaml(controllers_yaml, controllers_name);
    std::vector<std::string> names;
    for (int j = 0; j < m->njnt; ++j) names.push_back(NameOf(m, mjOBJ_JOINT, j));
    CheckControllerJoints(cc, names);
    for (const auto& pc : cc.position_controllers) {
      bool actuated = false;
      for (const auto& aj : joints) actuated |= aj.name == pc.joint;
      if (!actuated) {
        throw ControllersError(controllers_name + ":" + std::to_string(pc.line) + ": " + pc.name +
                               ": joint '" + pc.joint + "' has no actuator in the model");
      }
    }
    std::vector<PidGains> gains;
    for (const auto& aj : joints) {
      const JointPositionControllerConfig* pc = cc.FindJoint(aj.name);
      if (!pc) {
        throw ControllersError(controllers_name + ": no JointPositionController for joint '" +
                               aj.name + "'");
      }
      CheckPidGains(pc->pid, controllers_name + ": " + pc->name);
      gains.push_back(pc->pid);
    }
    warnings_ = cc.warnings;
    controller_.gains = std::move(gains);
    gains_source_ = "controllers YAML " + controllers_name;
    return;
  }
  std::vector<PidGains> gains(joints.size());
  std::vector<bool> found(joints.size(), false);
  int with = 0;
  for (size_t k = 0; k < joints.size(); ++k) {
    const std::string key = "armenv_pid_" + joints[k].name;
    const int id = mj_name2id(m, mjOBJ_NUMERIC, key.c_str());
    if (id < 0) continue;
    if (m->numeric_size[id] != 6) {
      throw std::invalid_argument("model: numeric '" + key + "' must have size 6 (p i d " +
                                  "i_clamp_min i_clamp_max antiwindup), has " +
                                  std::to_string(m->numeric_size[id]));
    }
    const double* v = m->numeric_data + m->numeric_adr[id];
    PidGains& g = gains[k];
    g.p = v[0];
    g.i = v[1];
    g.d = v[2];
    g.i_clamp_min = v[3];
    g.i_clamp_max = v[4];
    g.antiwindup = v[5] != 0;
    g.has_i_clamp = true;
    CheckPidGains(g, "model: numeric '" + key + "'");
    found[k] = true;
    ++with;
  }
  if (with > 0 && with < static_cast<int>(joints.size())) {
    for (size_t k = 0; k < joints.size(); ++k) {
      if (!found[k]) {
        throw std::invalid_argument("model: numeric 'armenv_pid_" + joints[k].name +
                                    "' missing (other joints have PID gains)");
      }
    }
  }
  if (with > 0) {
    controller_.gains = std::move(gains);
    gains_source_ = "MJCF numerics";
  }
}

namespace {

// one row of the arm's declared observation fields: a name, a unit and the rule that gives its
// bounds (one per value) from the physics and the config
struct ArmFieldRule {
  const char* name;
  const char* unit;
  void (*bounds)(const ArmPhysics& p, const EnvConfig& c, std::vector<double>* low,
                 std::vector<double>* high);
};

// qpos: the joint ranges widened by kJointRangeSlack (soft limits), unbounded without a range;
// a free joint's position unbounded and its quaternion in [-1, 1]
void QposBounds(const ArmPhysics& p, const EnvConfig&, std::vector<double>* lo,
                std::vector<double>* hi) {
  const mjModel* m = p.mj();
  for (int j = 0; j < m->njnt; ++j) {
    if (m->jnt_type[j] == mjJNT_FREE) {
      lo->insert(lo->end(), {-kInf, -kInf, -kInf, -1, -1, -1, -1});
      hi->insert(hi->end(), {kInf, kInf, kInf, 1, 1, 1, 1});
      continue;
    }
    const bool limited = m->jnt_limited[j] != 0;
    lo->push_back(limited ? m->jnt_range[2 * j] - kJointRangeSlack : -kInf);
    hi->push_back(limited ? m->jnt_range[2 * j + 1] + kJointRangeSlack : kInf);
  }
}

// qvel: unbounded
void QvelBounds(const ArmPhysics& p, const EnvConfig&, std::vector<double>* lo,
                std::vector<double>* hi) {
  lo->assign(p.mj()->nv, -kInf);
  hi->assign(p.mj()->nv, kInf);
}

// effort: the actuators' effort limits
void EffortBounds(const ArmPhysics& p, const EnvConfig&, std::vector<double>* lo,
                  std::vector<double>* hi) {
  for (const auto& aj : p.joints) {
    lo->push_back(aj.effort_low);
    hi->push_back(aj.effort_high);
  }
}

// pid_error: the range's width plus slack (at least half a turn for a hinge, whose error is the
// shortest angle), half a turn for an unlimited hinge, unbounded for an unlimited slide
void PidErrorBounds(const ArmPhysics& p, const EnvConfig&, std::vector<double>* lo,
                    std::vector<double>* hi) {
  for (const auto& aj : p.joints) {
    double bound = kInf;
    if (aj.limited) {
      bound = aj.range[1] - aj.range[0] + kJointRangeSlack;
      if (!aj.slide) bound = std::max(bound, M_PI);
    } else if (!aj.slide) {
      bound = M_PI;
    }
    lo->push_back(-bound);
    hi->push_back(bound);
  }
}

// ee_pos: the reach radius's box
void EePosBounds(const ArmPhysics& p, const EnvConfig&, std::vector<double>* lo,
                 std::vector<double>* hi) {
  lo->assign(3, -p.reach_radius);
  hi->assign(3, p.reach_radius);
}

// time: an episode's length plus one timestep
void TimeBounds(const ArmPhysics&, const EnvConfig& c, std::vector<double>* lo,
                std::vector<double>* hi) {
  lo->assign(1, 0.0);
  hi->assign(1, c.max_episode_steps * c.control_period + c.timestep);
}

// episode_step: up to max_episode_steps
void EpisodeStepBounds(const ArmPhysics&, const EnvConfig& c, std::vector<double>* lo,
                       std::vector<double>* hi) {
  lo->assign(1, 0.0);
  hi->assign(1, static_cast<double>(c.max_episode_steps));
}

// the observation, before and after the task's fields
constexpr ArmFieldRule kArmFields[] = {
    {"qpos", "rad|m", QposBounds},     {"qvel", "rad/s|m/s", QvelBounds},
    {"effort", "N·m|N", EffortBounds}, {"pid_error", "rad|m", PidErrorBounds},
    {"ee_pos", "m", EePosBounds},
};
constexpr ArmFieldRule kEpisodeFields[] = {
    {"time", "s", TimeBounds},
    {"episode_step", "steps", EpisodeStepBounds},
};

FieldDecl Declare(const ArmFieldRule& rule, const ArmPhysics& p, const EnvConfig& c) {
  FieldDecl f{rule.name, rule.unit, {}, {}};
  rule.bounds(p, c, &f.low, &f.high);
  return f;
}

}  // namespace

void ArmModel::ResolveScene(const SceneConfig& scene) {
  const mjModel* m = physics_.mj();
  physics_.objects.clear();
  physics_.scene_geom.clear();
  if (scene.empty()) return;
  physics_.scene_source = scene.source;
  physics_.scene_geom.assign(m->ngeom, 0);
  // (geom name) => its id, marked as the scene's
  auto mark = [&](const std::string& name) {
    const int g = mj_name2id(m, mjOBJ_GEOM, name.c_str());
    if (g < 0) throw std::logic_error("scene: composed geom '" + name + "' missing");
    physics_.scene_geom[g] = 1;
    return g;
  };
  if (scene.table.given) mark("scene_table");
  for (const SceneObstacle& o : scene.obstacles) mark("scene_obstacle_" + o.name);
  for (const SceneObject& o : scene.objects) {
    SceneBody b;
    b.name = o.name;
    const std::string mj_name = "object_" + o.name;
    b.body_id = mj_name2id(m, mjOBJ_BODY, mj_name.c_str());
    if (b.body_id < 0) throw std::logic_error("scene: composed body '" + mj_name + "' missing");
    b.joint_id = m->body_jntadr[b.body_id];
    b.geom_id = mark(mj_name);
    b.qpos_adr = m->jnt_qposadr[b.joint_id];
    b.dof_adr = m->jnt_dofadr[b.joint_id];
    b.radius = BoundingRadius(o.solid);
    std::copy(o.low, o.low + 3, b.region_low);
    std::copy(o.high, o.high + 3, b.region_high);
    std::copy(o.yaw, o.yaw + 2, b.yaw);
    b.region_line = o.region_line;
    physics_.objects.push_back(b);
  }
}

void ArmModel::CheckScenePlacement(const SceneConfig& scene) const {
  if (scene.empty()) return;
  const mjModel* m = physics_.mj();
  const auto& objects = physics_.objects;
  // (line, message) => the error at that line of the config
  auto fail = [&](int line, const std::string& message) {
    throw std::invalid_argument(scene.source + (line > 0 ? ":" + std::to_string(line) : "") + ": " +
                                message);
  };
  // regions inside the workspace (cartesian.workspace, default +-the reach radius)
  for (size_t i = 0; i < scene.objects.size(); ++i) {
    const SceneObject& o = scene.objects[i];
    for (int a = 0; a < 3; ++a) {
      if (o.low[a] < cartesian_.workspace_low[a] || o.high[a] > cartesian_.workspace_high[a]) {
        fail(o.region_line, "scene.objects[" + std::to_string(i) + "].region [" +
                                FormatDoubles(o.low, 3, ", ") + "] to [" +
                                FormatDoubles(o.high, 3, ", ") + "] is outside the workspace [" +
                                FormatDoubles(cartesian_.workspace_low, 3, ", ") + "] to [" +
                                FormatDoubles(cartesian_.workspace_high, 3, ", ") +
                                "] (cartesian.workspace; default +-the reach radius)");
      }
    }
  }
  // overlaps: a copy of the model in which every geom collides with every other (the arm's
  // own collision settings may leave some out), the arm at qpos0, each object at its region's
  // corners and centre with its yaw's ends, the others parked far above
  ModelPtr probe(mj_copyModel(nullptr, m));
  if (!probe) throw MujocoError("scene: MuJoCo could not copy the model");
  probe->opt.collision = mjCOL_ALL;
  probe->opt.disableflags &= ~mjDSBL_CONTACT;
  for (int g = 0; g < probe->ngeom; ++g) {
    probe->geom_contype[g] = 1;
    probe->geom_conaffinity[g] = 1;
    probe->geom_margin[g] = 0;
  }
  DataPtr data = MakeData(probe.get());
  mjData* d = data.get();
  // (geom) => how a message names it
  auto what = [&](int g) {
    const int b = m->geom_bodyid[g];
    if (physics_.scene_geom[g]) return "the scene's geom '" + NameOf(m, mjOBJ_GEOM, g) + "'";
    if (b == 0) return "the arm's geom '" + NameOf(m, mjOBJ_GEOM, g) + "'";
    return "the arm's body '" + NameOf(m, mjOBJ_BODY, b) + "'";
  };
  // (placed object index or -1) => the first contact of a penetration that matters, or -1
  constexpr double kOverlap = 1e-9;  // m of penetration that counts
  auto pose = [&](int placed, const double* p, double yaw) {
    mj_resetData(probe.get(), d);
    for (size_t k = 0; k < objects.size(); ++k) {
      double* q = d->qpos + objects[k].qpos_adr;
      const bool here = static_cast<int>(k) == placed;
      q[0] = here ? p[0] : 0;
      q[1] = here ? p[1] : 0;
      q[2] = here ? p[2] : 1000 + 10 * static_cast<double>(k);
      q[3] = std::cos(here ? yaw / 2 : 0);
      q[4] = q[5] = 0;
      q[6] = std::sin(here ? yaw / 2 : 0);
    }
    mj_fwdPosition(probe.get(), d);
  };
  for (size_t i = 0; i < objects.size(); ++i) {
    const SceneObject& o = scene.objects[i];
    const int geom = objects[i].geom_id;
    for (int corner = 0; corner <= 8; ++corner) {
      double p[3];
      for (int a = 0; a < 3; ++a) {
        p[a] =
            corner == 8 ? (o.low[a] + o.high[a]) / 2 : ((corner >> a) & 1 ? o.high[a] : o.low[a]);
      }
      for (double yaw : {o.yaw[0], o.yaw[1]}) {
        pose(static_cast<int>(i), p, yaw);
        for (int c = 0; c < d->ncon; ++c) {
          const mjContact& con = d->contact[c];
          if (con.dist >= -kOverlap || (con.geom1 != geom && con.geom2 != geom)) continue;
          const int other = con.geom1 == geom ? con.geom2 : con.geom1;
          fail(o.region_line, "scene.objects[" + std::to_string(i) + "].region: the object at [" +
                                  FormatDoubles(p, 3, ", ") + "] overlaps " + what(other) +
                                  " at reset (arm at qpos0)");
        }
      }
    }
  }
  // the table and the obstacles against the arm's moving bodies, objects parked
  pose(-1, nullptr, 0);
  for (int c = 0; c < d->ncon; ++c) {
    const mjContact& con = d->contact[c];
    if (con.dist >= -kOverlap) continue;
    for (int side = 0; side < 2; ++side) {
      const int mine = side ? con.geom2 : con.geom1, other = side ? con.geom1 : con.geom2;
      if (!physics_.scene_geom[mine] || physics_.scene_geom[other]) continue;
      const std::string name = NameOf(m, mjOBJ_GEOM, mine);
      int line = scene.table.line;
      std::string field = "scene.table";
      for (size_t k = 0; k < scene.obstacles.size(); ++k) {
        if (name == "scene_obstacle_" + scene.obstacles[k].name) {
          line = scene.obstacles[k].line;
          field = "scene.obstacles[" + std::to_string(k) + "]";
        }
      }
      fail(line, field + " overlaps " + what(other) + " at reset (arm at qpos0)");
    }
  }
}

const std::string& ArmModel::mode_unavailable(ActionMode mode) const {
  const int id = static_cast<int>(mode);
  return mode_unavailable_[id >= 0 && id <= kMaxActionMode ? id : 0];
}

void ArmModel::DeclareSpec() {
  // the action modes of the registry, each with its spec; a mode is offered when it can run
  // on this model
  offered_modes_.clear();
  for (int id = 0; id <= kMaxActionMode; ++id) {
    mode_specs_[id] = ActionSpec();
    mode_unavailable_[id] = "unknown action mode " + std::to_string(id);
  }
  for (const ActionModeDef* def : ActionModeRegistry()) {
    const int id = static_cast<int>(def->id());
    mode_specs_[id] = def->Declare(physics_);
    mode_unavailable_[id] = def->Unavailable(physics_, has_gains());
    if (mode_unavailable_[id].empty()) offered_modes_.push_back(def->id());
  }

  // observation: the arm's fields, the scene's objects', the task's, the episode's
  obs_spec_ = ObservationSpec();
  for (const ArmFieldRule& rule : kArmFields) obs_spec_.Append(Declare(rule, physics_, config_));
  if (const size_t n = physics_.objects.size(); n > 0) {
    // each the objects' values one after the other (object 0's x y z, object 1's, ...)
    auto field = [&](const char* name, const char* unit, int per, double bound) {
      obs_spec_.Append(
          {name, unit, std::vector<double>(n * per, -bound), std::vector<double>(n * per, bound)});
    };
    field("object_pos", "m", 3, kInf);         // world frame
    field("object_quat", "1", 4, 1.0);         // w x y z, world frame
    field("object_linvel", "m/s", 3, kInf);    // world frame
    field("object_angvel", "rad/s", 3, kInf);  // world frame
    field("object_rel_pos", "m", 3, kInf);     // object_pos - ee_pos
  }
  // the task's fields are its target vector, which Env::Observe writes in their place
  int task_values = 0;
  for (FieldDecl& f : task_->ObservationFields(physics_)) {
    task_values += static_cast<int>(f.low.size());
    obs_spec_.Append(std::move(f));
  }
  task_state_size_ = 0;
  for (FieldDecl& f : task_->StateFields(physics_)) {
    task_state_size_ += static_cast<int>(f.low.size());
    obs_spec_.Append(std::move(f));
  }
  if (task_values != task_->target_size()) {
    throw std::invalid_argument(std::string("task ") + task_->name() +
                                ": its observation fields have " + std::to_string(task_values) +
                                " values, its target " + std::to_string(task_->target_size()));
  }
  for (const ArmFieldRule& rule : kEpisodeFields) {
    obs_spec_.Append(Declare(rule, physics_, config_));
  }
  // reset options: the task's, the joints' initial positions, the objects' poses
  reset_options_ = task_->ResetOptionFields(physics_);
  for (const ActuatedJoint& j : physics_.joints) {
    const double unlimited = j.slide ? kUnlimitedSlideReset : kUnlimitedHingeReset;
    reset_options_.push_back({"q_" + j.name, j.slide ? "m" : "rad",
                              j.limited ? j.range[0] : -unlimited,
                              j.limited ? j.range[1] : unlimited});
  }
  for (const SceneBody& b : physics_.objects) {
    for (int a = 0; a < 3; ++a) {
      reset_options_.push_back({"object_" + b.name + "_" + "xyz"[a], "m",
                                cartesian_.workspace_low[a], cartesian_.workspace_high[a]});
    }
    reset_options_.push_back({"object_" + b.name + "_yaw", "rad", -M_PI, M_PI});
  }
  for (const ObservationField& f : obs_spec_.fields) {
    if (f.low.size() != f.high.size()) {
      throw std::invalid_argument("spec: field '" + f.name + "' has " +
                                  std::to_string(f.low.size()) + " lower and " +
                                  std::to_string(f.high.size()) + " upper bounds");
    }
  }
}

void ArmModel::TrackReference(double time, const double* q0, double* q_ref) const {
  if (!task_->JointReference(time, q0, q_ref)) std::copy(q0, q0 + nu(), q_ref);
}

}  // namespace armenv::sim
