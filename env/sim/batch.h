// A batch of N envs over one shared ArmModel, stepped on a pool of std::threads.
//
// Requests name the envs they touch by id (0 .. num_envs-1) and write into caller-owned,
// preallocated, contiguous buffers with a leading request dimension: row r of `actions`,
// `results` and `obs_out` belongs to env_ids[r]. Nothing is allocated per call.
//
// Every request is validated completely before any env is touched: an unknown id
// (StatusError kNotFound), a repeated id, a wrong buffer length, a non-finite action or an
// out-of-range torque under torque_policy reject (kInvalidArgument), a step before the env's
// first reset or position mode without gains (kFailedPrecondition) throws, and then no env has
// changed. The next valid request works normally. Batch checks what is its own (ids, buffer
// lengths) and runs Env's checks (Env::ValidateAction, Env::ValidateResetOptions) on every env
// first; the envs then step without checking again. Batch is the validating layer of the LCM
// server too: the server checks only the wire (see env/net/server.h).
//
// A Batch serves one caller at a time (calls must not overlap); it parallelises inside a call.
//
// Determinism: env i reset through ResetAll(seed) uses DeriveEnvSeed(seed, i) (= seed + i, as
// Gymnasium's SyncVectorEnv seeds its envs); every env's
// trajectory depends only on its own seed, options and actions, so results are bit-identical
// for any thread count, batch size, id order or split of the ids over requests.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "env/sim/env.h"

namespace armenv::sim {

class WorkerPool;

class Batch {
 public:
  // (model, number of envs >= 1, worker threads >= 1; 1 runs everything on the caller's thread)
  // Throws std::invalid_argument for counts < 1.
  Batch(std::shared_ptr<const ArmModel> model, int num_envs, int num_threads = 1);
  ~Batch();
  Batch(const Batch&) = delete;
  Batch& operator=(const Batch&) = delete;

  int num_envs() const { return static_cast<int>(envs_.size()); }
  int num_threads() const { return num_threads_; }
  int observation_size() const { return model_->observation_spec().size; }
  // the length of a joint mode's action (nu); a mode's own is model().action_spec(mode).size
  int action_size() const { return model_->nu(); }
  const ArmModel& model() const { return *model_; }
  const std::shared_ptr<const ArmModel>& model_ptr() const { return model_; }
  // direct access to one env (throws StatusError kNotFound for a bad id)
  const Env& env(int id) const;

  // (env ids (n), seeds (n, or null: every listed env continues its own RNG stream, as
  // Env::ResetUnseeded), options (n, or null for defaults), obs_out (n x observation_size, or
  // null)) => each listed env reset; observations written row by row.
  void Reset(const int* env_ids, int n, const uint64_t* seeds, const ResetOptions* options,
             double* obs_out);

  // (batch seed, obs_out (num_envs x observation_size, or null)) => env i reset with
  // DeriveEnvSeed(seed, i)
  void ResetAll(uint64_t seed, double* obs_out = nullptr);

  // (env ids (n), mode, actions (n x action_size, row-major; actions_length must be
  // n * action_size), results (n), obs_out (n x observation_size, or null)) => one step of each
  // listed env in `mode`; autoreset as in Env::Step.
  void Step(const int* env_ids, int n, ActionMode mode, const double* actions, int actions_length,
            StepResult* results, double* obs_out);

  // (seed) => env i's RNG stream restarts from DeriveEnvSeed(seed, i), no env is reset (what
  // unseeded resets and autoresets draw from; the constructor calls Seed(0))
  void Seed(uint64_t seed);

  // (mode, actions (num_envs x action_size), results (num_envs), obs_out or null) => every env
  void StepAll(ActionMode mode, const double* actions, StepResult* results, double* obs_out);

  // (env ids (n), obs_out (n x observation_size)) => current observations, no stepping
  void Observe(const int* env_ids, int n, double* obs_out) const;

 private:
  // => throws unless every id is known and appears once
  void CheckIds(const int* env_ids, int n) const;

  std::shared_ptr<const ArmModel> model_;
  std::vector<Env> envs_;
  int num_threads_ = 1;
  std::unique_ptr<WorkerPool> pool_;
  mutable std::vector<uint8_t> seen_;  // (num_envs) scratch for the duplicate check
  std::vector<int> all_ids_;           // (num_envs) 0 .. num_envs-1
  std::vector<uint64_t> seeds_;        // (num_envs) scratch for ResetAll
};

}  // namespace armenv::sim
