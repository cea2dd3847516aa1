#include "env/sim/batch.h"

#include <atomic>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <string>
#include <thread>

namespace armenv::sim {

// A fixed set of worker threads running one parallel-for at a time; the calling thread takes
// part. Indices are handed out through an atomic counter, so the work split varies from run to
// run, which is harmless: each index's work is independent.
class WorkerPool {
 public:
  explicit WorkerPool(int threads) {
    for (int t = 1; t < threads; ++t) workers_.emplace_back([this] { WorkerLoop(); });
  }
  ~WorkerPool() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    for (auto& w : workers_) w.join();
  }

  // (n, fn) => fn(i) for every i in [0, n), spread over the pool; rethrows the first exception
  template <typename Fn>
  void ParallelFor(int n, const Fn& fn) {
    if (n <= 0) return;
    if (workers_.empty() || n == 1) {
      for (int i = 0; i < n; ++i) fn(i);
      return;
    }
    // publish the job (a type-erased pointer to the caller's callable: no allocation)
    {
      std::lock_guard<std::mutex> lock(mutex_);
      job_fn_ = [](const void* f, int i) { (*static_cast<const Fn*>(f))(i); };
      job_ctx_ = &fn;
      job_n_ = n;
      next_.store(0);
      active_ = static_cast<int>(workers_.size());
      error_ = nullptr;
      ++generation_;
    }
    wake_.notify_all();
    RunJob();
    // wait for the workers to finish this job
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, [this] { return active_ == 0; });
    if (error_) std::rethrow_exception(error_);
  }

 private:
  void RunJob() {
    for (int i = next_.fetch_add(1); i < job_n_; i = next_.fetch_add(1)) {
      try {
        job_fn_(job_ctx_, i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex_);
        if (!error_) error_ = std::current_exception();
      }
    }
  }

  void WorkerLoop() {
    uint64_t seen = 0;
    for (;;) {
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [&] { return stop_ || generation_ != seen; });
        if (stop_) return;
        seen = generation_;
      }
      RunJob();
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (--active_ == 0) done_.notify_one();
      }
    }
  }

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  bool stop_ = false;
  uint64_t generation_ = 0;
  int active_ = 0;
  void (*job_fn_)(const void*, int) = nullptr;
  const void* job_ctx_ = nullptr;
  int job_n_ = 0;
  std::atomic<int> next_{0};
  std::exception_ptr error_;
};

namespace {

[[noreturn]] void Invalid(const std::string& message) {
  throw StatusError(StatusCode::kInvalidArgument, message);
}

// (env id, error) => the same error with "env ID: " in front
[[noreturn]] void Rethrow(int id, const StatusError& e) {
  throw StatusError(e.code(), "env " + std::to_string(id) + ": " + e.what());
}

}  // namespace

Batch::Batch(std::shared_ptr<const ArmModel> model, int num_envs, int num_threads)
    : model_(std::move(model)), num_threads_(num_threads) {
  if (!model_) throw std::invalid_argument("Batch: null model");
  if (num_envs < 1) throw std::invalid_argument("Batch: need at least one env");
  if (num_threads < 1) throw std::invalid_argument("Batch: need at least one thread");
  envs_.reserve(num_envs);
  for (int i = 0; i < num_envs; ++i) envs_.emplace_back(model_);
  seen_.assign(num_envs, 0);
  seeds_.assign(num_envs, 0);
  for (int i = 0; i < num_envs; ++i) all_ids_.push_back(i);
  pool_ = std::make_unique<WorkerPool>(num_threads);
  Seed(0);
}

void Batch::Seed(uint64_t seed) {
  for (int i = 0; i < num_envs(); ++i) envs_[i].Seed(DeriveEnvSeed(seed, i));
}

Batch::~Batch() = default;

const Env& Batch::env(int id) const {
  if (id < 0 || id >= num_envs()) {
    throw StatusError(StatusCode::kNotFound, "unknown env id " + std::to_string(id) +
                                                 " (the batch has envs 0.." +
                                                 std::to_string(num_envs() - 1) + ")");
  }
  return envs_[id];
}

void Batch::CheckIds(const int* env_ids, int n) const {
  if (n < 0 || n > num_envs()) {
    Invalid("request names " + std::to_string(n) + " envs; the batch has " +
            std::to_string(num_envs()));
  }
  if (n > 0 && !env_ids) Invalid("null env id list");
  // unknown ids first, then repeats (a scratch flag per env, cleared again before returning)
  auto& seen = seen_;
  for (int r = 0; r < n; ++r) (void)env(env_ids[r]);
  int repeated = -1;
  for (int r = 0; r < n && repeated < 0; ++r) {
    if (seen[env_ids[r]]) repeated = env_ids[r];
    seen[env_ids[r]] = 1;
  }
  for (int r = 0; r < n; ++r) seen[env_ids[r]] = 0;
  if (repeated >= 0) Invalid("env id " + std::to_string(repeated) + " appears twice");
}

void Batch::Reset(const int* env_ids, int n, const uint64_t* seeds, const ResetOptions* options,
                  double* obs_out) {
  CheckIds(env_ids, n);
  // validate every env's options before resetting any
  if (options) {
    for (int r = 0; r < n; ++r) {
      try {
        envs_[env_ids[r]].ValidateResetOptions(options[r]);
      } catch (const StatusError& e) {
        Rethrow(env_ids[r], e);
      }
    }
  }
  const int obs_size = observation_size();
  // the defaults are valid for every model; the options were validated above
  static const ResetOptions kDefaults;
  pool_->ParallelFor(n, [&](int r) {
    Env& e = envs_[env_ids[r]];
    e.ResetValidated(seeds ? seeds + r : nullptr, options ? options[r] : kDefaults);
    if (obs_out) e.Observe(obs_out + static_cast<size_t>(r) * obs_size);
  });
}

void Batch::ResetAll(uint64_t seed, double* obs_out) {
  for (int i = 0; i < num_envs(); ++i) seeds_[i] = DeriveEnvSeed(seed, i);
  Reset(all_ids_.data(), num_envs(), seeds_.data(), nullptr, obs_out);
}

void Batch::Step(const int* env_ids, int n, ActionMode mode, const double* actions,
                 int actions_length, StepResult* results, double* obs_out) {
  CheckIds(env_ids, n);
  // each env's action has its mode's length (an unknown mode is named by ValidateAction)
  const int nu = model_->action_spec(mode).size;
  if (actions_length != n * nu) {
    Invalid("actions: expected " + std::to_string(n) + " x " + std::to_string(nu) + " = " +
            std::to_string(n * nu) + " values, got " + std::to_string(actions_length));
  }
  if (n > 0 && (!actions && nu > 0)) Invalid("null action buffer");
  if (n > 0 && !results) Invalid("null result buffer");
  // validate every env's action before stepping any
  for (int r = 0; r < n; ++r) {
    try {
      envs_[env_ids[r]].ValidateAction(mode, actions + static_cast<size_t>(r) * nu, nu);
    } catch (const StatusError& e) {
      Rethrow(env_ids[r], e);
    }
  }
  const int obs_size = observation_size();
  pool_->ParallelFor(n, [&](int r) {
    Env& e = envs_[env_ids[r]];
    e.StepValidated(mode, actions + static_cast<size_t>(r) * nu, results + r);
    if (obs_out) e.Observe(obs_out + static_cast<size_t>(r) * obs_size);
  });
}

void Batch::StepAll(ActionMode mode, const double* actions, StepResult* results, double* obs_out) {
  Step(all_ids_.data(), num_envs(), mode, actions, num_envs() * model_->action_spec(mode).size,
       results, obs_out);
}

void Batch::Observe(const int* env_ids, int n, double* obs_out) const {
  CheckIds(env_ids, n);
  if (n > 0 && !obs_out) Invalid("null observation buffer");
  const int obs_size = observation_size();
  for (int r = 0; r < n; ++r)
    envs_[env_ids[r]].Observe(obs_out + static_cast<size_t>(r) * obs_size);
}

}  // namespace armenv::sim
