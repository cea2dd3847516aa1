// armenv.Lcm, armenv.Client and armenv.Pool: the C++ LCM client and pool (env/net/client.h,
// env/net/pool.h) called from Python, so that every check, retry, timeout, signature, identity
// and failover rule of the protocol exists once (docs/python_module.md, "The LCM client and
// pool"). armenv_client's Client and Pool are thin Python views over these.
//
//   - Lcm owns one net::LcmTransport; the clients and pools made on it share it, and every use
//     of it (a request waiting for its reply, a publish, a handle_timeout) holds its lock, taken
//     with the GIL released: other Python threads run while a request waits, and a Python
//     handler (subscribe) takes the GIL when LCM calls it.
//   - Numbers cross as numpy arrays: actions are float64 (n, the mode's length) arrays, replies
//     come back as dicts of fresh arrays (observation (n, obs_dim) float64, reward, flags, ...).
//   - Errors are the C++ ones: an error reply raises armenv.RequestError (an armenv.StatusError,
//     .status the code, .message the server's text), a reply that contradicts its request or the
//     spec armenv.ProtocolError, no reply armenv.TimeoutError (a TimeoutError), bad arguments
//     std::invalid_argument's ValueError (wrong types TypeError). A call after close() raises
//     RuntimeError.
#include "tools/python/net_module.h"

#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "base/vocab/action_mode.h"
#include "base/vocab/status.h"
#include "env/net/auth.h"
#include "env/net/client.h"
#include "env/net/discovery.h"
#include "env/net/pool.h"
#include "env/net/protocol.h"
#include "env/net/transport.h"
#include "env/net/wire.h"

namespace py = pybind11;

namespace armenv::python {
namespace {

// (py object) => its numpy dtype's or its type's name, for messages
std::string TypeOf(const py::handle& obj) {
  if (py::isinstance<py::array>(obj)) {
    return py::str(py::reinterpret_borrow<py::array>(obj).dtype()).cast<std::string>();
  }
  return py::str(obj.get_type().attr("__name__")).cast<std::string>();
}

// one LCM instance: its transport, the lock every use of it holds, and the Python handlers
// subscribed on it (touched with the GIL held only)
struct LcmCore {
  std::unique_ptr<net::LcmTransport> transport;
  std::recursive_mutex mutex;
  std::map<int, py::object> handlers;
  bool closed = false;
};
using CorePtr = std::shared_ptr<LcmCore>;

// (core, f) => f() with the GIL released and the transport's lock held
template <class F>
decltype(auto) WithTransport(LcmCore* core, F&& f) {
  py::gil_scoped_release release;
  std::lock_guard<std::recursive_mutex> lock(core->mutex);
  return f();
}

class Lcm {
 public:
  // (url: "memq://", "udpm://...", or None for $LCM_DEFAULT_URL) => an LCM instance; RuntimeError
  // naming the url when LCM cannot start
  explicit Lcm(const std::optional<std::string>& url) : core_(std::make_shared<LcmCore>()) {
    core_->transport = std::make_unique<net::LcmTransport>(url.value_or(""));
  }

  // (channel, bytes) => published; RuntimeError when LCM refuses
  void Publish(const std::string& channel, const py::bytes& data) {
    const std::string bytes = data;
    LcmCore* core = Core();
    const int rc = WithTransport(core, [&] {
      return core->transport->Publish(channel, reinterpret_cast<const uint8_t*>(bytes.data()),
                                      static_cast<int>(bytes.size()));
    });
    if (rc < 0) throw std::runtime_error("lcm_publish failed on " + channel);
  }

  // (exact channel, handler(channel str, data bytes)) => a token for unsubscribe; the handler
  // runs inside handle_timeout (and inside any request waiting on this LCM); an exception it
  // raises is printed and dropped, as LCM's own handlers cannot raise
  int Subscribe(const std::string& channel, const py::function& handler) {
    LcmCore* core = Core();
    PyObject* fn = handler.ptr();  // kept alive by core->handlers until unsubscribed
    const int token = WithTransport(core, [&] {
      return core->transport->Subscribe(
          channel, [fn](const std::string& ch, const uint8_t* data, int size) {
            py::gil_scoped_acquire gil;
            try {
              py::reinterpret_borrow<py::object>(fn)(
                  ch, py::bytes(reinterpret_cast<const char*>(data), size));
            } catch (py::error_already_set& e) {
              e.discard_as_unraisable("an armenv.Lcm handler");
            }
          });
    });
    core->handlers[token] = handler;
    return token;
  }

  // (token) => the handler removed (an unknown token does nothing)
  void Unsubscribe(int token) {
    LcmCore* core = Core();
    WithTransport(core, [&] { core->transport->Unsubscribe(token); });
    core->handlers.erase(token);
  }

  // (ms) => > 0 when a message was handled, 0 on timeout, < 0 on error
  int HandleTimeout(int timeout_ms) {
    LcmCore* core = Core();
    return WithTransport(core, [&] { return core->transport->Handle(timeout_ms); });
  }

  // () => closed: later calls raise; the socket goes with the last client or pool made on it
  void Close() {
    if (!core_) return;
    core_->closed = true;
    core_->handlers.clear();
    core_.reset();
  }
  bool closed() const { return !core_; }
  std::string url() const { return Core()->transport->url(); }

  // the core for a client or pool made on this LCM (RuntimeError when closed)
  CorePtr Share() const {
    Core();
    return core_;
  }

 private:
  LcmCore* Core() const {
    if (!core_) throw std::runtime_error("armenv.Lcm is closed");
    return core_.get();
  }
  CorePtr core_;
};

// (key bytes or None, key file or None, acceptance window s) => the AuthKey (none without
// either); the file's warning (readable by others) as a Python UserWarning
net::AuthKey MakeAuth(const std::optional<py::bytes>& key, const std::optional<std::string>& file,
                      double window_s) {
  net::AuthKey auth;
  if (file) {
    std::vector<std::string> warnings;
    auth = net::AuthKey::FromFile(*file, &warnings);
    for (const std::string& w : warnings) {
      if (PyErr_WarnEx(PyExc_UserWarning, w.c_str(), 2) < 0) throw py::error_already_set();
    }
  } else if (key) {
    auth = net::AuthKey(std::string(*key));
  }
  if (auth.enabled()) auth.set_window_s(window_s);
  return auth;
}

// (None or a sequence / integer array of ids) => int32 ids; TypeError for other types
std::vector<int32_t> Ids(const py::object& env_ids) {
  std::vector<int32_t> ids;
  auto take = [&](int64_t id) {
    if (id < INT32_MIN || id > INT32_MAX) {
      throw std::invalid_argument("env id " + std::to_string(id) + " is not a 32-bit integer");
    }
    ids.push_back(static_cast<int32_t>(id));
  };
  if (py::isinstance<py::array>(env_ids)) {
    py::array a = py::reinterpret_borrow<py::array>(env_ids);
    if (a.ndim() != 1 || (a.dtype().kind() != 'i' && a.dtype().kind() != 'u')) {
      throw py::type_error("env_ids must be a 1-D integer array, got " + TypeOf(a) + " of " +
                           std::to_string(a.ndim()) + " dimensions");
    }
    auto ints = py::array_t<int64_t, py::array::forcecast>::ensure(a);
    for (py::ssize_t i = 0; i < ints.shape(0); ++i) take(ints.at(i));
  } else if (py::isinstance<py::sequence>(env_ids) && !py::isinstance<py::str>(env_ids)) {
    for (const py::handle& h : py::reinterpret_borrow<py::sequence>(env_ids)) {
      if (!py::isinstance<py::int_>(h) || py::isinstance<py::bool_>(h)) {
        if (py::hasattr(h, "__index__") && !py::isinstance<py::bool_>(h)) {
          take(py::int_(py::reinterpret_borrow<py::object>(h)).cast<int64_t>());
          continue;
        }
        throw py::type_error("env ids must be ints, got " + TypeOf(h));
      }
      take(h.cast<int64_t>());
    }
  } else if (py::isinstance<py::iterable>(env_ids) && !py::isinstance<py::str>(env_ids)) {
    return Ids(py::list(env_ids));  // range, generators
  } else {
    throw py::type_error("env_ids must be a sequence of ints, got " + TypeOf(env_ids));
  }
  return ids;
}

// (None or one int per env, any int: taken mod 2^64 as the wire's int64 carries it) => seeds
std::vector<int64_t> Seeds(const py::object& seeds) {
  std::vector<int64_t> out;
  if (seeds.is_none()) return out;
  if (!py::isinstance<py::iterable>(seeds) || py::isinstance<py::str>(seeds)) {
    throw py::type_error("seeds must be a sequence of ints or None, got " + TypeOf(seeds));
  }
  for (const py::handle& s : py::reinterpret_borrow<py::iterable>(seeds)) {
    if (py::isinstance<py::bool_>(s) || !py::hasattr(s, "__index__")) {
      throw py::type_error("seeds must be ints, got " + TypeOf(s));
    }
    py::int_ value(py::reinterpret_borrow<py::object>(s));
    out.push_back(static_cast<int64_t>(PyLong_AsUnsignedLongLongMask(value.ptr())));
  }
  return out;
}

// (None or {name: number}) => the reset options in the dict's order
net::ResetOptionValues Options(const py::object& options) {
  net::ResetOptionValues out;
  if (options.is_none()) return out;
  if (!py::isinstance<py::dict>(options)) {
    throw py::type_error("options must be a dict {name: value} or None, got " + TypeOf(options));
  }
  for (const auto& [k, v] : py::reinterpret_borrow<py::dict>(options)) {
    if (!py::isinstance<py::str>(k)) {
      throw py::type_error("reset option names must be str, got " + TypeOf(k));
    }
    const std::string name = k.cast<std::string>();
    try {
      out.emplace_back(name, py::float_(py::reinterpret_borrow<py::object>(v)).cast<double>());
    } catch (const py::error_already_set&) {
      throw py::type_error("reset option '" + name + "' must be a number, got " + TypeOf(v));
    }
  }
  return out;
}

// (float64 array (n, length), n) => its rows; TypeError for another type or dtype, ValueError
// for another shape (the values themselves are the server's to check: NaN comes back as its
// INVALID_ARGUMENT)
std::vector<std::vector<double>> Actions(const py::object& actions, size_t n) {
  if (!py::isinstance<py::array>(actions)) {
    throw py::type_error("actions must be a numpy float64 array (n, action_dim), got " +
                         TypeOf(actions));
  }
  py::array a = py::reinterpret_borrow<py::array>(actions);
  if (!a.dtype().is(py::dtype::of<double>())) {
    throw py::type_error("actions must be float64, got " + TypeOf(a));
  }
  if (a.ndim() != 2 || static_cast<size_t>(a.shape(0)) != n) {
    std::string shape = "(";
    for (py::ssize_t k = 0; k < a.ndim(); ++k) {
      shape += (k ? ", " : "") + std::to_string(a.shape(k));
    }
    throw std::invalid_argument("actions must be (" + std::to_string(n) + ", action_dim), got " +
                                shape + (a.ndim() == 1 ? ",)" : ")"));
  }
  auto c = py::array_t<double, py::array::c_style>::ensure(a);
  const size_t dim = static_cast<size_t>(c.shape(1));
  std::vector<std::vector<double>> rows(n);
  for (size_t i = 0; i < n; ++i) rows[i].assign(c.data() + i * dim, c.data() + (i + 1) * dim);
  return rows;
}

// (mode name or wire id, () => the spec (asked for a name only), who serves it) => the wire
// id; ValueError for a name not served
template <class GetSpec>
int8_t Mode(const py::object& mode, GetSpec&& get_spec, const std::string& who) {
  if (py::isinstance<py::str>(mode)) {
    const net::EnvSpec& spec = get_spec();
    const std::string name = mode.cast<std::string>();
    std::string offered;
    for (const net::ModeSpec& m : spec.modes) {
      if (m.name == name) return m.id;
      offered += (offered.empty() ? "" : ", ") + m.name;
    }
    throw std::invalid_argument("action mode '" + name + "' is not one " + who +
                                " offers (offers " + offered + ")");
  }
  if (py::isinstance<py::bool_>(mode) || !py::hasattr(mode, "__index__")) {
    throw py::type_error("mode must be a mode name or its wire id, got " + TypeOf(mode));
  }
  const int64_t id = py::int_(mode).cast<int64_t>();
  // any other number reaches the server, which names it
  return static_cast<int8_t>(id < INT8_MIN || id > INT8_MAX ? INT8_MIN : id);
}

// (spec) => the spec reply's header fields by name and "spec", the env's YAML document
// (armenv_client.Spec reads it)
py::dict SpecDict(const net::ServedSpec& s) {
  py::dict d;
  d["utime"] = s.utime;
  d["server_name"] = s.server_name;
  d["protocol_version"] = s.protocol_version;
  d["spec_hash"] = s.spec_hash;
  d["incarnation_id"] = s.incarnation_id;
  d["num_envs"] = s.num_envs;
  d["max_envs_per_request"] = s.max_envs_per_request;
  d["spec"] = s.document;
  return d;
}

template <class T, class U>
py::array_t<T> Array(const std::vector<U>& v) {
  py::array_t<T> out(static_cast<py::ssize_t>(v.size()));
  T* p = out.mutable_data();
  for (size_t i = 0; i < v.size(); ++i) p[i] = static_cast<T>(v[i]);
  return out;
}

// (checked batch reply, per-row loss reasons or null) => {env_ids, observation (n x obs_dim),
// reward, terminated, truncated, diverged, step_type, discount, episode_step, action_clipped,
// success[, lost]} as fresh arrays
py::dict BatchDict(const armenv_msgs::batch_reply_t& r, const std::vector<std::string>* lost) {
  const py::ssize_t n = r.num_envs;
  py::array_t<double> obs({n, static_cast<py::ssize_t>(r.obs_dim)});
  double* o = obs.mutable_data();
  for (py::ssize_t i = 0; i < n; ++i) {
    std::copy(r.observation[i].begin(), r.observation[i].end(), o + i * r.obs_dim);
  }
  py::dict d;
  d["env_ids"] = Array<int32_t>(r.env_ids);
  d["observation"] = obs;
  d["reward"] = Array<double>(r.reward);
  d["terminated"] = Array<bool>(r.terminated);
  d["truncated"] = Array<bool>(r.truncated);
  d["diverged"] = Array<bool>(r.diverged);
  d["step_type"] = Array<int8_t>(r.step_type);
  d["discount"] = Array<double>(r.discount);
  d["episode_step"] = Array<int32_t>(r.episode_step);
  d["action_clipped"] = Array<bool>(r.action_clipped);
  d["success"] = Array<bool>(r.success);
  if (lost != nullptr) d["lost"] = *lost;
  return d;
}

// (status reply) => its counters by field name
py::dict StatusDict(const armenv_msgs::status_reply_t& s) {
  py::dict d;
  d["utime"] = s.utime;
  d["server_name"] = s.server_name;
  d["uptime_s"] = s.uptime_s;
  d["num_envs"] = s.num_envs;
  d["num_clients"] = s.num_clients;
  d["requests"] = s.requests;
  d["replies"] = s.replies;
  d["errors"] = s.errors;
  d["dropped"] = s.dropped;
  d["duplicates"] = s.duplicates;
  d["stale"] = s.stale;
  d["env_steps"] = s.env_steps;
  d["env_resets"] = s.env_resets;
  d["incarnation_id"] = s.incarnation_id;
  d["spec_hash"] = s.spec_hash;
  d["unauthenticated"] = s.unauthenticated;
  d["sessions_refused"] = s.sessions_refused;
  d["socket_drops"] = s.socket_drops;
  return d;
}

// (checked image reply) => (height, width, channels) uint8, row 0 at the top
py::array_t<uint8_t> ImageArray(const armenv_msgs::image_reply_t& m) {
  py::array_t<uint8_t> out({static_cast<py::ssize_t>(m.height), static_cast<py::ssize_t>(m.width),
                            static_cast<py::ssize_t>(m.channels)});
  std::copy(m.pixels.begin(), m.pixels.end(), out.mutable_data());
  return out;
}

class Client {
 public:
  // (lcm, server name, per-attempt timeout ms, sends per request, client id (0: random), key
  // bytes or key file, acceptance window s) => net::Client subscribed on the server's replies
  Client(Lcm& lcm, const std::string& server_name, int timeout_ms, int attempts, int64_t client_id,
         const std::optional<py::bytes>& auth_key, const std::optional<std::string>& auth_key_file,
         double auth_window_s)
      : core_(lcm.Share()), name_(server_name) {
    net::ClientOptions o{server_name, timeout_ms, attempts, client_id,
                         MakeAuth(auth_key, auth_key_file, auth_window_s)};
    client_ = WithTransport(
        core_.get(), [&] { return std::make_unique<net::Client>(core_->transport.get(), o); });
  }
  ~Client() {
    if (client_) Close();
  }

  py::dict Spec() {
    return SpecDict(Run([&]() -> const net::ServedSpec& { return client_->Spec(); }));
  }
  py::dict Reset(const py::object& env_ids, const py::object& seeds, const py::object& options,
                 bool split) {
    const std::vector<int32_t> ids = Ids(env_ids);
    const std::vector<int64_t> s = Seeds(seeds);
    const net::ResetOptionValues o = Options(options);
    return BatchDict(
        Run([&] { return split ? client_->ResetBatch(ids, s, o) : client_->Reset(ids, s, o); }),
        nullptr);
  }
  py::dict Step(const py::object& env_ids, const py::object& actions, const py::object& mode,
                bool split) {
    const std::vector<int32_t> ids = Ids(env_ids);
    const std::vector<std::vector<double>> a = Actions(actions, ids.size());
    const int8_t m = Mode(
        mode, [&]() -> const net::EnvSpec& { return SpecRef(); }, "server '" + name_ + "'");
    return BatchDict(
        Run([&] { return split ? client_->StepBatch(ids, m, a) : client_->Step(ids, m, a); }),
        nullptr);
  }
  py::dict Observe(const py::object& env_ids, bool split) {
    const std::vector<int32_t> ids = Ids(env_ids);
    return BatchDict(
        Run([&] { return split ? client_->ObserveBatch(ids) : client_->Observe(ids); }), nullptr);
  }
  py::array_t<uint8_t> Image(int32_t env_id) {
    return ImageArray(Run([&] { return client_->Image(env_id); }));
  }
  py::dict Status() {
    return StatusDict(Run([&] { return client_->Status(); }));
  }
  void Close() {
    if (!client_) return;
    // unsubscribing needs the transport's lock, like every other use of it
    WithTransport(core_.get(), [&] { client_.reset(); });
    core_.reset();
  }
  bool closed() const { return !client_; }
  const net::ClientStats& stats() const { return Open()->stats(); }
  int64_t client_id() const { return Open()->client_id(); }
  double last_round_trip_s() const { return Open()->last_round_trip_s(); }
  const std::string& name() const { return name_; }

 private:
  net::Client* Open() const {
    if (!client_) throw std::runtime_error("armenv.Client is closed");
    if (core_->closed) throw std::runtime_error("armenv.Lcm of this client is closed");
    return client_.get();
  }
  const net::ServedSpec& SpecRef() {
    return Run([&]() -> const net::ServedSpec& { return client_->Spec(); });
  }
  template <class F>
  auto Run(F&& f) -> decltype(f()) {
    Open();
    return WithTransport(core_.get(), std::forward<F>(f));
  }
  CorePtr core_;
  std::string name_;
  std::unique_ptr<net::Client> client_;
};

// one server of a pool as Python sees it
py::dict ServerDict(const net::PoolServer& s, int64_t retries) {
  py::dict d;
  d["name"] = s.name;
  d["incarnation_id"] = s.incarnation_id;
  d["capacity"] = s.capacity;
  d["alive"] = s.alive;
  d["lost_reason"] = s.lost_reason;
  d["envs"] = s.envs;
  d["requests"] = s.requests;
  d["env_steps"] = s.env_steps;
  d["env_resets"] = s.env_resets;
  d["round_trip_s"] = s.round_trip_s;
  d["retries"] = retries;
  return d;
}

class Pool {
 public:
  // (lcm, envs, server names or None: every server heard within discover_ms, the client's
  // timeout and attempts, heartbeat timeout s, key bytes or file, acceptance window s, envs per
  // recv (0: all)) => net::Pool over them
  Pool(Lcm& lcm, int num_envs, const std::optional<std::vector<std::string>>& servers,
       int discover_ms, int timeout_ms, int attempts, double heartbeat_timeout_s,
       const std::optional<py::bytes>& auth_key, const std::optional<std::string>& auth_key_file,
       double auth_window_s, int batch_size)
      : core_(lcm.Share()) {
    net::PoolOptions o;
    o.num_envs = num_envs;
    o.servers = servers.value_or(std::vector<std::string>{});
    o.discover_ms = discover_ms;
    o.timeout_ms = timeout_ms;
    o.max_attempts = attempts;
    o.heartbeat_timeout_s = heartbeat_timeout_s;
    o.auth = MakeAuth(auth_key, auth_key_file, auth_window_s);
    o.batch_size = batch_size;
    pool_ = WithTransport(core_.get(),
                          [&] { return std::make_unique<net::Pool>(core_->transport.get(), o); });
  }
  ~Pool() {
    if (pool_) Close();
  }

  py::dict Spec() const {
    py::dict d = SpecDict(Open()->spec());
    d["num_envs"] = Open()->num_envs();
    return d;
  }
  py::dict Reset(const py::object& env_ids, const py::object& seeds, const py::object& options) {
    const std::vector<int32_t> ids = Ids(env_ids);
    const std::vector<int64_t> s = Seeds(seeds);
    const net::ResetOptionValues o = Options(options);
    return Batch(Run([&] { return pool_->Reset(ids, s, o); }));
  }
  py::dict ResetAll(const py::int_& seed) {
    const uint64_t s = PyLong_AsUnsignedLongLongMask(seed.ptr());
    return Batch(Run([&] { return pool_->ResetAll(s); }));
  }
  py::dict Step(const py::object& env_ids, const py::object& actions, const py::object& mode) {
    const std::vector<int32_t> ids = Ids(env_ids);
    const std::vector<std::vector<double>> a = Actions(actions, ids.size());
    const int8_t m = Mode(
        mode, [&]() -> const net::EnvSpec& { return Open()->spec(); }, "the pool's servers");
    return Batch(Run([&] { return pool_->Step(ids, m, a); }));
  }
  void Send(const py::object& env_ids, const py::object& actions, const py::object& mode) {
    const std::vector<int32_t> ids = Ids(env_ids);
    const std::vector<std::vector<double>> a = Actions(actions, ids.size());
    const int8_t m = Mode(
        mode, [&]() -> const net::EnvSpec& { return Open()->spec(); }, "the pool's servers");
    Run([&] { pool_->Send(ids, m, a); });
  }
  py::dict Recv() {
    return Batch(Run([&] { return pool_->Recv(); }));
  }
  py::dict Observe(const py::object& env_ids) {
    const std::vector<int32_t> ids = Ids(env_ids);
    return Batch(Run([&] { return pool_->Observe(ids); }));
  }
  py::array_t<uint8_t> Image(int32_t env_id) {
    return ImageArray(Run([&] { return pool_->Image(env_id); }));
  }
  py::dict Status(int server) {
    return StatusDict(Run([&] { return pool_->ServerStatus(server); }));
  }
  py::list Servers() const {
    py::list out;
    const auto& servers = Open()->servers();
    for (size_t s = 0; s < servers.size(); ++s) {
      out.append(ServerDict(servers[s], pool_->retries(static_cast<int>(s))));
    }
    return out;
  }
  py::list PlacementList() const {
    py::list out;
    for (const net::Placement& p : Open()->placement()) {
      out.append(py::make_tuple(p.server, p.env, p.moves));
    }
    return out;
  }
  void Close() {
    if (!pool_) return;
    WithTransport(core_.get(), [&] { pool_.reset(); });
    core_.reset();
  }
  bool closed() const { return !pool_; }
  int num_envs() const { return Open()->num_envs(); }
  int in_flight() const { return Open()->in_flight(); }
  int batch_size() const { return Open()->batch_size(); }
  void set_batch_size(int n) { Open()->set_batch_size(n); }
  py::int_ seed() const { return py::int_(Open()->seed()); }
  void set_seed(const py::int_& seed) {
    Open()->set_seed(PyLong_AsUnsignedLongLongMask(seed.ptr()));
  }

 private:
  net::Pool* Open() const {
    if (!pool_) throw std::runtime_error("armenv.Pool is closed");
    if (core_->closed) throw std::runtime_error("armenv.Lcm of this pool is closed");
    return pool_.get();
  }
  static py::dict Batch(const net::PoolBatch& b) { return BatchDict(b.reply, &b.lost); }
  template <class F>
  auto Run(F&& f) -> decltype(f()) {
    Open();
    return WithTransport(core_.get(), std::forward<F>(f));
  }
  CorePtr core_;
  std::unique_ptr<net::Pool> pool_;
};

// (RequestError's what(), "NAME: message") => the server's message alone
std::string ReplyMessage(const net::RequestError& e) {
  const std::string what = e.what();
  const std::string prefix = net::StatusName(e.status()) + ": ";
  return what.compare(0, prefix.size(), prefix) == 0 ? what.substr(prefix.size()) : what;
}

}  // namespace

void BindNet(py::module_& m, const py::object& status_error) {
  // the exceptions: RequestError is a StatusError (the server's error reply), the others are
  // the client's own
  static py::exception<net::RequestError> request_error(m, "RequestError", status_error.ptr());
  static py::exception<net::ProtocolError> protocol_error(m, "ProtocolError", PyExc_RuntimeError);
  static py::exception<net::TimeoutError> timeout_error(m, "TimeoutError", PyExc_TimeoutError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const net::RequestError& e) {
      py::object type = py::reinterpret_borrow<py::object>(request_error);
      py::object err = type(py::str(e.what()));
      err.attr("status") = static_cast<int>(e.status());
      err.attr("message") = ReplyMessage(e);
      PyErr_SetObject(request_error.ptr(), err.ptr());
    } catch (const net::ProtocolError& e) {
      protocol_error(e.what());
    } catch (const net::TimeoutError& e) {
      timeout_error(e.what());
    }
  });

  // the vocabulary: number => name, as base/vocab numbers and names them
  py::dict status_names, mode_names;
  for (int c = 0; c < 128; ++c) {
    if (const char* name = StatusCodeName(static_cast<StatusCode>(c)))
      status_names[py::int_(c)] = name;
  }
  for (int c = 0; c <= kMaxActionMode; ++c) {
    if (const char* name = ActionModeName(static_cast<ActionMode>(c)))
      mode_names[py::int_(c)] = name;
  }
  m.attr("STATUS_NAMES") = status_names;
  m.attr("MODE_NAMES") = mode_names;
  m.attr("PROTOCOL_VERSION") = net::kProtocolVersion;

  m.def(
      "load_auth_key",
      [](const std::string& path) {
        return py::bytes(MakeAuth(std::nullopt, path, net::kDefaultAuthWindowS).bytes());
      },
      py::arg("path"),
      "(key file) => the key's bytes (net::AuthKey::FromFile: trailing whitespace removed; "
      "ValueError naming the file for a bad one, a UserWarning when others may read it)");
  m.def(
      "check_auth_key", [](const py::bytes& key) { net::AuthKey checked{std::string(key)}; },
      py::arg("key"), "(key bytes) => nothing; ValueError when too short");
  m.def(
      "discover_server",
      [](Lcm& lcm, int wait_ms, const std::optional<py::bytes>& auth_key) {
        CorePtr core = lcm.Share();
        const net::AuthKey auth = MakeAuth(auth_key, std::nullopt, net::kDefaultAuthWindowS);
        return WithTransport(
            core.get(), [&] { return net::DiscoverServer(core->transport.get(), wait_ms, auth); });
      },
      py::arg("lcm"), py::arg("wait_ms") = 2000, py::arg("auth_key") = py::none(),
      "(lcm, wait ms, key or None) => the first server name heard on ARMENV_ANNOUNCE, or ''");
  m.def("served_env_differences", &net::DescribeSpecDifferences, py::arg("a"), py::arg("b"),
        py::arg("max_entries") = 3,
        "(two spec documents) => '' when they serve one env, else 'entry: A vs B; ...'");

  py::class_<Lcm>(m, "Lcm", "Lcm(url=None): one LCM instance (net::LcmTransport)")
      .def(py::init<const std::optional<std::string>&>(), py::arg("url") = py::none())
      .def("publish", &Lcm::Publish, py::arg("channel"), py::arg("data"))
      .def("subscribe", &Lcm::Subscribe, py::arg("channel"), py::arg("handler"),
           "(exact channel, handler(channel, bytes)) => token")
      .def("unsubscribe", &Lcm::Unsubscribe, py::arg("token"))
      .def("handle_timeout", &Lcm::HandleTimeout, py::arg("timeout_ms"),
           "(ms) => > 0 when a message was handled, 0 on timeout, < 0 on error")
      .def("close", &Lcm::Close)
      .def_property_readonly("closed", &Lcm::closed)
      .def_property_readonly("url", &Lcm::url);

  py::class_<Client>(m, "Client",
                     "Client(lcm, server_name, timeout_ms=100, attempts=50, client_id=0, "
                     "auth_key=None, auth_key_file=None, auth_window_s=30): net::Client")
      .def(py::init<Lcm&, const std::string&, int, int, int64_t, const std::optional<py::bytes>&,
                    const std::optional<std::string>&, double>(),
           py::arg("lcm"), py::arg("server_name"), py::arg("timeout_ms") = 100,
           py::arg("attempts") = 50, py::arg("client_id") = 0, py::arg("auth_key") = py::none(),
           py::arg("auth_key_file") = py::none(),
           py::arg("auth_window_s") = net::kDefaultAuthWindowS)
      .def("spec", &Client::Spec, "() => the spec reply's header fields and 'spec' (fetched once)")
      .def("reset", &Client::Reset, py::arg("env_ids"), py::arg("seeds") = py::none(),
           py::arg("options") = py::none(), py::arg("split") = false)
      .def("step", &Client::Step, py::arg("env_ids"), py::arg("actions"), py::arg("mode"),
           py::arg("split") = false)
      .def("observe", &Client::Observe, py::arg("env_ids"), py::arg("split") = false)
      .def("image", &Client::Image, py::arg("env_id"))
      .def("status", &Client::Status)
      .def("close", &Client::Close)
      .def_property_readonly("closed", &Client::closed)
      .def_property_readonly("server_name", &Client::name)
      .def_property_readonly("client_id", &Client::client_id)
      .def_property_readonly("last_round_trip_s", &Client::last_round_trip_s)
      .def_property_readonly("requests", [](const Client& c) { return c.stats().requests; })
      .def_property_readonly("sends", [](const Client& c) { return c.stats().sends; })
      .def_property_readonly("retries", [](const Client& c) { return c.stats().retries; })
      .def_property_readonly("ignored", [](const Client& c) { return c.stats().ignored; })
      .def_property_readonly("unauthenticated",
                             [](const Client& c) { return c.stats().unauthenticated; })
      .def_property_readonly("rekeys", [](const Client& c) { return c.stats().rekeys; });

  py::class_<Pool>(m, "Pool",
                   "Pool(lcm, num_envs, servers=None, discover_ms=2000, timeout_ms=100, "
                   "attempts=50, heartbeat_timeout_s=3, auth_key=None, auth_key_file=None, "
                   "auth_window_s=30, batch_size=0): net::Pool")
      .def(py::init<Lcm&, int, const std::optional<std::vector<std::string>>&, int, int, int,
                    double, const std::optional<py::bytes>&, const std::optional<std::string>&,
                    double, int>(),
           py::arg("lcm"), py::arg("num_envs"), py::arg("servers") = py::none(),
           py::arg("discover_ms") = 2000, py::arg("timeout_ms") = 100, py::arg("attempts") = 50,
           py::arg("heartbeat_timeout_s") = 3.0, py::arg("auth_key") = py::none(),
           py::arg("auth_key_file") = py::none(),
           py::arg("auth_window_s") = net::kDefaultAuthWindowS, py::arg("batch_size") = 0)
      .def("spec", &Pool::Spec)
      .def("reset", &Pool::Reset, py::arg("env_ids"), py::arg("seeds") = py::none(),
           py::arg("options") = py::none())
      .def("reset_all", &Pool::ResetAll, py::arg("seed"))
      .def("step", &Pool::Step, py::arg("env_ids"), py::arg("actions"), py::arg("mode"))
      .def("send", &Pool::Send, py::arg("env_ids"), py::arg("actions"), py::arg("mode"))
      .def("recv", &Pool::Recv)
      .def("observe", &Pool::Observe, py::arg("env_ids"))
      .def("image", &Pool::Image, py::arg("env_id"))
      .def("status", &Pool::Status, py::arg("server"))
      .def("close", &Pool::Close)
      .def_property_readonly("closed", &Pool::closed)
      .def_property_readonly("num_envs", &Pool::num_envs)
      .def_property_readonly("in_flight", &Pool::in_flight)
      .def_property("batch_size", &Pool::batch_size, &Pool::set_batch_size)
      .def_property("seed", &Pool::seed, &Pool::set_seed)
      .def_property_readonly("servers", &Pool::Servers)
      .def_property_readonly("placement", &Pool::PlacementList);
}

}  // namespace armenv::python
