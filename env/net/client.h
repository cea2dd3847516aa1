// The C++ client of armenv's LCM protocol: blocking spec, reset, step, observe, image and status
// requests, each with a per-attempt timeout and retries that resend the very same bytes (same
// request_id), so a lost request or reply never loses or doubles a step (the server answers a
// repeat from its reply cache). Batch helpers split any number of envs into requests that fit
// the server's max_envs_per_request.
//
// Every reply is checked against its request and the spec before it is returned: the server's
// incarnation id and spec hash (a change means a restarted or another server), env ids, sizes,
// finite values, known codes. A mismatch throws ProtocolError; nothing a peer sends crashes the
// client. Request ids start at the wall clock in microseconds, so a client restarted with the
// same client_id continues above its earlier ids; when the server answers ABORTED (the session
// was advanced by another sender) to a request sent once, the client takes a fresh client_id
// and sends it again (it cannot have acted), and after a retry it throws (it may have acted).
#pragma once

#include <armenv_msgs/batch_reply_t.hpp>
#include <armenv_msgs/image_reply_t.hpp>
#include <armenv_msgs/observe_request_t.hpp>
#include <armenv_msgs/reset_request_t.hpp>
#include <armenv_msgs/spec_reply_t.hpp>
#include <armenv_msgs/status_reply_t.hpp>
#include <armenv_msgs/step_request_t.hpp>

#include <chrono>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "env/net/auth.h"
#include "env/net/backend.h"
#include "env/net/protocol.h"
#include "env/net/spec_document.h"
#include "env/net/transport.h"

namespace armenv::net {

struct ClientOptions {
  std::string server_name;  // the server's unique name (its channels carry it)
  int timeout_ms = 100;     // wait for a reply this long before resending
  int max_attempts = 50;    // sends per request (first one included) before TimeoutError
  int64_t client_id = 0;    // 0 = random
  AuthKey auth{};           // with a key: requests are signed, unsigned replies ignored
};

// the server answered with a status other than OK: a StatusError whose code() is the reply's
// status, what() "NAME: message"
class RequestError : public StatusError {
 public:
  RequestError(int8_t status, const std::string& message)
      : StatusError(static_cast<StatusCode>(status), StatusName(status) + ": " + message) {}
  // the reply's status as the wire carries it
  int8_t status() const { return static_cast<int8_t>(code()); }
};

// a reply that contradicts its request or the spec (wrong env ids or sizes, non-finite values,
// unknown codes), or one from another server incarnation or spec
class ProtocolError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// no reply after every attempt
class TimeoutError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ClientStats {
  int64_t requests = 0;         // requests completed (a reply arrived)
  int64_t sends = 0;            // publishes, retries included
  int64_t retries = 0;          // resends after a timeout
  int64_t ignored = 0;          // replies for other clients or older requests, or malformed
  int64_t unauthenticated = 0;  // replies dropped for a missing or wrong HMAC trailer
  int64_t rekeys = 0;           // fresh client ids taken after an ABORTED first send
};

class Client {
 public:
  // Subscribes to the server's reply channels. Throws std::invalid_argument on a bad name.
  Client(Transport* transport, ClientOptions options);
  ~Client();
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;

  // () => the server's spec (fetched on the first call, then cached). Throws RequestError,
  // TimeoutError; std::runtime_error when the server speaks another protocol version;
  // ProtocolError when the spec contradicts itself.
  const ServedSpec& Spec();

  // One request each, at most spec().max_envs_per_request envs (the spec is fetched first).
  // Throw RequestError on an error status, TimeoutError when no reply came, ProtocolError when
  // the reply does not match the request and the spec.
  // (env ids, one seed per env or none (each env continues its own RNG stream), options) =>
  // first observations
  armenv_msgs::batch_reply_t Reset(const std::vector<int32_t>& env_ids,
                                   const std::vector<int64_t>& seeds = {},
                                   const ResetOptionValues& options = {});
  // (env ids, mode, actions (n x action_dim)) => step results
  armenv_msgs::batch_reply_t Step(const std::vector<int32_t>& env_ids, int8_t mode,
                                  const std::vector<std::vector<double>>& actions);
  // (env ids) => current observations, nothing stepped
  armenv_msgs::batch_reply_t Observe(const std::vector<int32_t>& env_ids);
  // (env id) => its camera image now (spec().image_width x image_height RGB), nothing stepped;
  // RequestError FAILED_PRECONDITION when the server has no camera
  armenv_msgs::image_reply_t Image(int32_t env_id);
  // () => the server's counters (not deduplicated; retried like the others)
  armenv_msgs::status_reply_t Status();

  // Batch helpers: any number of envs, split into requests of max_envs_per_request in order;
  // the results are concatenated in the order of env_ids.
  armenv_msgs::batch_reply_t ResetBatch(const std::vector<int32_t>& env_ids,
                                        const std::vector<int64_t>& seeds = {},
                                        const ResetOptionValues& options = {});
  armenv_msgs::batch_reply_t StepBatch(const std::vector<int32_t>& env_ids, int8_t mode,
                                       const std::vector<std::vector<double>>& actions);
  armenv_msgs::batch_reply_t ObserveBatch(const std::vector<int32_t>& env_ids);

  // Asynchronous requests, for a pool that keeps many clients in flight over one transport:
  // Start* publishes the request (at most one in flight per client; the spec must have been
  // fetched) and returns at once. The owner pumps the transport (Transport::Handle) and calls
  // Poll(), which resends the same bytes when an attempt's timeout passed and says whether the
  // reply is in; Finish() then returns it checked as the blocking calls do. Same exactly-once
  // rules and errors as the blocking calls (TimeoutError from Poll after max_attempts sends,
  // RequestError / ProtocolError from Finish); an ABORTED first send is sent again under a
  // fresh client id inside Poll.
  // (env ids, one seed per env or none, options) => reset request in flight
  void StartReset(const std::vector<int32_t>& env_ids, const std::vector<int64_t>& seeds = {},
                  const ResetOptionValues& options = {});
  // (env ids, mode, actions (n x action_dim, flat)) => step request in flight
  void StartStep(const std::vector<int32_t>& env_ids, int8_t mode,
                 const std::vector<double>& actions);
  // (env ids) => observe request in flight
  void StartObserve(const std::vector<int32_t>& env_ids);
  // true while a Start*ed request has not been Finish()ed
  bool in_flight() const { return async_.active; }
  // () => true when the reply is in (call Finish); resends when the attempt's timeout passed
  bool Poll();
  // () => milliseconds until Poll next resends (0 when due or the reply is in)
  int PollDueMs() const;
  // () => the reply of the request in flight, checked; the client is free again
  armenv_msgs::batch_reply_t Finish();
  // () => the request in flight forgotten unanswered (its server is given up)
  void Abandon();

  int64_t client_id() const { return options_.client_id; }
  const ClientStats& stats() const { return stats_; }
  // wall time of the last completed request, first send to reply, seconds
  double last_round_trip_s() const { return last_round_trip_s_; }
  const Channels& channels() const { return channels_; }

 private:
  enum class Expect { kNone, kSpec, kBatch, kStatus, kImage };
  // (channel, encoded request with request_id) => waits for the matching reply, resending;
  // returns how many times the request was sent
  int Call(const std::string& channel, const std::vector<uint8_t>& request, int64_t request_id,
           Expect expect);
  // (channel, request) => header filled (ids, incarnation), signed, sent through Call
  template <typename Request>
  int Send(const std::string& channel, Request* request, Expect expect);
  // (channel, acting request) => Send, once more under a fresh client id when the first and
  // only send was ABORTED; the reply's status then in the reply message
  template <typename Request>
  void SendActing(const std::string& channel, Request* request, Expect expect);
  void OnReply(Expect kind, const uint8_t* data, int size);
  // (reply's incarnation and spec hash) => ProtocolError when they are not the spec's
  void CheckIdentity(int64_t incarnation_id, int64_t spec_hash, const char* what) const;
  // (kind, env ids) => the batch reply, checked against the request and the spec
  armenv_msgs::batch_reply_t TakeBatch(int8_t kind, const std::vector<int32_t>& env_ids);
  // (spec reply with status OK and this protocol) => the spec it serves, checked
  ServedSpec CheckSpec(const armenv_msgs::spec_reply_t& s) const;
  [[noreturn]] void Fail(const std::string& what) const;
  // the request in flight: (re)encoded with the current client id and sent
  void AsyncSend();

  // the asynchronous request in flight (Start*, Poll, Finish)
  struct Async {
    bool active = false;
    int8_t kind = 0;  // kKindReset, kKindStep or kKindObserve
    std::vector<int32_t> env_ids;
    armenv_msgs::reset_request_t reset;
    armenv_msgs::step_request_t step;
    armenv_msgs::observe_request_t observe;
    std::string channel;
    std::vector<uint8_t> bytes;  // the encoded request, resent as it is
    int sends = 0;               // of the current bytes
    bool rekeyed = false;        // sent again under a fresh client id after an ABORTED
    std::chrono::steady_clock::time_point start;
    std::chrono::steady_clock::time_point deadline;  // of the current attempt
  };
  Async async_;

  Transport* transport_;
  ClientOptions options_;
  Channels channels_;
  std::vector<int> tokens_;
  int64_t next_request_id_ = 1;
  // the request being waited for
  Expect expect_ = Expect::kNone;
  int64_t pending_id_ = 0;
  bool got_ = false;
  armenv_msgs::spec_reply_t spec_reply_;
  armenv_msgs::batch_reply_t batch_reply_;
  armenv_msgs::status_reply_t status_reply_;
  armenv_msgs::image_reply_t image_reply_;
  std::optional<ServedSpec> spec_;
  ClientStats stats_;
  double last_round_trip_s_ = 0;
};

// (batch replies in order) => one reply with their results concatenated
armenv_msgs::batch_reply_t ConcatReplies(const std::vector<armenv_msgs::batch_reply_t>& parts);

}  // namespace armenv::net
