// armenv's LCM server: request/reply, exactly-once stepping, status counters, the joint-state
// stream and the heartbeat, over a Backend and a Transport.
//
// Every message arrives as raw bytes, is authenticated (auth.h, with a key) and validated
// (wire.h) before decoding, and is dropped and counted when malformed; nothing a client sends
// can throw out of HandleMessage.
// Exactly-once: per client_id (a session) the server keeps the last request_id, a digest of
// that request and the reply it sent. A repeat of that request_id with the same content gets
// the stored reply again without acting; an older request_id, or the same one with other
// content, gets ABORTED; a newer one acts. Only acting requests (reset, step, observe, image)
// make sessions; spec and status requests are read-only and bypass them. A session is never
// evicted while it was used within the retry horizon: when every entry is that recent, a new
// client gets RESOURCE_EXHAUSTED and nothing acts. An evicted session leaves a tombstone (its
// last request_id), so a late retry of it gets ABORTED instead of acting again.
// Validation: the server checks only the wire and what exactly-once needs: bytes (wire.h),
// HMAC, incarnation, request ids, how many envs fit in one reply, the shape of a request against
// the spec (one seed per env, action_dim, reset option names, values and ranges as the spec
// announces them). What the request asks of the envs (ids in range and distinct, the mode, finite
// actions, step before reset) the backend validates: for SimBackend that is sim::Batch and
// sim::Env, the one validating layer. The backend's StatusError is the reply's status as it is.
// Identity: a random incarnation id per server, in every reply and heartbeat; a request
// addressed to another incarnation gets FAILED_PRECONDITION. A server that hears another
// announce its name stops (the younger of the two; Run returns and conflict() says why).
// Under a key (auth.h, freshness): a signed spec, reset, step, observe or image request whose
// utime is outside the key's acceptance window gets FAILED_PRECONDITION without touching the
// cache, and a session (or its tombstone) is forgotten only once its newest request is outside
// the window; until then a newcomer that would need its place gets RESOURCE_EXHAUSTED. So a
// replayed request meets its session or is too old, whatever the cache held meanwhile. A
// heartbeat of our name counts only when it is fresh and was signed after this server started
// (a recording of an earlier run cannot stop it).
#pragma once

#include <armenv_msgs/batch_reply_t.hpp>
#include <armenv_msgs/image_reply_t.hpp>
#include <armenv_msgs/image_request_t.hpp>
#include <armenv_msgs/observe_request_t.hpp>
#include <armenv_msgs/reset_request_t.hpp>
#include <armenv_msgs/spec_reply_t.hpp>
#include <armenv_msgs/step_request_t.hpp>

#include <atomic>
#include <climits>
#include <cstdint>
#include <deque>
#include <functional>
#include <string>
#include <unordered_map>
#include <vector>

#include "env/net/auth.h"
#include "env/net/backend.h"
#include "env/net/flat_msgs.h"
#include "env/net/protocol.h"
#include "env/net/transport.h"
#include "env/net/wire.h"

namespace armenv::net {

// bytes of a reply kept for its fixed fields and message; the rest carries per-env data
inline constexpr int kReplyOverheadBytes = 1024;
// the largest camera image (bytes, RGB) one image_reply_t carries under the message limit
inline constexpr int kMaxImageBytes = kMaxMessageBytes - kReplyOverheadBytes;

struct ServerOptions {
  std::string name;              // unique server name (ValidServerName); "" = random
  int max_clients = 1024;        // sessions in the reply cache (see retry_horizon_s)
  double publish_rate = 0;       // joint-state messages per second, 0 = off
  double announce_period = 1.0;  // seconds between heartbeats, 0 = off
  // a session used within this many seconds is never evicted (clients retry for at most
  // timeout x attempts, 5 s by default)
  double retry_horizon_s = 60;
  // evicted sessions remembered (client id and last request id), per reply-cache entry
  int tombstones_per_client = 16;
  // Run() first listens this long for another server announcing the same name before it
  // subscribes to requests (0: serve at once, e.g. in tests that call HandleMessage)
  double listen_s = 0;
  AuthKey auth{};  // with a key: requests must carry its HMAC trailer, replies carry one
  // the server's clock (s, steady); null = std::chrono::steady_clock
  std::function<double()> clock{};
  // the wall clock the key's acceptance window is checked against (us since the Unix epoch);
  // null = NowMicros
  std::function<int64_t()> wall_clock_us{};
};

struct ServerCounters {
  int64_t requests = 0;          // well-formed requests, duplicates included
  int64_t replies = 0;           // replies published, re-sent ones included
  int64_t errors = 0;            // replies with a status other than OK
  int64_t dropped = 0;           // messages dropped undecoded
  int64_t duplicates = 0;        // repeats answered from the cache
  int64_t stale = 0;             // requests older than the client's last one (or reused ids)
  int64_t unauthenticated = 0;   // requests dropped for a missing or wrong HMAC trailer
  int64_t sessions_refused = 0;  // new clients refused: every session inside its horizon
  int64_t evictions = 0;         // sessions evicted (idle beyond the retry horizon)
  int64_t expired = 0;  // signed requests refused: utime outside the key's acceptance window
  int64_t announces_ignored = 0;  // signed heartbeats of our name older than our start
  int64_t env_steps = 0;          // env steps taken
  int64_t env_resets = 0;         // env resets done
  int64_t images = 0;             // camera images sent (re-sent ones not counted)
  int64_t joint_states = 0;       // joint-state messages published
  int64_t announces = 0;          // heartbeats published
};

// (counters, the socket's kernel drops or -1) => "requests=… replies=… errors=… dropped=…
// duplicates=… stale=… env_steps=… … socket_drops=…"
std::string FormatCounters(const ServerCounters& c, int64_t socket_drops = -1);

// The request checks the server makes against the spec before the backend sees a request
// (every in-process caller of a Backend makes them too: the Python module tools/python, so
// its errors read as the server's). Each returns "" or the INVALID_ARGUMENT message.
//
// (seeds given, envs of the request) => refused unless none or one per env
std::string CheckSeedCount(int num_seeds, int num_envs);
// (spec, option names (n), values (n), out) => *out the options as (name, value) in request
// order; refused: a name outside printable ASCII or not in spec.reset_options, a value not
// finite or outside its range, a name given twice
std::string CheckResetOptions(const EnvSpec& spec, const std::vector<std::string>& names,
                              const std::vector<double>& values, ResetOptionValues* out);
// (spec, wire mode, values per env) => refused when not the mode's length (a mode the spec
// does not list is the backend's to name: then the joint modes' length is expected)
std::string CheckActionLength(const EnvSpec& spec, int8_t mode, int action_dim);

class Server {
 public:
  // Subscribes to the server's request channels on `transport`. Throws std::invalid_argument
  // for a bad name or a spec the protocol cannot carry (empty, or one env over 64 KB).
  Server(Backend* backend, Transport* transport, ServerOptions options);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  // (channel, raw bytes) => the request answered on its reply channel, or the message dropped
  // and counted. Never throws.
  void HandleMessage(const std::string& channel, const uint8_t* data, int size) noexcept;

  // (wall time, s) => joint states and heartbeat published when due
  void Tick(double now_s);

  // serve until `stop` becomes true or another server announces this name: listen for
  // options.listen_s first, then handle messages (waking at least every 50 ms) and tick
  void Run(const std::atomic<bool>& stop);

  // "" while this server may serve; otherwise why it stopped (another server has its name)
  const std::string& conflict() const { return conflict_; }
  // the random id of this server's run, never 0
  int64_t incarnation_id() const { return incarnation_id_; }
  // datagrams the kernel dropped on the transport's socket, -1 when unknown
  int64_t socket_drops() const { return transport_->SocketDrops(); }

  const ServerCounters& counters() const { return counters_; }
  const Channels& channels() const { return channels_; }
  const std::string& name() const { return options_.name; }
  int64_t spec_hash() const { return spec_hash_; }
  int max_envs_per_request() const { return max_envs_per_request_; }
  int num_clients() const { return static_cast<int>(clients_.size()); }

 private:
  struct ClientEntry {
    bool has_request = false;  // false until the first request acted (any id may come first)
    int64_t last_request_id = 0;
    uint64_t digest = 0;                   // of the last request's bytes (utime excluded)
    const std::string* channel = nullptr;  // where its reply went
    std::vector<uint8_t> reply;            // the encoded reply
    double last_used_s = 0;                // server clock of the last request
    int64_t newest_utime_us = INT64_MIN;   // the newest utime its requests carried
  };
  // what an evicted session leaves behind
  struct Tombstone {
    int64_t last_request_id = 0;
    int64_t newest_utime_us = INT64_MIN;
  };
  enum class Kind { kSpec, kReset, kStep, kObserve, kImage };

  void Dispatch(const std::string& channel, const uint8_t* data, int size);
  // (kind, raw request) => reply bytes and channel, through the exactly-once cache
  void HandleCached(Kind kind, const uint8_t* data, int size);
  // (kind, decoded request) => encoded reply; status set in the reply
  std::vector<uint8_t> Process(Kind kind, int64_t client_id, int64_t request_id, bool* ok);
  std::vector<uint8_t> ProcessBatch(Kind kind, bool* ok);
  std::vector<uint8_t> ProcessImage(int64_t client_id, int64_t request_id, bool* ok);
  // (kind, request's ids, status, message) => the encoded error reply of that kind: its header
  // (FillReplyHeader) and empty contents
  std::vector<uint8_t> ErrorReply(Kind kind, int64_t client_id, int64_t request_id, int8_t status,
                                  const std::string& message);
  // (reply of any type, request's ids, status, message) => the header fields every reply type
  // shares filled: utime now, the request's ids echoed, the status, the message clipped to
  // printable ASCII, this run's incarnation id and spec hash
  template <typename Reply>
  void FillReplyHeader(Reply* r, int64_t client_id, int64_t request_id, int8_t status,
                       const std::string& message) const;
  // (reset, step or observe) => the batch reply's kind on the wire (KIND_*)
  static int8_t WireKind(Kind kind);
  void HandleStatus(const uint8_t* data, int size);
  // (channel, reply) => published (signed with a key) and counted as a reply
  void Publish(const std::string& channel, const std::vector<uint8_t>& bytes);
  // (channel, bytes) => published, signed with a key
  void Send(const std::string& channel, const std::vector<uint8_t>& bytes);
  // (env ids) => "" when there are some and they fit in one reply, else the error (status in
  // *status); range and repeats are the backend's to check
  std::string CheckEnvCount(const std::vector<int32_t>& ids, int8_t* status);
  // (client id, now) => its session, a new one, or null when the cache is full of sessions
  // used within the retry horizon
  ClientEntry* FindOrAddClient(int64_t client_id, double now_s);
  void OnAnnounce(const uint8_t* data, int size);
  void SubscribeRequests();
  double Now() const;
  int64_t WallNowMicros() const;
  // (a session's newest utime) => true when a replay of any of its requests would be refused
  // by the acceptance window (always without a key: then nothing is refused by time)
  bool OutsideWindow(int64_t newest_utime_us) const;
  void BuildSpecReply();
  void PublishJointStates();
  void PublishAnnounce(double now_s);

  Backend* backend_;
  Transport* transport_;
  ServerOptions options_;
  Channels channels_;
  std::vector<int> tokens_;
  ServerCounters counters_;
  armenv_msgs::spec_reply_t spec_reply_;  // the spec, header fields filled per request
  int64_t spec_hash_ = 0;
  int max_envs_per_request_ = 0;
  std::unordered_map<int64_t, ClientEntry> clients_;
  // evicted sessions: client id => what it left, oldest first in tombstone_order_
  std::unordered_map<int64_t, Tombstone> tombstones_;
  std::deque<int64_t> tombstone_order_;
  int64_t incarnation_id_ = 0;
  std::string conflict_;
  bool requests_subscribed_ = false;
  // decoded requests and the reply, reused between messages (the step's actions and the
  // reply's observations flat: the backend reads and writes them in place)
  armenv_msgs::reset_request_t reset_;
  FlatStepRequest step_;
  armenv_msgs::observe_request_t observe_;
  FlatBatchReply batch_;
  armenv_msgs::image_request_t image_request_;
  armenv_msgs::image_reply_t image_reply_;
  ResetOptionValues reset_options_;
  int32_t spec_protocol_version_ = 0;  // of the spec request being processed
  int64_t request_incarnation_ = 0;    // incarnation_id of the request being processed
  int64_t request_utime_ = 0;          // utime of the request being processed
  int64_t start_wall_us_ = 0;          // wall clock when this server was made
  // stream and heartbeat clocks, s
  double start_s_ = -1;
  double next_joint_state_s_ = 0;
  double next_announce_s_ = 0;
  double busy_s_ = 0;  // time spent in HandleMessage since the last heartbeat
  double last_announce_s_ = 0;
  double last_tick_s_ = 0;
};

}  // namespace armenv::net
