// One environment: per-env data (mjData, PID states, RNG, episode counters) over a shared,
// constant ArmModel. reset / step / observe follow docs/env.md ("The model and the step",
// "Actions, validation and episodes", "Determinism and seeding"):
//
//   - Step: control_period / timestep substeps, each `mj_step1` -> controller writes ctrl ->
//     `mj_step2` (never mjcb_control); the Controller (controller.h) runs on every substep: in
//     position mode the PID of every actuated joint with dt = timestep (with
//     EnvConfig::gravity_compensation, plus the joint's qfrc_bias of that substep), the effort
//     clamped to the actuator's limits, then any actuator lag; the Task (task.h) gives the
//     target, the reward and the termination; after the
//     last substep the site positions are stale (they are those of the last mj_step1): they are
//     refreshed with `mj_kinematics` only when something reads them (the reach reward, Observe,
//     data()), once per step, so an unobserved step skips it and an observation is
//     bit-identical either way. Hence Observe and data() are const but not safe to call on the
//     same env from two threads at once (different envs are independent).
//   - Episodes: every StepResult carries terminated, truncated, step_type and discount
//     (dm_env). max_episode_steps truncates. After a LAST step the next Step is an autoreset: it
//     ignores the action (it is still validated), starts a new episode with the env's RNG where
//     it left off, and returns step_type kFirst, reward 0, discount 1.
//   - Seeding: every env has one RNG stream. Reset(seed) restarts it from `seed`; ResetUnseeded
//     and autoresets draw from it where it left off, so Reset(s) then ResetUnseeded() is
//     reproducible. Before any Reset(seed) the stream is Seed()'s (the constructor seeds 0).
//   - Actions go through the stage chain (action_modes.h): the mode (its ActionModeDef in the
//     registry) turns the action into a command (joint targets, efforts or a tool goal), the
//     Controller into efforts, the actuator model into ctrl. Each mode's ActionSpec bounds are
//     finite. A value outside them is clipped (the mode's policy, torque_policy or
//     position_policy, is clip; StepResult::action_clipped says so) or rejected (reject; ee_pos
//     always). Normalized modes map [-1, 1] linearly onto the torque or position bounds, after
//     that clip or rejection; the Cartesian modes' goal is the measured tool pose plus the
//     move, and their IK targets restart from the measured joints at every reset and at the
//     first Cartesian step after a joint-mode step.
//   - Divergence: when MuJoCo's warning counters mjWARN_BADQPOS/BADQVEL/BADQACC (or BADCTRL, a ctrl
//     beyond mjMAXVAL = 1e10 that MuJoCo zeroes) rise during a step
//     (or qpos/qvel stop being finite), the step reports diverged = true, truncated = true, the
//     configured divergence_reward, and the episode ends. No NaN ever reaches ctrl or leaves Env.
//   - Reset restores the full state: mj_resetData (qpos, qvel, act, ctrl, qacc_warmstart, time,
//     warning counters, all of mjData's buffer), PID states, RNG and counters, so a reset after
//     anything is bit-identical to a reset of a fresh Env with the same seed and options.
//   - Step before the first Reset throws StatusError(kFailedPrecondition); Observe before it writes
//     the model's default state (qpos0) with time 0 and a zero target.
//   - Errors: bad input throws StatusError and leaves the env exactly as it was. Env is the one
//     layer that validates a step's content (mode, action length, finiteness, bounds under
//     reject, stepped before reset) and a reset's options (sizes, finiteness): Batch runs the
//     same checks (ValidateAction, ValidateResetOptions) for every env of a request before
//     touching any and then steps without checking again; the server checks only the wire.
// No memory is allocated in Step or Observe.
#pragma once

#include <cstdint>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "base/mujoco/mujoco_handles.h"
#include "base/vocab/status.h"
#include "env/sim/arm_model.h"
#include "env/sim/controller.h"
#include "env/sim/randomize.h"

namespace armenv::sim {

// bad input throws base/vocab's StatusError: kInvalidArgument (NaN/inf, wrong length, an
// out-of-range value under reject), kFailedPrecondition (step before reset, a mode the model
// cannot serve); Batch adds kNotFound (unknown env id)

// number of MuJoCo warning counters watched for divergence (see Env)
inline constexpr int kNumDivergenceWarnings = 4;

// dm_env's StepType
enum class StepType : int8_t { kFirst = 0, kMid = 1, kLast = 2 };

struct StepResult {
  double reward = 0;
  double discount = 1;  // 0 when terminated, else 1 (truncation and divergence keep 1)
  StepType step_type = StepType::kFirst;
  bool terminated = false;  // the task ended the episode (reach success)
  bool truncated = false;   // max_episode_steps reached, or divergence
  bool diverged = false;    // MuJoCo flagged bad qpos/qvel/qacc during this step
  bool success = false;     // reach: within success_threshold after this step
  // some action value was outside its mode's bounds and clipped (never under kReject; false on
  // an autoreset step, whose action is ignored)
  bool action_clipped = false;
};

struct ResetOptions {
  // initial qpos (nq); empty = qpos0 plus the configured reset noise
  std::vector<double> qpos;
  // initial qvel (nv); empty = zero
  std::vector<double> qvel;
  // task target: reach 3 (a point, m), track ignored; empty = drawn from the env's RNG
  std::vector<double> target;
  // the scene's objects' poses (7 per object, the config's order: position x y z, m, world;
  // quaternion w x y z, normalised here, not zero); empty = each drawn in its region. The
  // objects are placed this way whether qpos is given or not (qpos's entries of the objects'
  // free joints are replaced), so a joint's start never pins them; restoring a whole state
  // gives both.
  std::vector<double> objects;
};

// scene objects at reset: each drawn placement is tested with MuJoCo's own collision detection
// (the model's contacts: mj_kinematics, mj_collision) against the arm at its reset pose, the
// table, the obstacles and the objects placed before it; a draw in contact deeper than
// kPlacementOverlap is drawn again, at most kMaxObjectPlacementDraws times, and then the reset
// fails with INVALID_ARGUMENT naming the object, its scene.objects[i].region (file and line) and
// what it overlaps, the env unchanged. Given placements (ResetOptions::objects) that overlap so
// or lie outside the workspace (cartesian.workspace) fail the same way.
inline constexpr int kMaxObjectPlacementDraws = 100;
// m of penetration that makes an overlap: a resting contact's own (under 0.1 mm, sim_scene_test
// and sim_grasp_test) passes, so a state read back from an episode can be given again
inline constexpr double kPlacementOverlap = 1e-3;

// (batch seed, env index) => the seed of env `index` of a batch seeded `seed`: seed + index
// (mod 2^64), the rule of Gymnasium's SyncVectorEnv and EnvPool, used by Batch::ResetAll,
// `armenv rollout`, the server and both clients. Streams stay unrelated because Env hashes
// every seed (splitmix64) before seeding its engine.
uint64_t DeriveEnvSeed(uint64_t seed, uint64_t index);

class Env {
 public:
  explicit Env(std::shared_ptr<const ArmModel> model);

  Env(const Env&) = delete;
  Env& operator=(const Env&) = delete;
  Env(Env&&) = default;
  Env& operator=(Env&&) = default;

  const ArmModel& model() const { return *model_; }
  // the mjModel this env steps: the shared one, or its private copy holding this episode's
  // randomised masses, inertias, damping, ... (randomize.h)
  const mjModel* mj() const { return mj_; }
  // the randomised state (null when the config randomises nothing)
  const Randomizer* randomizer() const { return rand_.get(); }
  // the env's data, with positions-derived quantities (xpos, site_xpos, ...) current
  const mjData* data() const {
    EnsureKinematics();
    return data_.get();
  }
  int observation_size() const { return model_->observation_spec().size; }
  // the length of a joint mode's action (nu); each mode's is model().action_spec(mode).size
  int action_size() const { return model_->nu(); }

  // (seed, options) => new episode; the RNG is seeded with `seed`; the reach target and the
  // reset noise are drawn from it. Throws StatusError(kInvalidArgument) for options of the wrong
  // size or non-finite values (state unchanged then).
  void Reset(uint64_t seed, const ResetOptions& options = {});

  // (options) => new episode drawn from the env's RNG where it left off (Gymnasium's
  // reset(seed=None)); throws as Reset does
  void ResetUnseeded(const ResetOptions& options = {});

  // (seed) => the RNG stream restarts from `seed` without a new episode (what the next
  // ResetUnseeded or autoreset draws from)
  void Seed(uint64_t seed);

  // (mode, action (the mode's length), result) => one env step. Throws StatusError, state
  // unchanged: kInvalidArgument for an unknown mode, a wrong length, NaN/inf, or (kReject) a
  // value outside the mode's bounds; kFailedPrecondition before the first Reset, or for a mode
  // the model cannot serve (ArmModel::mode_unavailable says why: a position or IK mode without
  // gains, normalized_torque or OSC without finite effort limits, a pose mode on < 6 joints).
  void Step(ActionMode mode, const double* action, int action_length, StepResult* result);
  StepResult Step(ActionMode mode, const std::vector<double>& action);

  // (options) => nothing; throws as Reset would, without touching anything
  void ValidateResetOptions(const ResetOptions& options) const;

  // (action, mode) => nothing; throws as Step would, without touching anything
  void ValidateAction(ActionMode mode, const double* action, int action_length) const;

  // (params) => this env's controller runs with these gains, lags and feed-forward from now on
  // (the model's defaults are ArmModel::controller()); no recompiling, other envs unchanged.
  // Throws std::invalid_argument (env unchanged) for wrong counts, bad gains or lags. The PID
  // states restart. A model without gains keeps refusing position modes.
  void SetController(ControllerParams params);
  const ControllerParams& controller() const { return controller_.params(); }
  // (effort (nu)) => the actuator lags continue from `effort` instead of starting at their
  // first input (call after Reset: `armenv tune`'s open loop starts them at the hold torque).
  // Throws std::invalid_argument for a wrong count.
  void StartActuators(const std::vector<double>& effort);

  // (out (observation_size)) => the current observation
  void Observe(double* out) const;
  std::vector<double> Observe() const;

  // camera observations live beside the env, not in it: a render::Camera (env/render/camera.h)
  // of model().mj() draws data(), which is always current

  // state accessors
  bool started() const { return started_; }
  bool episode_over() const { return episode_over_; }
  int episode_step() const { return episode_step_; }
  int64_t episodes() const { return episodes_; }  // episodes started (resets + autoresets)
  const std::vector<PidState>& pid_states() const { return controller_.pid_states(); }
  const double* target() const { return target_.data(); }  // (target_size)
  // applied effort per actuator at the last substep (nu)
  const double* effort() const { return effort_.data(); }

 private:
  // Batch validates every env of a request (ValidateAction, ValidateResetOptions) before it
  // touches any, then calls these, which do not check again (debug builds assert)
  friend class Batch;
  // (mode, action (the mode's length), result) => Step after ValidateAction passed
  void StepValidated(ActionMode mode, const double* action, StepResult* result);
  // (seed or null: unseeded, options) => Reset / ResetUnseeded after ValidateResetOptions passed
  void ResetValidated(const uint64_t* seed, const ResetOptions& options);

  // () => mj_kinematics on the current qpos when a step left it stale (see Step)
  void EnsureKinematics() const {
    if (kinematics_stale_) RefreshKinematics();
  }
  void RefreshKinematics() const;
  // (options or null) => new episode from the current RNG state
  void BeginEpisode(const ResetOptions* options);
  // () => the scene's objects placed in their regions by draws from the env's RNG (qpos), each
  // clear of the arm, the fixed geoms and the objects before it; "" or the error (then qpos
  // holds the failed draws)
  std::string PlaceObjects();
  // (object index or -1: any) => the first geom a placed object overlaps deeper than
  // kPlacementOverlap (MuJoCo's contacts at the current qpos), or -1; *depth its depth, m;
  // *object the object in contact
  int ObjectOverlap(int object, double* depth, int* which);
  // (geom) => how messages name it: "the arm's body 'B'", "the scene's geom 'G'", ...
  std::string GeomDescription(int geom) const;
  bool WarningCountersRose() const;

  std::shared_ptr<const ArmModel> model_;
  std::unique_ptr<Randomizer> rand_;  // per-episode draws and the private model, or null
  const mjModel* mj_ = nullptr;       // the model stepped: model_->mj() or rand_'s copy
  std::vector<double> obs_noise_;     // (observation_size) this step's observation noise
  DataPtr data_;
  std::mt19937_64 rng_;
  // with scene objects: the state before a reset, restored when the placement fails
  DataPtr backup_;
  std::mt19937_64 rng_backup_;
  std::vector<double> target_backup_;
  Controller controller_;          // gains, PID and lag states
  std::vector<double> effort_;     // (nu) applied ctrl at the last substep
  std::vector<double> pid_error_;  // (nu) PID error at the last substep
  std::vector<double> command_;    // (nu) the mode's command: targets or efforts
  std::vector<double> action_;     // (6 or nu) scratch: the action clipped to its bounds
  ModeState mode_state_;           // the Cartesian modes' tool goal and solver scratch
  bool last_cartesian_ = false;    // the last step was in a Cartesian mode (its goal holds)
  std::vector<double> target_;     // (target_size) current task target
  std::vector<double> q0_;         // (nu) actuated-joint positions at the episode start
  int warnings_before_[kNumDivergenceWarnings] = {0, 0, 0, 0};
  // () => the delay line sized for the controller's action_delay (emptied)
  void ResizeDelayLine();
  std::vector<double> delay_commands_;   // (action_delay x nu) commands waiting, a ring
  std::vector<uint8_t> delay_position_;  // (action_delay) whether each was a position command
  int delay_head_ = 0;                   // the oldest slot
  bool delay_primed_ = false;            // the line holds this episode's commands
  bool last_position_ = false;           // the last step applied a position command
  bool started_ = false;
  // the last Step's final qpos has not been through mj_kinematics yet
  mutable bool kinematics_stale_ = false;
  bool episode_over_ = false;
  int episode_step_ = 0;
  int64_t episodes_ = 0;
};

}  // namespace armenv::sim
