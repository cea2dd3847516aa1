// Domain randomisation: the env config's `randomize:` section, its distributions, and the draws
// of one episode applied to an env's private copy of the physics (docs/env.md "Randomisation").
//
// Each entry names a quantity, one operation on its nominal value (the shared model's) and a
// distribution; an episode draws every entry once per element (body, joint, axis) from the env's
// own RNG, right after the reset noise, in a fixed order (the entries in the order of
// RandTarget, elements in model order), so a seed fixes them and results are bit-identical
// whatever the thread count or batch split. An env whose config has no entry draws nothing and
// runs on the shared model: exactly today's results.
//
//   randomize:
//     mass: {scale: {uniform: [0.8, 1.2]}}        # per body: density scale, mass and inertia
//     com: {offset: {normal: [0, 0.01], clip: [-0.02, 0.02]}, bodies: [link2]}  # m, per axis
//     damping: {scale: {log_uniform: [0.5, 2]}, shared: true}                   # per joint
//     frictionloss | armature: {value: {uniform: [0, 1]}}
//     pid_p | pid_i | pid_d: {scale: {uniform: [0.9, 1.1]}, joints: [joint1]}
//     effort_limit: {scale: {uniform: [0.8, 1.0]}}
//     gravity: {scale: {uniform: [0.95, 1.05]}}   # the magnitude; offset / value: per axis
//     actuator_lag | no_load_speed: {value: {uniform: [0.005, 0.03]}}
//     action_noise: {value: {uniform: [0, 0.05]}} # std per step, fraction of the half range
//     observation_noise: {qpos: {uniform: [0, 0.01]}, qvel: {normal: [0.02, 0.005], clip: [0, 1]}}
//     target_region: {scale: {uniform: [0.5, 1]}} # reach: fraction of each joint's range
//     object_size: {scale: {uniform: [0.8, 1.2]}, objects: [cube]}  # scene objects (scene.h)
//     object_friction: {value: {uniform: [0.5, 1.5]}}               # their sliding friction
//
// Operations: `scale` multiplies the nominal value, `offset` adds to it, `value` replaces it
// (results that must be >= 0 are clamped at 0). Distributions: `uniform: [low, high]`,
// `log_uniform: [low, high]` (0 < low), `normal: [mean, std]` with an optional `clip: [low,
// high]` (the draw is clamped into it). `bodies` / `joints` select elements (default: every
// body with mass, every actuated joint); `shared: true` draws one value for all of them.
// Physical consistency: a mass draw scales the body's density, so its inertia scales with its
// mass; a CoM offset moves the body's mass distribution rigidly (inertia about the CoM kept,
// about the body frame moved by the parallel-axis rule, as MuJoCo composes it); the model's
// derived constants are recomputed (mj_setConst).
// Scene objects (`objects` selects them by their scene names; default: all): object_size draws
// each object's first size value (a box's x edge, a cylinder's or sphere's radius, m) and scales
// the whole solid by the same ratio, shape kept, density kept (mass x ratio^3, inertia x
// ratio^5, after any mass draw); an object resting on the table or the floor rests at its drawn
// height (the placement follows the draw: with object_size the draws come before the objects
// are placed, else after). object_friction draws the object's sliding friction; its contact
// pairs (collision="predefined") follow MuJoCo's rule for two geoms (the larger friction, or
// the higher-priority geom's: a gripper's pads keep theirs). Renders show the nominal sizes.
#pragma once

#include <mujoco/mujoco.h>

#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "base/mujoco/mujoco_handles.h"
#include "env/sim/controller.h"
#include "env/sim/spec.h"
#include "mjcf/model/distribution.h"

namespace armenv::sim {

// the distributions are the model layer's (mjcf/model/distribution.h), shared with the
// spec-level draws of `armenv model draw`
using model::DistKind;
using model::Distribution;
using model::DistributionCdf;
using model::DistributionHigh;
using model::DistributionLow;
using model::Draw;
using model::ReadDistribution;
using model::StandardNormal;
using model::WriteDistribution;

// what an entry randomises, in draw order
enum class RandTarget {
  kMass,
  kCom,
  kDamping,
  kFrictionloss,
  kArmature,
  kPidP,
  kPidI,
  kPidD,
  kEffortLimit,
  kGravity,
  kActuatorLag,
  kNoLoadSpeed,
  kTargetRegion,
  kActionNoise,
  kObservationNoise,
  kObjectSize,
  kObjectFriction,
};
using RandOp = model::DrawOp;  // scale, offset or value (the spec draws' too)

struct RandEntry {
  RandTarget target = RandTarget::kMass;
  RandOp op = RandOp::kScale;
  Distribution dist;
  std::vector<std::string> names;  // bodies or joints; empty = all
  bool shared = false;             // one draw for every element
  std::string field;               // observation_noise: the observation field
  int line = 0;                    // 1-based line of the entry in its file
};

struct RandomizeConfig {
  std::string source;              // the file, for messages
  std::vector<RandEntry> entries;  // sorted by target (observation noise by field order)
  bool empty() const { return entries.empty(); }
};

// (source, the `randomize` node, out) => entries parsed and checked (syntax, distributions,
// operations allowed for the quantity); throws std::invalid_argument "source:line: randomize.KEY:
// message"
void ReadRandomizeYaml(const std::string& source, const YAML::Node& node, RandomizeConfig* out);
// (path) => the entries of a randomisation file (`--randomize FILE`): the section's map at top
// level, or under one top-level key `randomize`; throws std::invalid_argument naming the file
[[nodiscard]] RandomizeConfig LoadRandomizeFile(const std::string& path);
// (config) => the section's YAML lines ("randomize:\n  ..."), read back to the same entries
std::string WriteRandomizeYaml(const RandomizeConfig& config);
// (target) => its key ("mass", "observation_noise", ...)
const char* RandTargetName(RandTarget target);

// The plan: the entries resolved against one model (element ids, observation fields of the
// drawn values). Constant, part of ArmModel.
class RandomizePlan {
 public:
  RandomizePlan() = default;
  // (config, physics, nominal controller gains count, the observation fields so far) => plan;
  // throws std::invalid_argument naming the entry's line and the unknown body / joint / field,
  // or a quantity the model cannot randomise (an effort limit that is infinite, gains absent)
  RandomizePlan(const RandomizeConfig& config, const ArmPhysics& physics, bool has_gains,
                const ObservationSpec& spec);

  bool empty() const { return items_.empty(); }
  // whether the episode draws change the mjModel (the env then holds a private copy)
  bool changes_model() const { return changes_model_; }
  // the drawn values' observation fields (appended after episode_step), one per entry:
  // "dr_<key>" (observation noise: "dr_observation_noise_<field>")
  const std::vector<FieldDecl>& fields() const { return fields_; }
  int drawn_size() const { return drawn_size_; }

  struct Item {
    RandEntry entry;
    std::vector<int> ids;  // body ids, actuator indices, or observation offsets
    int size = 0;          // values in the drawn field
    int obs_offset = 0;    // observation noise: the field's offset
    int obs_size = 0;      //   and size
  };
  const std::vector<Item>& items() const { return items_; }

 private:
  std::vector<Item> items_;
  std::vector<FieldDecl> fields_;
  int drawn_size_ = 0;
  bool changes_model_ = false;
};

// One env's randomised state: its private model (when the plan changes the model), the drawn
// values, the noise levels. Made once per env; Draw allocates nothing.
class Randomizer {
 public:
  // (plan, the shared physics) => state (private mjModel copy and scratch mjData when needed)
  Randomizer(const RandomizePlan* plan, const ArmPhysics& physics, int observation_size);

  // (nominal controller parameters) => kept as the draws' nominal values, and sized for the
  // plan (empty lags or speeds the plan draws become nu zeros); SetController calls it
  ControllerParams Prepare(const ArmPhysics& physics, ControllerParams params);

  // (shared physics, controller, rng) => one episode's draws applied: the private model's
  // fields from the nominal ones, the controller's gains, limits and actuators; no allocation
  void Draw(const ArmPhysics& physics, Controller* controller, std::mt19937_64* rng);

  // the model the env steps (the private copy, or the shared one)
  const mjModel* model(const ArmPhysics& physics) const;
  // scratch data on the private model (the reach target's draws), null without one
  mjData* scratch() const { return scratch_.get(); }
  // the drawn values (drawn_size), in the order of the plan's fields
  const std::vector<double>& drawn() const { return drawn_; }
  // target_region's fraction of each joint's range (1 without the entry)
  double target_region() const { return target_region_; }
  // whether the plan draws object sizes (the env then places the objects after the draws)
  bool draws_object_sizes() const { return draws_object_sizes_; }
  // (object index) => its drawn size over its nominal one (1 without object_size)
  double object_scale(int object) const { return object_scale_[object]; }
  // (rng, out (observation_size)) => one step's observation noise drawn into out (0 where none)
  void DrawObservationNoise(std::mt19937_64* rng, double* out) const;
  bool has_observation_noise() const { return has_obs_noise_; }
  // (rng, physical bounds, command (nu)) => action noise added (clamped to the bounds)
  void AddActionNoise(std::mt19937_64* rng, const double* low, const double* high,
                      double* command) const;
  bool has_action_noise() const { return has_action_noise_; }

 private:
  const RandomizePlan* plan_ = nullptr;
  ControllerParams nominal_;  // the controller's parameters before the draws
  ModelPtr model_;            // private copy, null when the plan leaves the model alone
  DataPtr scratch_;
  std::vector<double> drawn_;
  std::vector<double> obs_sigma_;                 // (observation_size) std per value, 0 = none
  std::vector<double> action_sigma_;              // (nu) std, fraction of the half range
  std::vector<double> effort_low_, effort_high_;  // (nu) scratch for the controller
  double target_region_ = 1;
  std::vector<double> object_scale_;  // (objects) drawn size / nominal size
  bool draws_object_sizes_ = false;
  bool has_obs_noise_ = false;
  bool has_action_noise_ = false;
};

}  // namespace armenv::sim
