// armenv's LCM server: request/reply, exactly-once stepping, status counters, the joint-state
// stream and the heartbeat, over a Backend and a Transport.
//
// Every message arrives as raw bytes, is validated (wire.h) before decoding, and is dropped
// and counted when malformed; nothing a client sends can throw out of HandleMessage.
// Exactly-once: per client_id the server keeps the last request_id, a digest of that request
// and the reply it sent. A repeat of that request_id with the same content gets the stored
// reply again without acting; an older request_id gets FAILED_PRECONDITION; a newer one acts.
#pragma once

#include <armenv_msgs/batch_reply_t.hpp>
#include <armenv_msgs/image_reply_t.hpp>
#include <armenv_msgs/image_request_t.hpp>
#include <armenv_msgs/observe_request_t.hpp>
#include <armenv_msgs/reset_request_t.hpp>
#include <armenv_msgs/spec_reply_t.hpp>
#include <armenv_msgs/step_request_t.hpp>

#include <atomic>
#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include "env/net/backend.h"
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
  int max_clients = 1024;        // reply-cache entries; the least recently used is evicted
  double publish_rate = 0;       // joint-state messages per second, 0 = off
  double announce_period = 1.0;  // seconds between heartbeats, 0 = off
};

struct ServerCounters {
  int64_t requests = 0;      // well-formed requests, duplicates included
  int64_t replies = 0;       // replies published, re-sent ones included
  int64_t errors = 0;        // replies with a status other than OK
  int64_t dropped = 0;       // messages dropped undecoded
  int64_t duplicates = 0;    // repeats answered from the cache
  int64_t stale = 0;         // requests older than the client's last one
  int64_t env_steps = 0;     // env steps taken
  int64_t env_resets = 0;    // env resets done
  int64_t images = 0;        // camera images sent (re-sent ones not counted)
  int64_t joint_states = 0;  // joint-state messages published
  int64_t announces = 0;     // heartbeats published
};

// (counters) => "requests=… replies=… errors=… dropped=… duplicates=… stale=… env_steps=… …"
std::string FormatCounters(const ServerCounters& c);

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

  // serve until `stop` becomes true: handle messages (waking at least every 50 ms) and tick
  void Run(const std::atomic<bool>& stop);

  const ServerCounters& counters() const { return counters_; }
  const Channels& channels() const { return channels_; }
  const std::string& name() const { return options_.name; }
  int64_t spec_hash() const { return spec_hash_; }
  int max_envs_per_request() const { return max_envs_per_request_; }
  int num_clients() const { return static_cast<int>(clients_.size()); }

 private:
  struct ClientEntry {
    int64_t last_request_id = 0;
    uint64_t digest = 0;                   // of the last request's bytes (utime excluded)
    const std::string* channel = nullptr;  // where its reply went
    std::vector<uint8_t> reply;            // the encoded reply
    uint64_t last_used = 0;
  };
  enum class Kind { kSpec, kReset, kStep, kObserve, kImage };

  void Dispatch(const std::string& channel, const uint8_t* data, int size);
  // (kind, raw request) => reply bytes and channel, through the exactly-once cache
  void HandleCached(Kind kind, const uint8_t* data, int size);
  // (kind, decoded request) => encoded reply; status set in the reply
  std::vector<uint8_t> Process(Kind kind, int64_t client_id, int64_t request_id, bool* ok);
  std::vector<uint8_t> ProcessBatch(Kind kind, bool* ok);
  std::vector<uint8_t> ProcessImage(int64_t client_id, int64_t request_id, bool* ok);
  std::vector<uint8_t> ErrorReply(Kind kind, int64_t client_id, int64_t request_id, int8_t status,
                                  const std::string& message);
  void HandleStatus(const uint8_t* data, int size);
  void Publish(const std::string& channel, const std::vector<uint8_t>& bytes);
  // (env ids) => "" when all are in range and distinct, else the error (status in *status)
  std::string CheckEnvIds(const std::vector<int32_t>& ids, int8_t* status);
  ClientEntry* FindOrAddClient(int64_t client_id);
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
  uint64_t use_clock_ = 0;
  std::vector<uint8_t> was_reset_;  // per env: 1 once reset (num_envs)
  std::vector<uint8_t> id_marks_;   // scratch for the distinct-id check (num_envs)
  // decoded requests and the reply, reused between messages
  armenv_msgs::reset_request_t reset_;
  armenv_msgs::step_request_t step_;
  armenv_msgs::observe_request_t observe_;
  armenv_msgs::batch_reply_t batch_;
  armenv_msgs::image_request_t image_request_;
  armenv_msgs::image_reply_t image_reply_;
  ResetOptions reset_options_;
  int32_t spec_protocol_version_ = 0;  // of the spec request being processed
  // stream and heartbeat clocks, s
  double start_s_ = -1;
  double next_joint_state_s_ = 0;
  double next_announce_s_ = 0;
  double busy_s_ = 0;  // time spent in HandleMessage since the last heartbeat
  double last_announce_s_ = 0;
};

}  // namespace armenv::net
