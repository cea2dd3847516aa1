#include "env/sim/env.h"

#include <algorithm>
#include <cassert>
#include <cmath>

#include "base/io/text_io.h"
#include "env/sim/random.h"
#include "env/sim/scene.h"

namespace armenv::sim {

namespace {

// (model, data) => qpos of every joint that follows another by an active joint equality set
// from its leader, MuJoCo's polynomial y - y0 = c0 + c1 (x - x0) + ... + c4 (x - x0)^4 about
// qpos0 (passes enough for chains of followers)
void ApplyJointEqualities(const mjModel* m, mjData* d) {
  for (int pass = 0; pass < m->neq; ++pass) {
    for (int e = 0; e < m->neq; ++e) {
      if (m->eq_type[e] != mjEQ_JOINT || !m->eq_active[e] || m->eq_obj2id[e] < 0) continue;
      const int y = m->jnt_qposadr[m->eq_obj1id[e]], x = m->jnt_qposadr[m->eq_obj2id[e]];
      const mjtNum* c = m->eq_data + mjNEQDATA * e;
      const double dx = d->qpos[x] - m->qpos0[x];
      d->qpos[y] = m->qpos0[y] + c[0] + dx * (c[1] + dx * (c[2] + dx * (c[3] + dx * c[4])));
    }
  }
}

// the warning counters that mean the physics diverged (BADCTRL: MuJoCo refused a ctrl beyond
// mjMAXVAL and zeroed all ctrl, so the commanded effort could not be applied either)
constexpr int kDivergenceWarnings[kNumDivergenceWarnings] = {mjWARN_BADQPOS, mjWARN_BADQVEL,
                                                             mjWARN_BADQACC, mjWARN_BADCTRL};

uint64_t SplitMix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

[[noreturn]] void Invalid(const std::string& message) {
  throw StatusError(StatusCode::kInvalidArgument, message);
}

}  // namespace

uint64_t DeriveEnvSeed(uint64_t seed, uint64_t index) { return seed + index; }

namespace {

// (model) => the model itself; std::invalid_argument when it is null (before a member uses it)
const ArmModel& NonNull(const std::shared_ptr<const ArmModel>& model) {
  if (!model) throw std::invalid_argument("Env: null model");
  return *model;
}

}  // namespace

Env::Env(std::shared_ptr<const ArmModel> model)
    : model_(std::move(model)),
      controller_(NonNull(model_).physics(), NonNull(model_).controller()) {
  mj_ = model_->mj();
  if (!model_->randomize_plan().empty()) {
    rand_ = std::make_unique<Randomizer>(&model_->randomize_plan(), model_->physics(),
                                         model_->observation_spec().size);
    mj_ = rand_->model(model_->physics());
    controller_.SetParams(model_->physics(),
                          rand_->Prepare(model_->physics(), model_->controller()));
    obs_noise_.assign(model_->observation_spec().size, 0.0);
  }
  data_ = MakeData(mj_);
  if (!model_->physics().objects.empty()) backup_ = MakeData(mj_);
  const int nu = model_->nu();
  effort_.assign(nu, 0.0);
  pid_error_.assign(nu, 0.0);
  command_.assign(nu, 0.0);
  for (auto* v : {&ref_q_, &ref_v_, &ref_last_target_, &ref_input_v_, &ref_command_, &ref_effort_})
    v->assign(nu, 0.0);
  ref_qacc_.assign(mj_->nv, 0.0);
  ref_force_.assign(mj_->nv, 0.0);
  action_.assign(std::max(nu, 7), 0.0);  // the longest Cartesian mode: 6 + the gripper
  mode_state_.Resize(mj_, nu);
  target_.assign(model_->target_size(), 0.0);
  target_backup_.assign(model_->target_size(), 0.0);
  q0_.assign(nu, 0.0);
  ResizeDelayLine();
  Seed(0);
  // site positions of qpos0, so Observe before Reset is meaningful
  mj_kinematics(mj_, data_.get());
}

void Env::ValidateResetOptions(const ResetOptions& options) const {
  const mjModel* m = model_->mj();
  auto check = [](const std::vector<double>& v, int expected, const char* what) {
    if (v.empty()) return;
    if (static_cast<int>(v.size()) != expected) {
      Invalid(std::string("reset: ") + what + ": expected " + std::to_string(expected) +
              " values, got " + std::to_string(v.size()));
    }
    for (double x : v) {
      if (!std::isfinite(x)) Invalid(std::string("reset: ") + what + ": values must be finite");
    }
  };
  check(options.qpos, m->nq, "qpos");
  check(options.qvel, m->nv, "qvel");
  const int n_objects = static_cast<int>(model_->physics().objects.size());
  check(options.objects, 7 * n_objects, "objects");
  for (size_t k = 0; k + 7 <= options.objects.size(); k += 7) {
    const double* q = options.objects.data() + k + 3;
    if (!(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3] > 1e-12)) {
      Invalid("reset: objects: object " + std::to_string(k / 7) + "'s quaternion is zero");
    }
  }
  if (const int n = model_->task().target_option_size(); n > 0) check(options.target, n, "target");
}

void Env::Reset(uint64_t seed, const ResetOptions& options) {
  // validate everything first: a failed reset changes nothing
  ValidateResetOptions(options);
  ResetValidated(&seed, options);
}

void Env::ResetUnseeded(const ResetOptions& options) {
  ValidateResetOptions(options);
  ResetValidated(nullptr, options);
}

void Env::ResetValidated(const uint64_t* seed, const ResetOptions& options) {
  assert(options.qpos.empty() || static_cast<int>(options.qpos.size()) == model_->mj()->nq);
  assert(options.qvel.empty() || static_cast<int>(options.qvel.size()) == model_->mj()->nv);
  if (seed) Seed(*seed);
  BeginEpisode(&options);
}

// neighbouring seeds (DeriveEnvSeed's seed + index) must give unrelated streams: hash first
void Env::Seed(uint64_t seed) { rng_.seed(SplitMix64(seed)); }

void Env::BeginEpisode(const ResetOptions* options) {
  const mjModel* m = mj_;
  mjData* d = data_.get();
  const EnvConfig& config = model_->config();
  const Task& task = model_->task();
  const int nu = model_->nu();

  // the task's start (reach: a target drawn with the data as scratch) before the state's reset;
  // with randomisation after the draws (the target comes from the drawn region)
  const bool target_given = options && !options->target.empty();
  const double* given = target_given ? options->target.data() : nullptr;
  // with objects the reset may fail at their placement: what it changes before is kept
  if (backup_) {
    mj_copyData(backup_.get(), m, d);
    rng_backup_ = rng_;
    std::copy(target_.begin(), target_.end(), target_backup_.begin());
  }
  if (!rand_) task.InitialiseEpisode(model_->physics(), d, &rng_, given, target_.data());

  // the full state: every field of mjData, then the initial state
  mj_resetData(m, d);
  if (options && !options->qpos.empty()) {
    std::copy(options->qpos.begin(), options->qpos.end(), d->qpos);
  } else if (config.reset_noise > 0) {
    for (int j = 0; j < m->njnt; ++j) {
      if (m->jnt_type[j] == mjJNT_FREE) continue;  // scene objects: placed below
      const int adr = m->jnt_qposadr[j];
      double q = m->qpos0[adr] + Uniform(&rng_, -config.reset_noise, config.reset_noise);
      if (m->jnt_limited[j]) q = std::clamp(q, m->jnt_range[2 * j], m->jnt_range[2 * j + 1]);
      d->qpos[adr] = q;
    }
  }
  // joints that follow others by a joint equality (a gripper's mimic finger) start where their
  // constraint puts them, whatever the noise or the given qpos did to them
  ApplyJointEqualities(m, d);
  // with drawn object sizes the episode's draws come first (the objects are placed and checked
  // at their drawn sizes; a failed placement then leaves the private model's draws, which the
  // next reset draws again)
  const bool sizes_first = rand_ && rand_->draws_object_sizes();
  if (sizes_first) rand_->Draw(model_->physics(), &controller_, &rng_);
  // the scene's objects: given, or drawn in their regions right after the reset noise; either
  // clear of everything else (kPlacementOverlap) or the reset fails, the env as it was
  std::string failed;
  if (options && !options->objects.empty()) {
    const CartesianConstants& c = model_->cartesian();
    const auto& objects = model_->physics().objects;
    for (size_t k = 0; k < objects.size() && failed.empty(); ++k) {
      const double* src = options->objects.data() + 7 * k;
      double* q = d->qpos + objects[k].qpos_adr;
      std::copy(src, src + 7, q);
      mju_normalize4(q + 3);
      for (int a = 0; a < 3 && failed.empty(); ++a) {
        if (q[a] < c.workspace_low[a] || q[a] > c.workspace_high[a]) {
          failed = "reset: objects[" + std::to_string(k) + "] ('" + objects[k].name + "') at [" +
                   FormatDoubles(q, 3, ", ") + "] is outside the workspace [" +
                   FormatDoubles(c.workspace_low, 3, ", ") + "] to [" +
                   FormatDoubles(c.workspace_high, 3, ", ") + "] (cartesian.workspace)";
        }
      }
    }
    double depth = 0;
    int which = -1;
    const int other = failed.empty() ? ObjectOverlap(-1, &depth, &which) : -1;
    if (other >= 0) {
      failed = "reset: objects[" + std::to_string(which) + "] ('" + objects[which].name +
               "') at [" + FormatDoubles(d->qpos + objects[which].qpos_adr, 3, ", ") +
               "] overlaps " + GeomDescription(other) + " (" + FormatDouble(depth) +
               " m deep; the arm at its reset pose)";
    }
  } else {
    failed = PlaceObjects();
  }
  if (!failed.empty()) {
    mj_copyData(d, m, backup_.get());
    rng_ = rng_backup_;
    std::copy(target_backup_.begin(), target_backup_.end(), target_.begin());
    Invalid(failed);
  }
  // the task's part of the start (the object tasks: the arm's start pose, the goal drawn from
  // where the object stands)
  task.StartEpisode(model_->physics(), d, &rng_, given, options && !options->qpos.empty(),
                    options && !options->objects.empty(), target_.data());
  // the episode's draws, right after the reset noise and the objects (randomize.h), then the
  // target
  if (rand_) {
    if (!sizes_first) rand_->Draw(model_->physics(), &controller_, &rng_);
    task.InitialiseEpisodeIn(model_->physics(), rand_->scratch(), &rng_, given,
                             rand_->target_region(), target_.data());
  }
  if (options && !options->qvel.empty()) {
    std::copy(options->qvel.begin(), options->qvel.end(), d->qvel);
  }
  mj_kinematics(m, d);
  kinematics_stale_ = false;

  // controller and episode state
  controller_.Restart();
  std::fill(effort_.begin(), effort_.end(), 0.0);
  std::fill(pid_error_.begin(), pid_error_.end(), 0.0);
  for (int k = 0; k < nu; ++k) q0_[k] = d->qpos[model_->joints()[k].qpos_adr];
  task.UpdateTarget(0.0, q0_.data(), target_.data());
  last_position_ = true;             // PID states are fresh: no restart on the first step
  mode_state_.target_valid = false;  // the IK targets start from the measured joints
  ref_valid_ = false;                // and so does the IK reference model
  delay_primed_ = false;             // the delay line refills at the first step
  if (rand_ && rand_->has_observation_noise())
    rand_->DrawObservationNoise(&rng_, obs_noise_.data());
  started_ = true;
  episode_over_ = false;
  episode_step_ = 0;
  ++episodes_;
}

std::string Env::PlaceObjects() {
  const auto& objects = model_->physics().objects;
  const SceneConfig& scene = model_->config().scene;
  mjData* d = data_.get();
  // every object parked far above the scene, apart, until it is drawn
  for (size_t k = 0; k < objects.size(); ++k) {
    double* q = d->qpos + objects[k].qpos_adr;
    const double parked[7] = {0, 0, 1000 + 10 * static_cast<double>(k), 1, 0, 0, 0};
    std::copy(parked, parked + 7, q);
  }
  for (size_t k = 0; k < objects.size(); ++k) {
    const SceneObject& o = scene.objects[k];
    double* q = d->qpos + objects[k].qpos_adr;
    // an object resting on the table or the floor rests at its drawn size's height
    const double rise =
        o.z_given || !rand_ ? 0 : (rand_->object_scale(k) - 1) * HalfHeight(o.solid);
    for (int draw = 1;; ++draw) {
      for (int a = 0; a < 3; ++a) q[a] = Uniform(&rng_, o.low[a], o.high[a]);
      q[2] += rise;
      const double yaw = Uniform(&rng_, o.yaw[0], o.yaw[1]);
      q[3] = std::cos(yaw / 2);
      q[4] = q[5] = 0;
      q[6] = std::sin(yaw / 2);
      // clear of the arm, the fixed geoms and the objects placed before it (the later ones
      // are parked)
      double depth = 0;
      int which = -1;
      const int other = ObjectOverlap(static_cast<int>(k), &depth, &which);
      if (other < 0) break;
      if (draw >= kMaxObjectPlacementDraws) {
        return scene.source + ":" + std::to_string(o.region_line) + ": scene.objects[" +
               std::to_string(k) + "].region: no placement of '" + o.name + "' in " +
               std::to_string(kMaxObjectPlacementDraws) +
               " draws is clear of the rest at reset (the last overlaps " + GeomDescription(other) +
               ", " + FormatDouble(depth) + " m deep)";
      }
    }
  }
  return "";
}

int Env::ObjectOverlap(int object, double* depth, int* which) {
  const auto& objects = model_->physics().objects;
  mjData* d = data_.get();
  mj_kinematics(mj_, d);
  mj_collision(mj_, d);
  for (int c = 0; c < d->ncon; ++c) {
    const mjContact& con = d->contact[c];
    if (!(con.dist < -kPlacementOverlap) || IsPhantomBoxContact(mj_, d, con)) continue;
    for (size_t k = 0; k < objects.size(); ++k) {
      if (object >= 0 && static_cast<int>(k) != object) continue;
      const int g = objects[k].geom_id;
      if (con.geom1 != g && con.geom2 != g) continue;
      *depth = -con.dist;
      *which = static_cast<int>(k);
      return con.geom1 == g ? con.geom2 : con.geom1;
    }
  }
  return -1;
}

std::string Env::GeomDescription(int geom) const {
  const mjModel* m = mj_;
  const char* name = mj_id2name(m, mjOBJ_GEOM, geom);
  const std::string geom_name = name ? name : "#" + std::to_string(geom);
  const auto& scene_geom = model_->physics().scene_geom;
  if (!scene_geom.empty() && scene_geom[geom]) {
    for (const SceneBody& b : model_->physics().objects) {
      if (b.geom_id == geom) return "the object '" + b.name + "'";
    }
    return "the scene's geom '" + geom_name + "'";
  }
  const int body = m->geom_bodyid[geom];
  if (body == 0) return "the arm's geom '" + geom_name + "'";
  const char* body_name = mj_id2name(m, mjOBJ_BODY, body);
  return "the arm's body '" + std::string(body_name ? body_name : "#" + std::to_string(body)) + "'";
}

void Env::ValidateAction(ActionMode mode, const double* action, int action_length) const {
  if (!started_) {
    throw StatusError(StatusCode::kFailedPrecondition, "step before the first reset");
  }
  const ActionModeDef* def = FindActionMode(mode);
  if (!def) {
    Invalid("unknown action mode " + std::to_string(static_cast<int>(mode)) +
            " (known: " + KnownActionModes() + ")");
  }
  if (const std::string& why = model_->mode_unavailable(mode); !why.empty()) {
    throw StatusError(StatusCode::kFailedPrecondition, why);
  }
  if (def->command() == CommandKind::kToolGoal && controller_.params().action_delay > 0) {
    throw StatusError(StatusCode::kFailedPrecondition,
                      std::string(def->name()) +
                          " mode does not run with actuators.action_delay > 0 (the delay line "
                          "holds joint commands)");
  }
  const ActionSpec& spec = model_->action_spec(mode);
  if (action_length != spec.size) {
    Invalid("action: expected " + std::to_string(spec.size) + " values, got " +
            std::to_string(action_length) +
            (IsJointMode(mode) ? "" : " (" + std::string(def->name()) + ")"));
  }
  if (spec.size > 0 && !action) Invalid("action: null");
  const bool reject = def->Rejects(model_->config());
  for (int k = 0; k < spec.size; ++k) {
    if (!std::isfinite(action[k])) {
      Invalid("action[" + std::to_string(k) + "] (" + spec.names[k] + ") is not finite");
    }
    if (reject && (action[k] < spec.low[k] || action[k] > spec.high[k])) {
      Invalid("action[" + std::to_string(k) + "] (" + spec.names[k] +
              ") = " + std::to_string(action[k]) + " outside the " + def->name() + " bounds [" +
              std::to_string(spec.low[k]) + ", " + std::to_string(spec.high[k]) + "] (" +
              def->policy_name() + (mode == ActionMode::kEePos ? ")" : " reject)"));
    }
  }
}

void Env::RefreshKinematics() const {
  mj_kinematics(mj_, data_.get());
  kinematics_stale_ = false;
}

bool Env::WarningCountersRose() const {
  for (int w = 0; w < kNumDivergenceWarnings; ++w) {
    if (data_->warning[kDivergenceWarnings[w]].number != warnings_before_[w]) return true;
  }
  return false;
}

// the share of a joint's effort room (beyond the gravity compensation) that the IK reference's
// feed-forward may take; the rest is the PID's
constexpr double kIkReferenceHeadroom = 0.5;

void Env::IkReferenceSubstep(const mjModel* m, const mjData* d) {
  const ArmPhysics& physics = model_->physics();
  const int nu = physics.nu();
  const double w = model_->cartesian().ik_bandwidth, h = m->opt.timestep;
  std::fill(ref_qacc_.begin(), ref_qacc_.end(), 0.0);
  // critically damped: q'' = w^2 (target - q) + 2 w (target velocity - q'), then one scale for
  // every joint's acceleration so that each joint's feed-forward (on its own inertia) is within
  // kIkReferenceHeadroom of the effort left beside the gravity compensation, the rest left to
  // the PID. One scale for all keeps the joints' accelerations in proportion, so the tool keeps
  // to the IK's direction (a scale per joint bent the path: a 1 cm move first went 0.4 mm the
  // wrong way); a saturated PD on a double integrator is still stable.
  double scale = 1;
  for (int k = 0; k < nu; ++k) {
    const ActuatedJoint& j = physics.joints[k];
    if (k == physics.gripper) continue;
    double error = command_[k] - ref_q_[k];
    if (!j.limited && !j.slide) error = std::remainder(error, 2 * M_PI);
    const double acc = w * w * error + 2 * w * (ref_input_v_[k] - ref_v_[k]);
    ref_qacc_[j.dof_adr] = acc;
    const double bias = controller_.params().gravity_compensation ? d->qfrc_bias[j.dof_adr] : 0;
    const double room =
        std::min(controller_.effort_high()[k] - bias, bias - controller_.effort_low()[k]);
    const double need = std::fabs(acc) * d->qM[m->dof_Madr[j.dof_adr]];
    if (std::isfinite(room) && need > 0) {
      scale = std::min(scale, std::max(0.0, kIkReferenceHeadroom * room) / need);
    }
  }
  for (int k = 0; k < nu; ++k) {
    const ActuatedJoint& j = physics.joints[k];
    if (k == physics.gripper) {
      ref_command_[k] = command_[k];  // the finger keeps its own motion profile
      continue;
    }
    const double acc = (ref_qacc_[j.dof_adr] *= scale);
    ref_v_[k] += h * acc;  // semi-implicit Euler
    ref_q_[k] += h * ref_v_[k];
    ref_command_[k] = ref_q_[k];
  }
  // the inverse dynamics of the filter's acceleration (the bias force is the gravity
  // compensation's): M(q) q''_ref, with the mass matrix mj_step1 factorised
  mj_mulM(m, d, ref_force_.data(), ref_qacc_.data());
  for (int k = 0; k < nu; ++k) {
    ref_effort_[k] = k == physics.gripper ? 0.0 : ref_force_[physics.joints[k].dof_adr];
  }
}

void Env::Step(ActionMode mode, const double* action, int action_length, StepResult* result) {
  ValidateAction(mode, action, action_length);
  StepValidated(mode, action, result);
}

void Env::StepValidated(ActionMode mode, const double* action, StepResult* result) {
  assert(started_ && FindActionMode(mode) && (action || model_->action_spec(mode).size == 0));
  const mjModel* m = mj_;
  mjData* d = data_.get();
  const EnvConfig& config = model_->config();
  const Task& task = model_->task();
  const int nu = model_->nu();

  // autoreset: the step after a LAST step starts the next episode
  if (episode_over_) {
    BeginEpisode(nullptr);
    *result = StepResult();
    return;
  }

  // stage 1, the action mode: the action clipped to its bounds, then the mode's command
  const ActionModeDef& def = *FindActionMode(mode);
  const ActionSpec& spec = model_->action_spec(mode);
  bool clipped = false;
  for (int k = 0; k < spec.size; ++k) {
    const double a = std::clamp(action[k], spec.low[k], spec.high[k]);
    clipped |= a != action[k];
    action_[k] = a;
  }
  ModeInputs in;
  in.physics = &model_->physics();
  in.position = &model_->action_spec(ActionMode::kPosition);
  in.torque = &model_->action_spec(ActionMode::kTorque);
  in.cartesian = &model_->cartesian();
  in.m = m;
  in.d = d;
  const bool cartesian = !IsJointMode(mode);
  if (def.needs_jacobian()) {
    // the tool's pose and Jacobian at this state (mj_step1 recomputes the same quantities);
    // the positions only when the last step's task has not refreshed them already
    EnsureKinematics();
    mj_comPos(m, d);
  }
  // a Cartesian goal starts at the tool after a reset or a joint-mode step
  // the IK targets restart from the measured joints after a joint-mode step
  if (cartesian && !last_cartesian_) mode_state_.target_valid = false;
  last_cartesian_ = cartesian;
  def.Command(in, action_.data(), &mode_state_, command_.data());
  const CommandKind kind = def.command();
  const ActionSpec& physical = model_->action_spec(
      kind == CommandKind::kJointTarget ? ActionMode::kPosition : ActionMode::kTorque);
  // randomised action noise on the joint command (within the physical bounds)
  if (rand_ && rand_->has_action_noise() && kind != CommandKind::kToolGoal) {
    rand_->AddActionNoise(&rng_, physical.low.data(), physical.high.data(), command_.data());
  }
  // the action delay: this step applies the command given action_delay steps ago; the line
  // starts full of the rest command in the first step's mode (hold q0, or zero torque)
  bool position = kind == CommandKind::kJointTarget;
  if (const int delay = controller_.params().action_delay; delay > 0) {
    if (!delay_primed_) {
      for (int slot = 0; slot < delay; ++slot) {
        delay_position_[slot] = position;
        for (int k = 0; k < nu; ++k) delay_commands_[slot * nu + k] = position ? q0_[k] : 0.0;
      }
      delay_head_ = 0;
      delay_primed_ = true;
    }
    double* slot = delay_commands_.data() + delay_head_ * nu;
    for (int k = 0; k < nu; ++k) std::swap(slot[k], command_[k]);
    const bool given = position;
    position = delay_position_[delay_head_] != 0;
    delay_position_[delay_head_] = given;
    delay_head_ = (delay_head_ + 1) % delay;
  }
  // switching to position mode restarts the controllers (JointPositionController::starting);
  // the actuators keep their state
  if (position && !last_position_) controller_.RestartPid();
  if (!position) std::fill(pid_error_.begin(), pid_error_.end(), 0.0);
  last_position_ = position;

  // the potential of the state before the step (the progress term; off when its weight is 0)
  const double progress_weight = config.task.progress_weight;
  double potential_before = 0;
  if (progress_weight != 0) {
    EnsureKinematics();
    potential_before = task.Potential(model_->physics(), d, target_.data());
  }

  // the IK reference model (cartesian.ik_bandwidth > 0, an IK mode's joint targets): the PID
  // tracks a critically damped second-order filter of the targets instead of their step, and
  // gets the mass matrix times the filter's acceleration as a feed-forward (computed torque).
  // The filter's input velocity is the targets' motion over this step (so a target moving at a
  // steady rate is followed without the filter's lag, 2 / bandwidth); it starts from the
  // measured joints after a reset or a step in another mode.
  const double bandwidth = model_->cartesian().ik_bandwidth;
  const bool reference = position && cartesian && bandwidth > 0;
  const ArmPhysics& physics = model_->physics();
  if (reference && !ref_valid_) {
    for (int k = 0; k < nu; ++k) {
      const ActuatedJoint& j = physics.joints[k];
      ref_q_[k] = d->qpos[j.qpos_adr];
      ref_v_[k] = d->qvel[j.dof_adr];
      ref_last_target_[k] = ref_q_[k];
    }
    ref_valid_ = true;
  }
  ref_valid_ = reference;
  if (reference) {
    // the targets' velocity over this step (rad/s or m/s; an unlimited hinge the short way)
    for (int k = 0; k < nu; ++k) {
      double move = command_[k] - ref_last_target_[k];
      if (!physics.joints[k].limited && !physics.joints[k].slide)
        move = std::remainder(move, 2 * M_PI);
      ref_input_v_[k] = move / config.control_period;
      ref_last_target_[k] = command_[k];
    }
  }

  // substeps: mj_step1 -> controller writes ctrl -> mj_step2
  for (int w = 0; w < kNumDivergenceWarnings; ++w)
    warnings_before_[w] = d->warning[kDivergenceWarnings[w]].number;
  bool diverged = false;
  for (int s = 0; s < model_->substeps() && !diverged; ++s) {
    mj_step1(m, d);
    // MuJoCo 2.2's phantom box-box contacts would throw a resting cube (scene.h)
    (void)DropPhantomBoxContacts(m, d);
    if (kind == CommandKind::kToolGoal) {
      // stage 2 for the OSC modes: the operational-space efforts of this substep, then the
      // same clamp and actuator model as torque commands
      OscEffort(model_->physics(), model_->cartesian(), d, mode == ActionMode::kOscPose, q0_.data(),
                &mode_state_, command_.data());
    }
    if (reference) {
      IkReferenceSubstep(m, d);
      controller_.Substep(physics, d, position, ref_command_.data(), effort_.data(),
                          pid_error_.data(), ref_effort_.data());
    } else {
      controller_.Substep(physics, d, position, command_.data(), effort_.data(), pid_error_.data());
    }
    mj_step2(m, d);
    diverged = WarningCountersRose();
  }
  // a state MuJoCo did not catch but that is not finite is divergence too
  for (int i = 0; i < m->nq && !diverged; ++i) diverged = !std::isfinite(d->qpos[i]);
  for (int i = 0; i < m->nv && !diverged; ++i) diverged = !std::isfinite(d->qvel[i]);
  if (diverged) {
    // MuJoCo resets the data on bad numbers; make sure of a finite state whatever happened
    bool finite = true;
    for (int i = 0; i < m->nq; ++i) finite &= std::isfinite(d->qpos[i]);
    for (int i = 0; i < m->nv; ++i) finite &= std::isfinite(d->qvel[i]);
    if (!finite) mj_resetData(m, d);
  }
  // positions-derived quantities are refreshed when read (EnsureKinematics); a task that
  // reads them (the reach reward reads the site) has them refreshed now
  kinematics_stale_ = true;
  if (task.reads_kinematics()) EnsureKinematics();
  ++episode_step_;

  // task: target for the new time, reward, episode end
  task.UpdateTarget(d->time, q0_.data(), target_.data());
  StepResult r;
  r.step_type = StepType::kMid;
  r.action_clipped = clipped;
  if (diverged) {
    r.diverged = true;
    r.truncated = true;
    r.reward = config.divergence_reward;
  } else {
    const TaskOutcome outcome = task.Evaluate(model_->physics(), d, effort_.data(), target_.data());
    r.reward = outcome.reward;
    r.success = outcome.success;
    r.terminated = outcome.terminated;
    r.truncated = !r.terminated && episode_step_ >= config.max_episode_steps;
    if (progress_weight != 0) {
      // potential-based: w (gamma phi(s') - phi(s)), phi = 0 after a terminal step
      EnsureKinematics();
      const double after =
          r.terminated ? 0.0 : task.Potential(model_->physics(), d, target_.data());
      r.reward += progress_weight * (config.task.progress_gamma * after - potential_before);
    }
  }
  if (r.terminated || r.truncated) r.step_type = StepType::kLast;
  if (rand_ && rand_->has_observation_noise())
    rand_->DrawObservationNoise(&rng_, obs_noise_.data());
  r.discount = r.terminated ? 0.0 : 1.0;
  episode_over_ = r.step_type == StepType::kLast;
  *result = r;
}

StepResult Env::Step(ActionMode mode, const std::vector<double>& action) {
  StepResult r;
  Step(mode, action.data(), static_cast<int>(action.size()), &r);
  return r;
}

void Env::SetController(ControllerParams params) {
  if (rand_) {
    CheckControllerParams(model_->physics(), params, "controller");
    params = rand_->Prepare(model_->physics(), std::move(params));
  }
  controller_.SetParams(model_->physics(), std::move(params));
  ResizeDelayLine();
}

void Env::ResizeDelayLine() {
  const int delay = controller_.params().action_delay;
  delay_commands_.assign(static_cast<size_t>(delay) * model_->nu(), 0.0);
  delay_position_.assign(delay, 0);
  delay_head_ = 0;
  delay_primed_ = false;
}

void Env::StartActuators(const std::vector<double>& effort) {
  if (static_cast<int>(effort.size()) != model_->nu()) {
    throw std::invalid_argument("actuators: expected " + std::to_string(model_->nu()) +
                                " efforts, got " + std::to_string(effort.size()));
  }
  controller_.StartActuators(effort.data());
}

void Env::Observe(double* out) const {
  EnsureKinematics();
  const mjModel* m = mj_;
  const mjData* d = data_.get();
  const int nu = model_->nu();
  // the layout of ObservationSpec: qpos, qvel, effort, pid_error, ee_pos, the task's target,
  // time, step
  double* o = out;
  o = std::copy(d->qpos, d->qpos + m->nq, o);
  o = std::copy(d->qvel, d->qvel + m->nv, o);
  o = std::copy(effort_.data(), effort_.data() + nu, o);
  o = std::copy(pid_error_.data(), pid_error_.data() + nu, o);
  const double* site = d->site_xpos + 3 * model_->site_id();
  o = std::copy(site, site + 3, o);
  // the scene's objects (ArmModel::DeclareSpec's order): positions, orientations, linear and
  // angular velocities (world frame; MuJoCo's free joint gives the angular one in the body's),
  // offsets from the tool
  if (const auto& objects = model_->physics().objects; !objects.empty()) {
    const size_t n = objects.size();
    for (size_t k = 0; k < n; ++k) {
      const int b = objects[k].body_id;
      std::copy(d->xpos + 3 * b, d->xpos + 3 * b + 3, o + 3 * k);
      std::copy(d->xquat + 4 * b, d->xquat + 4 * b + 4, o + 3 * n + 4 * k);
      const double* v = d->qvel + objects[k].dof_adr;
      std::copy(v, v + 3, o + 7 * n + 3 * k);
      mju_mulMatVec(o + 10 * n + 3 * k, d->xmat + 9 * b, v + 3, 3, 3);
      for (int a = 0; a < 3; ++a) o[13 * n + 3 * k + a] = d->xpos[3 * b + a] - site[a];
    }
    o += 16 * n;
  }
  o = std::copy(target_.begin(), target_.end(), o);
  if (const int n = model_->task_state_size(); n > 0) {
    model_->task().ObserveState(model_->physics(), d, target_.data(), o);
    o += n;
  }
  *o++ = d->time;
  *o++ = episode_step_;
  if (rand_) {
    // the drawn values, then this step's observation noise on the noisy fields
    o = std::copy(rand_->drawn().begin(), rand_->drawn().end(), o);
    if (rand_->has_observation_noise()) {
      for (size_t i = 0; i < obs_noise_.size(); ++i) out[i] += obs_noise_[i];
    }
  }
}

std::vector<double> Env::Observe() const {
  std::vector<double> out(observation_size());
  Observe(out.data());
  return out;
}

}  // namespace armenv::sim
