// `import armenv`: the in-process batch of envs for Python (docs/python_module.md); the LCM
// client and pool it also holds are net_module.cc's.
//
// armenv.Batch is the LCM server's backend (net::SimBackend over sim::Batch: C++ threads, one
// shared ArmModel) called directly, without the wire: the same model loading and config
// overrides as `armenv serve` (tools/common/env_flags.h), the same spec, the same request checks
// (net::CheckResetOptions, CheckActionLength, CheckSeedCount) and the same env checks (sim::Batch,
// sim::Env), so for the same config and seeds its observations, rewards and episode ends are the
// server's bit for bit and its errors carry the server's messages.
//
//   - Numbers cross as numpy arrays: actions are read in place from the caller's float64 array
//     (C order; another order is copied once), results are written into arrays the Batch owns
//     and allocated once (obs (num_envs x obs_dim), reward, ...). A call returns those arrays
//     (rows 0..n-1 when it names n envs): they are overwritten by the next call, copy to keep.
//   - The GIL is released while envs step or reset: other Python threads run meanwhile, and
//     send(actions) returns at once while the batch steps on its own thread; recv() waits.
//   - Errors: a request the server would refuse raises armenv.StatusError (a RuntimeError; str
//     "INVALID_ARGUMENT: <the server's message>", .status the code, .message the text) and
//     changes no env; a wrong type or dtype raises TypeError; loading a bad model or config
//     raises ValueError naming the file, line and field. Every call after close() raises
//     RuntimeError (close() itself may be repeated). Never a crash.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <condition_variable>
#include <cstdint>
#include <exception>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "base/vocab/action_mode.h"
#include "base/vocab/status.h"
#include "env/net/server.h"
#include "env/net/sim_backend.h"
#include "env/net/spec_document.h"
#include "env/net/wire.h"
#include "env/sim/arm_model.h"
#include "tools/common/env_flags.h"
#include "tools/python/net_module.h"

namespace py = pybind11;

namespace armenv::python {
namespace {

// (py object) => a StatusError-free message of its type, "int64", "list", ...
std::string TypeName(const py::handle& obj) {
  if (py::isinstance<py::array>(obj)) {
    return py::str(py::reinterpret_borrow<py::array>(obj).dtype()).cast<std::string>();
  }
  return py::str(obj.get_type().attr("__name__")).cast<std::string>();
}

// a numpy view of `count` rows of a buffer the Batch owns (base keeps the owner alive)
template <class T>
py::array RowsView(const py::array_t<T>& whole, int count) {
  if (count == whole.shape(0)) return whole;
  std::vector<py::ssize_t> shape(whole.shape(), whole.shape() + whole.ndim());
  std::vector<py::ssize_t> strides(whole.strides(), whole.strides() + whole.ndim());
  shape[0] = count;
  return py::array(whole.dtype(), shape, strides, whole.data(), whole);
}

class Batch {
 public:
  // (MJCF path, ros_control YAML or "", env config YAML or "", task or "", reward or "",
  // max_episode_steps or unset, randomisation file or "", envs >= 1, threads >= 1 (0: the
  // machine's cores, at most envs), base seed) => a batch as `armenv serve` with those flags
  // would host it. Throws std::invalid_argument (ValueError) for bad input.
  Batch(const std::string& model, const std::string& controllers, const std::string& config,
        const std::string& task, const std::string& reward, int max_episode_steps,
        const std::string& randomize, int num_envs, int num_threads, uint64_t seed) {
    if (num_envs < 1) {
      throw std::invalid_argument("num_envs must be >= 1, got " + std::to_string(num_envs));
    }
    if (num_threads < 0) {
      throw std::invalid_argument("num_threads must be >= 1 (0: the machine's cores), got " +
                                  std::to_string(num_threads));
    }
    if (num_threads == 0) {
      num_threads =
          std::min(num_envs, static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));
    }
    cli::EnvFlags flags;
    flags.model = model;
    flags.controllers = controllers;
    flags.config = config;
    flags.task = task;
    flags.reward = reward;
    flags.max_episode_steps = max_episode_steps;
    flags.randomize = randomize;
    sim::EnvConfig env_config;
    // the flags' usage errors, without the "--" of a command line
    if (std::string e = cli::ResolveEnvConfig(flags, &env_config); !e.empty()) {
      throw std::invalid_argument(e);
    }
    auto arm = sim::ArmModel::Load(model, controllers, env_config);
    warnings_ = arm->warnings();
    backend_ = std::make_unique<net::SimBackend>(arm, num_envs, num_threads, seed);
    num_threads_ = num_threads;
    const net::EnvSpec& s = backend_->spec();
    // the result buffers, allocated once
    obs_ = py::array_t<double>({num_envs, s.obs_dim});
    reward_ = py::array_t<double>(num_envs);
    discount_ = py::array_t<double>(num_envs);
    terminated_ = py::array_t<bool>(num_envs);
    truncated_ = py::array_t<bool>(num_envs);
    diverged_ = py::array_t<bool>(num_envs);
    success_ = py::array_t<bool>(num_envs);
    clipped_ = py::array_t<bool>(num_envs);
    step_type_ = py::array_t<int8_t>(num_envs);
    episode_step_ = py::array_t<int32_t>(num_envs);
    obs_ptr_ = obs_.mutable_data();
    reward_ptr_ = reward_.mutable_data();
    discount_ptr_ = discount_.mutable_data();
    terminated_ptr_ = terminated_.mutable_data();
    truncated_ptr_ = truncated_.mutable_data();
    diverged_ptr_ = diverged_.mutable_data();
    success_ptr_ = success_.mutable_data();
    clipped_ptr_ = clipped_.mutable_data();
    step_type_ptr_ = step_type_.mutable_data();
    episode_step_ptr_ = episode_step_.mutable_data();
    results_.resize(num_envs);
    all_ids_.resize(num_envs);
    for (int i = 0; i < num_envs; ++i) all_ids_[i] = i;
    int max_action = 1;
    for (const net::ModeSpec& m : s.modes) max_action = std::max(max_action, m.size());
    send_actions_.reserve(static_cast<size_t>(num_envs) * max_action);
    Observe(py::none());  // the buffers hold the default state, never garbage
    worker_ = std::thread([this] { WorkerLoop(); });
  }

  ~Batch() { Shutdown(); }

  // () => the spec as a server's spec_reply_t carries it: its header (a local batch has no
  // name, hash or incarnation, and no request limit) and "spec", the env's declared spec as the
  // very document a server sends (net::EncodeSpecDocument), which armenv_client.Spec parses as
  // it parses a server's
  py::dict Spec() const {
    const net::EnvSpec& s = spec();
    py::dict d;
    d["server_name"] = "local";
    d["protocol_version"] = net::kProtocolVersion;
    d["spec_hash"] = 0;
    d["incarnation_id"] = 0;
    d["num_envs"] = s.num_envs;
    d["max_envs_per_request"] = s.num_envs;  // no message limit in process
    d["spec"] = net::EncodeSpecDocument(s);
    return d;
  }

  // (env ids or None: all, seeds (one int per env, any int: taken mod 2^64) or None: every
  // env continues its own stream, options {name: value} or None) => obs (n x obs_dim)
  py::array Reset(const py::object& env_ids, const py::object& seeds, const py::object& options) {
    Busy busy(this);
    const std::vector<int32_t>& ids = Ids(env_ids);
    const int n = static_cast<int>(ids.size());
    std::vector<int64_t> seed_values;
    if (!seeds.is_none()) {
      if (!py::isinstance<py::sequence>(seeds) || py::isinstance<py::str>(seeds)) {
        throw py::type_error("seeds must be a sequence of ints or None, got " + TypeName(seeds));
      }
      for (const py::handle& s : py::reinterpret_borrow<py::sequence>(seeds)) {
        if (!py::isinstance<py::int_>(s) || py::isinstance<py::bool_>(s)) {
          throw py::type_error("seeds must be ints, got " + TypeName(s));
        }
        // any int, as its value mod 2^64 (the wire's int64 carries the same bits)
        seed_values.push_back(static_cast<int64_t>(PyLong_AsUnsignedLongLongMask(s.ptr())));
      }
      Check(net::CheckSeedCount(static_cast<int>(seed_values.size()), n));
    }
    std::vector<std::string> names;
    std::vector<double> values;
    if (!options.is_none()) {
      if (!py::isinstance<py::dict>(options)) {
        throw py::type_error("options must be a dict {name: value} or None, got " +
                             TypeName(options));
      }
      for (const auto& [k, v] : py::reinterpret_borrow<py::dict>(options)) {
        if (!py::isinstance<py::str>(k)) {
          throw py::type_error("reset option names must be str, got " + TypeName(k));
        }
        names.push_back(k.cast<std::string>());
        try {
          values.push_back(py::float_(py::reinterpret_borrow<py::object>(v)).cast<double>());
        } catch (const py::error_already_set&) {
          throw py::type_error("reset option '" + names.back() + "' must be a number, got " +
                               TypeName(v));
        }
      }
    }
    net::ResetOptionValues checked;
    Check(net::CheckResetOptions(spec(), names, values, &checked));
    // the backend writes a reply's arrays; the observations are copied into the buffer
    net::FlatBatchReply& out = reply_;
    SizeReply(&out, ids);
    {
      py::gil_scoped_release release;
      Request(
          [&] { backend_->Reset(ids, seeds.is_none() ? nullptr : &seed_values, checked, &out); });
    }
    std::copy(out.observation.begin(), out.observation.end(), obs_ptr_);
    for (int i = 0; i < n; ++i) {
      reward_ptr_[i] = 0;
      discount_ptr_[i] = 1;
      terminated_ptr_[i] = truncated_ptr_[i] = diverged_ptr_[i] = false;
      success_ptr_[i] = clipped_ptr_[i] = false;
      step_type_ptr_[i] = static_cast<int8_t>(sim::StepType::kFirst);
      episode_step_ptr_[i] = backend_->batch().env(ids[i]).episode_step();
    }
    return RowsView(obs_, n);
  }

  // (actions (n x the mode's length) float64, env ids or None: all, mode (name or wire id))
  // => (obs, reward, terminated, truncated, info {step_type, discount, diverged, success,
  // action_clipped, episode_step}), each n rows; autoreset as sim::Env's (env/sim/env.h)
  py::tuple Step(const py::object& actions, const py::object& env_ids, const py::object& mode) {
    Busy busy(this);
    Prepared p = Prepare(actions, env_ids, mode, /*copy=*/false);
    {
      py::gil_scoped_release release;
      Request([&] { StepPrepared(p); });
    }
    return Results(p.n);
  }

  // as Step, but returns at once while the batch steps on its own thread (the actions are
  // copied first); recv() waits for the results. Request errors of the shape (wrong length,
  // ids, dtype) raise here; the envs' own (NaN, bounds, step before reset) at recv().
  void Send(const py::object& actions, const py::object& env_ids, const py::object& mode) {
    Busy busy(this);
    Prepared p = Prepare(actions, env_ids, mode, /*copy=*/true);
    std::lock_guard<std::mutex> lock(mutex_);
    job_ = std::move(p);
    job_error_ = nullptr;
    state_ = State::kQueued;
    cv_.notify_all();
  }

  // () => the results of the last send(), as Step's; raises what the step raised
  py::tuple Recv() {
    Busy busy(this, /*allow_pending=*/true);
    int n = 0;
    std::exception_ptr error;
    {
      // never wait for mutex_ holding the GIL, nor take the GIL holding mutex_
      py::gil_scoped_release release;
      std::unique_lock<std::mutex> lock(mutex_);
      if (state_ == State::kIdle) {
        error = std::make_exception_ptr(std::runtime_error("recv() without a send() before it"));
      } else {
        cv_.wait(lock, [this] { return state_ == State::kDone; });
        state_ = State::kIdle;
        error = std::exchange(job_error_, nullptr);
        n = job_.n;
      }
    }
    if (error) std::rethrow_exception(error);
    return Results(n);
  }

  // (env ids or None: all) => their observations now (n x obs_dim), nothing stepped
  py::array Observe(const py::object& env_ids) {
    Busy busy(this);
    const std::vector<int32_t>& ids = Ids(env_ids);
    Request([&] { backend_->batch().Observe(ids.data(), static_cast<int>(ids.size()), obs_ptr_); });
    return RowsView(obs_, static_cast<int>(ids.size()));
  }

  // () => the threads stopped and the envs freed; later calls raise (close() again does not)
  void Close() {
    if (!backend_) return;
    {
      py::gil_scoped_release release;
      std::unique_lock<std::mutex> lock(mutex_);
      cv_.wait(lock, [this] { return state_ == State::kIdle || state_ == State::kDone; });
    }
    Shutdown();
    backend_.reset();
  }

  bool closed() const { return !backend_; }
  int num_envs() const { return spec().num_envs; }
  int num_threads() const { return num_threads_; }
  int obs_dim() const { return spec().obs_dim; }
  const std::vector<std::string>& warnings() const { return warnings_; }
  // () => (mode name) => its wire id, in the spec's order
  py::dict Modes() const {
    py::dict d;
    for (const net::ModeSpec& m : spec().modes) d[py::str(m.name)] = static_cast<int>(m.id);
    return d;
  }

 private:
  // a validated step request: ids, mode, actions (the caller's, or copied for send)
  struct Prepared {
    const std::vector<int32_t>* ids = nullptr;
    std::vector<int32_t> own_ids;
    int n = 0;
    int8_t mode = 0;
    const double* actions = nullptr;
    int actions_length = 0;
    py::object keep;  // the caller's array while a sync step reads it
  };
  enum class State { kIdle, kQueued, kRunning, kDone };

  // one call at a time (sim::Batch serves one caller; Python threads may race); only recv()
  // may come while a send() is pending
  struct Busy {
    explicit Busy(Batch* b, bool allow_pending = false) : batch(b) {
      batch->CheckOpen();
      if (!batch->call_mutex_.try_lock()) {
        throw std::runtime_error("armenv.Batch: another call on this batch is running");
      }
      bool pending = false;
      {
        std::lock_guard<std::mutex> lock(batch->mutex_);
        pending = batch->state_ != State::kIdle;
      }
      if (pending && !allow_pending) {
        batch->call_mutex_.unlock();
        throw std::runtime_error("armenv.Batch: a send() waits for its recv(); call recv() first");
      }
    }
    ~Busy() { batch->call_mutex_.unlock(); }
    Batch* batch;
  };

  const net::EnvSpec& spec() const {
    CheckOpen();
    return backend_->spec();
  }
  void CheckOpen() const {
    if (!backend_) throw std::runtime_error("armenv.Batch is closed");
  }
  // (message or "") => throws the server's INVALID_ARGUMENT for a message
  static void Check(const std::string& message) {
    if (!message.empty()) throw StatusError(StatusCode::kInvalidArgument, message);
  }
  // (request) => run; std::invalid_argument becomes INVALID_ARGUMENT as the server's reply does
  template <class F>
  static void Request(F&& f) {
    try {
      f();
    } catch (const std::invalid_argument& e) {
      throw StatusError(StatusCode::kInvalidArgument, e.what());
    }
  }

  // (None or a sequence / int array of ids) => the ids (the server's "names no env" when empty)
  const std::vector<int32_t>& Ids(const py::object& env_ids) {
    if (env_ids.is_none()) return all_ids_;
    ids_scratch_.clear();
    if (py::isinstance<py::array>(env_ids)) {
      py::array a = py::reinterpret_borrow<py::array>(env_ids);
      if (a.ndim() != 1 || (a.dtype().kind() != 'i' && a.dtype().kind() != 'u')) {
        throw py::type_error("env_ids must be a 1-D integer array, got " + TypeName(a) + " of " +
                             std::to_string(a.ndim()) + " dimensions");
      }
      auto ints = py::array_t<int64_t, py::array::forcecast>::ensure(a);
      for (py::ssize_t i = 0; i < ints.shape(0); ++i) ids_scratch_.push_back(Id(ints.at(i)));
    } else if (py::isinstance<py::sequence>(env_ids) && !py::isinstance<py::str>(env_ids)) {
      for (const py::handle& h : py::reinterpret_borrow<py::sequence>(env_ids)) {
        if (!py::isinstance<py::int_>(h) || py::isinstance<py::bool_>(h)) {
          throw py::type_error("env ids must be ints, got " + TypeName(h));
        }
        ids_scratch_.push_back(Id(h.cast<int64_t>()));
      }
    } else {
      throw py::type_error("env_ids must be a sequence of ints or None, got " + TypeName(env_ids));
    }
    if (ids_scratch_.empty()) {
      throw StatusError(StatusCode::kInvalidArgument, "the request names no env");
    }
    return ids_scratch_;
  }
  // (id) => as the wire's int32 (one outside it is unknown)
  int32_t Id(int64_t id) const {
    if (id < INT32_MIN || id > INT32_MAX) {
      throw StatusError(StatusCode::kNotFound, "unknown env id " + std::to_string(id));
    }
    return static_cast<int32_t>(id);
  }

  // (mode: a name of the spec's or a wire id) => the wire id
  int8_t Mode(const py::object& mode) const {
    if (py::isinstance<py::str>(mode)) {
      const std::string name = mode.cast<std::string>();
      for (const net::ModeSpec& m : spec().modes) {
        if (m.name == name) return m.id;
      }
      std::string offered;
      for (const net::ModeSpec& m : spec().modes) offered += (offered.empty() ? "" : ", ") + m.name;
      throw StatusError(
          StatusCode::kInvalidArgument,
          "action mode '" + name + "' is not one this batch offers (offers " + offered + ")");
    }
    if (py::isinstance<py::int_>(mode) && !py::isinstance<py::bool_>(mode)) {
      const int64_t id = mode.cast<int64_t>();
      // any other number reaches the env, which names it as the server's does
      return static_cast<int8_t>(id < INT8_MIN || id > INT8_MAX ? INT8_MIN : id);
    }
    throw py::type_error("mode must be a mode name or its wire id, got " + TypeName(mode));
  }

  Prepared Prepare(const py::object& actions, const py::object& env_ids, const py::object& mode,
                   bool copy) {
    Prepared p;
    p.mode = Mode(mode);
    const std::vector<int32_t>& ids = Ids(env_ids);
    if (&ids == &all_ids_ && !copy) {
      p.ids = &all_ids_;
    } else {
      p.own_ids = ids;
    }
    p.n = static_cast<int>(ids.size());
    if (!py::isinstance<py::array>(actions)) {
      throw py::type_error("actions must be a numpy float64 array (n, action_dim), got " +
                           TypeName(actions));
    }
    py::array a = py::reinterpret_borrow<py::array>(actions);
    if (!a.dtype().is(py::dtype::of<double>())) {
      throw py::type_error("actions must be float64, got " + TypeName(a));
    }
    if (a.ndim() != 2 || a.shape(0) != p.n) {
      std::string shape = "(";
      for (py::ssize_t k = 0; k < a.ndim(); ++k) {
        shape += (k ? ", " : "") + std::to_string(a.shape(k));
      }
      throw StatusError(StatusCode::kInvalidArgument, "actions must be (" + std::to_string(p.n) +
                                                          ", action_dim), got " + shape +
                                                          (a.ndim() == 1 ? ",)" : ")"));
    }
    Check(net::CheckActionLength(spec(), p.mode, static_cast<int>(a.shape(1))));
    auto c = py::array_t<double, py::array::c_style>::ensure(a);
    p.actions_length = static_cast<int>(c.size());
    if (copy) {
      send_actions_.assign(c.data(), c.data() + c.size());
      p.actions = send_actions_.data();
    } else {
      p.actions = c.data();
      p.keep = std::move(c);
    }
    return p;
  }

  // (prepared) => stepped into the buffers (no GIL needed: plain memory the Batch owns)
  void StepPrepared(const Prepared& p) {
    const std::vector<int32_t>& ids = p.ids ? *p.ids : p.own_ids;
    sim::Batch& batch = backend_->batch();
    // rows past num_envs only for a request that repeats an id, which Batch refuses first
    if (p.n > static_cast<int>(results_.size())) results_.resize(p.n);
    std::vector<double> big_obs;
    double* obs = obs_ptr_;
    if (p.n > num_envs()) {
      big_obs.resize(static_cast<size_t>(p.n) * obs_dim());
      obs = big_obs.data();
    }
    batch.Step(ids.data(), p.n, static_cast<ActionMode>(p.mode), p.actions, p.actions_length,
               results_.data(), obs);
    for (int i = 0; i < p.n; ++i) {
      const sim::StepResult& r = results_[i];
      reward_ptr_[i] = r.reward;
      discount_ptr_[i] = r.discount;
      terminated_ptr_[i] = r.terminated;
      truncated_ptr_[i] = r.truncated;
      diverged_ptr_[i] = r.diverged;
      success_ptr_[i] = r.success;
      clipped_ptr_[i] = r.action_clipped;
      step_type_ptr_[i] = static_cast<int8_t>(r.step_type);
      episode_step_ptr_[i] = batch.env(ids[i]).episode_step();
    }
  }

  // (rows) => (obs, reward, terminated, truncated, info) of the buffers' first rows
  py::tuple Results(int n) const {
    py::dict info;
    info["step_type"] = RowsView(step_type_, n);
    info["discount"] = RowsView(discount_, n);
    info["diverged"] = RowsView(diverged_, n);
    info["success"] = RowsView(success_, n);
    info["action_clipped"] = RowsView(clipped_, n);
    info["episode_step"] = RowsView(episode_step_, n);
    return py::make_tuple(RowsView(obs_, n), RowsView(reward_, n), RowsView(terminated_, n),
                          RowsView(truncated_, n), info);
  }

  // (reply, ids) => its arrays sized as the server sizes them for the backend
  void SizeReply(net::FlatBatchReply* out, const std::vector<int32_t>& ids) const {
    const int n = static_cast<int>(ids.size());
    out->num_envs = n;
    out->obs_dim = spec().obs_dim;
    out->env_ids = ids;
    out->observation.assign(static_cast<size_t>(n) * out->obs_dim, 0.0);
    out->reward.assign(n, 0.0);
    out->terminated.assign(n, 0);
    out->truncated.assign(n, 0);
    out->diverged.assign(n, 0);
    out->step_type.assign(n, 0);
    out->discount.assign(n, 1.0);
    out->episode_step.assign(n, 0);
    out->action_clipped.assign(n, 0);
    out->success.assign(n, 0);
  }

  // the send() thread: runs each queued job, then waits for the next or the end
  void WorkerLoop() {
    std::unique_lock<std::mutex> lock(mutex_);
    while (true) {
      cv_.wait(lock, [this] { return stop_ || state_ == State::kQueued; });
      if (stop_) return;
      state_ = State::kRunning;
      lock.unlock();
      std::exception_ptr error;
      try {
        Request([&] { StepPrepared(job_); });
      } catch (...) {
        error = std::current_exception();
      }
      lock.lock();
      job_error_ = error;
      state_ = State::kDone;
      cv_.notify_all();
    }
  }
  void Shutdown() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
      cv_.notify_all();
    }
    if (worker_.joinable()) worker_.join();
  }

  std::unique_ptr<net::SimBackend> backend_;
  int num_threads_ = 1;
  std::vector<std::string> warnings_;
  // results, written in place: obs (num_envs x obs_dim) and one value per env each
  py::array_t<double> obs_, reward_, discount_;
  py::array_t<bool> terminated_, truncated_, diverged_, success_, clipped_;
  py::array_t<int8_t> step_type_;
  py::array_t<int32_t> episode_step_;
  // their memory, written without the GIL (the send() thread) and whatever Python set their
  // writeable flags to
  double *obs_ptr_, *reward_ptr_, *discount_ptr_;
  bool *terminated_ptr_, *truncated_ptr_, *diverged_ptr_, *success_ptr_, *clipped_ptr_;
  int8_t* step_type_ptr_;
  int32_t* episode_step_ptr_;
  std::vector<sim::StepResult> results_;  // (num_envs)
  std::vector<int32_t> all_ids_;          // 0 .. num_envs-1
  std::vector<int32_t> ids_scratch_;
  std::vector<double> send_actions_;  // send()'s copy of the actions
  net::FlatBatchReply reply_;         // Reset's scratch reply
  // the send() thread and its one job
  std::mutex call_mutex_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::thread worker_;
  State state_ = State::kIdle;
  bool stop_ = false;
  Prepared job_;
  std::exception_ptr job_error_;
};

}  // namespace
}  // namespace armenv::python

PYBIND11_MODULE(armenv, m) {
  using armenv::python::Batch;
  m.doc() =
      "armenv's in-process batch of envs (C++ threads, numpy arrays) and its LCM client and pool "
      "(Lcm, Client, Pool); the Gymnasium envs over them are armenv_client's "
      "(docs/python_module.md)";
  // StatusError: the server's error replies as an exception, str "CODE: message"
  static py::exception<armenv::StatusError> status_error(m, "StatusError", PyExc_RuntimeError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const armenv::StatusError& e) {
      const char* name = armenv::StatusCodeName(e.code());
      // an instance of the Python class (calling the type), with the code and the text
      py::object type = py::reinterpret_borrow<py::object>(status_error);
      py::object err = type(py::str(std::string(name ? name : "UNKNOWN") + ": " + e.what()));
      err.attr("status") = static_cast<int>(e.code());
      err.attr("message") = e.what();
      PyErr_SetObject(status_error.ptr(), err.ptr());
    }
  });
  armenv::python::BindNet(m, status_error);
  py::class_<Batch>(m, "Batch",
                    "Batch(model, num_envs=1, num_threads=1, config=None, controllers=None, "
                    "task=None, reward=None, max_episode_steps=None, randomize=None, seed=0): the "
                    "envs `armenv serve --model MODEL --envs N --threads T ...` would serve")
      .def(py::init([](const std::string& model, int num_envs, int num_threads,
                       const std::optional<std::string>& config,
                       const std::optional<std::string>& controllers,
                       const std::optional<std::string>& task,
                       const std::optional<std::string>& reward,
                       const std::optional<int>& max_episode_steps,
                       const std::optional<std::string>& randomize, const py::int_& seed) {
             return std::make_unique<Batch>(
                 model, controllers.value_or(""), config.value_or(""), task.value_or(""),
                 reward.value_or(""), max_episode_steps.value_or(armenv::cli::EnvFlags::kUnset),
                 randomize.value_or(""), num_envs, num_threads,
                 PyLong_AsUnsignedLongLongMask(seed.ptr()));
           }),
           py::arg("model"), py::arg("num_envs") = 1, py::arg("num_threads") = 1,
           py::arg("config") = py::none(), py::arg("controllers") = py::none(),
           py::arg("task") = py::none(), py::arg("reward") = py::none(),
           py::arg("max_episode_steps") = py::none(), py::arg("randomize") = py::none(),
           py::arg("seed") = 0)
      .def("spec", &Batch::Spec,
           "() => the spec as a spec_reply_t carries it: header fields by name and 'spec', the "
           "env's YAML document (armenv_client.client.Spec parses it)")
      .def("reset", &Batch::Reset, py::arg("env_ids") = py::none(), py::arg("seeds") = py::none(),
           py::arg("options") = py::none(),
           "(env_ids=None: all, seeds=None or one int per env, options=None or {name: value}) "
           "=> obs (n, obs_dim), the Batch's buffer")
      .def("step", &Batch::Step, py::arg("actions"), py::arg("env_ids") = py::none(),
           py::arg("mode") = "torque",
           "(actions (n, mode length) float64, env_ids=None: all, mode name or id) => (obs, "
           "reward, terminated, truncated, info), the Batch's buffers (n rows)")
      .def("send", &Batch::Send, py::arg("actions"), py::arg("env_ids") = py::none(),
           py::arg("mode") = "torque", "as step, returning at once; recv() gives the results")
      .def("recv", &Batch::Recv, "() => the results of the last send()")
      .def("observe", &Batch::Observe, py::arg("env_ids") = py::none(),
           "(env_ids=None: all) => obs (n, obs_dim) now, nothing stepped")
      .def("close", &Batch::Close, "() => threads stopped, envs freed; later calls raise")
      .def_property_readonly("closed", &Batch::closed)
      .def_property_readonly("num_envs", &Batch::num_envs)
      .def_property_readonly("num_threads", &Batch::num_threads)
      .def_property_readonly("obs_dim", &Batch::obs_dim)
      .def_property_readonly("modes", &Batch::Modes, "{mode name: wire id}")
      .def_property_readonly("warnings", &Batch::warnings, "the model's load warnings")
      .def("__enter__", [](py::object self) { return self; })
      .def("__exit__", [](Batch& b, py::args) { b.Close(); });
}
