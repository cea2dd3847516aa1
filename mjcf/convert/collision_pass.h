// Passes over a finished MJCF model (stage 2) that change its collision geometry:
//
//   - UseCapsuleColliders: `urdf2mjcf --collision-shapes capsule`.
//   - PruneCollisions: `urdf2mjcf --prune-collisions`, a self-collision matrix in the manner of
//     MoveIt's setup assistant. It compiles the model in MuJoCo, samples configurations within
//     the joint limits, and writes a `<contact><exclude>` for every body pair that MuJoCo would
//     otherwise test and that
//       adjacent  is a parent and its child (MoveIt's "Adjacent": a joint holds them together;
//                 MuJoCo's parent filter skips most such pairs itself, but not those whose
//                 parent is welded to the world, e.g. a fixed base and the first link), or
//                 bodies welded together,
//       always    touches at rest (qpos0) and in every sample (mounted parts, overlapping shells),
//       never     touches in none of the samples;
//     every other pair is kept and listed in a comment with how often it touched (with
//     explicit_pairs, written as <pair>s of its geoms under collision="predefined" instead).
//     Each exclude carries a comment saying how it was decided. The same model, samples and seed
//     give the same excludes (the sampler draws from std::mt19937_64 with its own uniform mapping).
// "Touches" means MuJoCo's mj_collision reports a contact between a geom of each body.
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <mujoco/mujoco.h>

#include "mjcf/convert/mjcf_ir.h"
#include "mjcf/convert/urdf_to_mjcf.h"

namespace armenv::convert {

// (model) => every collision cylinder replaced by a capsule of the same radius and half-length.
// Visual geoms and inertials are untouched (inertials are explicit; inertiafromgeom is off).
void UseCapsuleColliders(MjcfModel* model);

enum class PairDecision { kAdjacent, kAlways, kNever, kKept };

// what pruning found for one body pair (bodies named as in the MJCF)
struct PairVerdict {
  std::string body1;
  std::string body2;
  PairDecision decision = PairDecision::kKept;
  bool filtered = false;  // MuJoCo's own filters skip the pair (welded, or parent filter)
  bool at_rest = false;   // in contact at qpos0
  int hits = 0;           // samples (qpos0 not counted) with a contact between the two bodies
};

struct PruneReport {
  int samples = 0;
  uint64_t seed = 0;
  std::vector<PairVerdict> pairs;  // every pair MuJoCo would test, plus the adjacent ones
};

// (model, options, folder its relative mesh files are in, name for messages) => the excludes and
// notes appended to `model`, and what was decided per pair. Throws ConvertError when the model
// does not compile or a sample fills MuJoCo's contact buffer.
PruneReport PruneCollisions(MjcfModel* model, const PruneOptions& options,
                            const std::string& mesh_directory, const std::string& source);

// (model, random engine) => qpos (nq): qpos0, with every hinge and slide drawn uniformly within
// its range (unlimited hinges within [-pi, pi], unlimited slides and free joints at qpos0) and
// joint equalities (URDF mimic) applied. The sampler PruneCollisions uses; tests draw fresh
// samples with it.
void SampleConfiguration(const mjModel* m, std::mt19937_64* rng, double* qpos);

}  // namespace armenv::convert
