#include "env/net/server.h"

#include <armenv_msgs/announce_t.hpp>
#include <armenv_msgs/image_request_t.hpp>
#include <armenv_msgs/joint_state_t.hpp>
#include <armenv_msgs/spec_reply_v5_t.hpp>
#include <armenv_msgs/spec_request_t.hpp>
#include <armenv_msgs/status_reply_t.hpp>
#include <armenv_msgs/status_request_t.hpp>

#include <algorithm>
#include <cassert>
#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "env/net/wire.h"

namespace armenv::net {
namespace {

// error messages are cut to this many characters so a reply's header stays small
constexpr size_t kMaxMessageText = 400;

double SteadySeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// (text) => at most kMaxMessageText characters, bytes outside printable ASCII as \xNN (a name
// from a request may carry NUL or control bytes, which must not reach a reply's string)
std::string Clip(const std::string& text) {
  std::string out;
  for (unsigned char c : text) {
    if (out.size() >= kMaxMessageText) break;
    if (c >= 0x20 && c < 0x7f) {
      out += static_cast<char>(c);
    } else {
      char hex[8];
      std::snprintf(hex, sizeof(hex), "\\x%02x", c);
      out += hex;
    }
  }
  if (out.size() > kMaxMessageText) out.resize(kMaxMessageText);
  return out;
}

// (name) => true when every byte is printable ASCII (a reset option name)
bool PrintableName(const std::string& name) {
  for (unsigned char c : name) {
    if (c < 0x21 || c >= 0x7f) return false;
  }
  return !name.empty();
}

// (value) => "%.17g" text
std::string Number(double v) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.17g", v);
  return text;
}

// the header fields every request carries
struct RequestHeader {
  int64_t client_id = 0;
  int64_t request_id = 0;
  int64_t incarnation_id = 0;
  int64_t utime = 0;
};

// (schema, raw bytes, message) => the bytes validated and decoded into the message, cleared
// first (lcm-gen's decode() leaves an array untouched when its length is 0, so a reused message
// would keep the previous request's entries); its header fields copied to *header whatever the
// result
template <typename Request>
WireError DecodeRequest(const MessageSchema& schema, const uint8_t* data, int size, Request* m,
                        RequestHeader* header) {
  *m = {};
  const WireError error = SafeDecode(schema, data, size, m);
  *header = {m->client_id, m->request_id, m->incarnation_id, m->utime};
  return error;
}

}  // namespace

std::string FormatCounters(const ServerCounters& c, int64_t socket_drops) {
  std::ostringstream out;
  out << "requests=" << c.requests << " replies=" << c.replies << " errors=" << c.errors
      << " dropped=" << c.dropped << " duplicates=" << c.duplicates << " stale=" << c.stale
      << " env_steps=" << c.env_steps << " env_resets=" << c.env_resets << " images=" << c.images
      << " joint_states=" << c.joint_states << " announces=" << c.announces
      << " unauthenticated=" << c.unauthenticated << " sessions_refused=" << c.sessions_refused
      << " evictions=" << c.evictions << " expired=" << c.expired
      << " announces_ignored=" << c.announces_ignored << " socket_drops=";
  if (socket_drops < 0) {
    out << "n/a";
  } else {
    out << socket_drops;
  }
  return out.str();
}

Server::Server(Backend* backend, Transport* transport, ServerOptions options)
    : backend_(backend),
      transport_(transport),
      options_(std::move(options)),
      channels_(options_.name.empty() ? (options_.name = RandomServerName()) : options_.name) {
  if (!ValidServerName(options_.name)) {
    throw std::invalid_argument("server name '" + options_.name +
                                "' must be 1-32 characters of [A-Za-z0-9_-]");
  }
  if (options_.max_clients < 1) throw std::invalid_argument("max_clients must be >= 1");
  if (!(options_.retry_horizon_s >= 0) || options_.tombstones_per_client < 0) {
    throw std::invalid_argument("retry_horizon_s and tombstones_per_client must be >= 0");
  }
  incarnation_id_ = RandomClientId();
  start_wall_us_ = WallNowMicros();
  const EnvSpec& spec = backend_->spec();
  if (spec.num_envs < 1) throw std::invalid_argument("the backend hosts no envs");
  if (spec.modes.empty()) throw std::invalid_argument("the backend has no action mode");
  // how many envs one request may carry so that request and reply stay under 64 KB
  const int per_reply = 8 * spec.obs_dim + 30;
  int longest = 0;  // the longest action of any mode
  for (const ModeSpec& m : spec.modes) longest = std::max(longest, m.size());
  const int per_step = 4 + 8 * longest;
  max_envs_per_request_ =
      std::min({spec.num_envs, (kMaxMessageBytes - kReplyOverheadBytes) / per_reply,
                (kMaxMessageBytes - kReplyOverheadBytes) / per_step});
  if (max_envs_per_request_ < 1) {
    throw std::invalid_argument("one env's observation does not fit in a 64 KB message");
  }
  if (spec.image_width < 0 || spec.image_height < 0 ||
      static_cast<int64_t>(spec.image_width) * spec.image_height * 3 > kMaxImageBytes) {
    throw std::invalid_argument("a " + std::to_string(spec.image_width) + "x" +
                                std::to_string(spec.image_height) +
                                " RGB image does not fit in one 64 KB message (at most " +
                                std::to_string(kMaxImageBytes / 3) + " pixels, e.g. 140x140)");
  }
  BuildSpecReply();

  // raw-bytes subscriptions: decoding happens here, after validation; the heartbeat channel
  // at once (to hear a server with the same name), requests now or after Run's listening
  tokens_.push_back(transport_->Subscribe(
      kAnnounceChannel,
      [this](const std::string&, const uint8_t* data, int size) { OnAnnounce(data, size); }));
  if (options_.listen_s <= 0) SubscribeRequests();
}

void Server::SubscribeRequests() {
  if (requests_subscribed_) return;
  requests_subscribed_ = true;
  auto handler = [this](const std::string& channel, const uint8_t* data, int size) {
    HandleMessage(channel, data, size);
  };
  for (const std::string* ch :
       {&channels_.spec_request, &channels_.reset, &channels_.step, &channels_.observe,
        &channels_.status_request, &channels_.image_request}) {
    tokens_.push_back(transport_->Subscribe(*ch, handler));
  }
}

double Server::Now() const { return options_.clock ? options_.clock() : SteadySeconds(); }

int64_t Server::WallNowMicros() const {
  return options_.wall_clock_us ? options_.wall_clock_us() : NowMicros();
}

bool Server::OutsideWindow(int64_t newest_utime_us) const {
  if (!options_.auth.enabled()) return true;
  // a request of this session is accepted up to window after its utime (a sender's clock may
  // be ahead of ours by up to the window, so its requests may be dated in our future)
  return static_cast<double>(WallNowMicros()) - static_cast<double>(newest_utime_us) >
         options_.auth.window_s() * 1e6;
}

void Server::OnAnnounce(const uint8_t* data, int size) {
  // only a heartbeat signed with our key counts when we have one (others cannot stop us)
  if (!options_.auth.Verify(data, size)) return;
  armenv_msgs::announce_t a;
  if (SafeDecode(AnnounceSchema(), data, options_.auth.PayloadSize(size), &a) != WireError::kNone ||
      a.server_name != options_.name || a.incarnation_id == incarnation_id_ || !conflict_.empty()) {
    return;
  }
  // under a key a heartbeat may be a recording: only one signed inside the acceptance window
  // and after this server started can come from a server running now (a replay of an earlier
  // run's heartbeat is older than our start, whatever the replayer does)
  if (options_.auth.enabled() &&
      (!options_.auth.Fresh(a.utime, WallNowMicros()) || a.utime < start_wall_us_)) {
    ++counters_.announces_ignored;
    return;
  }
  // two servers with one name: the younger one stops (a tie goes by incarnation id); while
  // listening before the start we have not served anything, so we always give way
  const double uptime = start_s_ < 0 || !requests_subscribed_ ? -1.0 : last_tick_s_ - start_s_;
  const bool younger = !requests_subscribed_ || a.uptime_s > uptime ||
                       (a.uptime_s == uptime && a.incarnation_id > incarnation_id_);
  if (!younger) return;
  char text[96];
  std::snprintf(text, sizeof(text), "%016llx, up %.1f s",
                static_cast<unsigned long long>(a.incarnation_id), a.uptime_s);
  conflict_ = "another server announces the name '" + options_.name + "' (incarnation " + text +
              ", " + std::to_string(a.num_envs) + " env(s)); server names must be unique on a bus";
}

Server::~Server() {
  for (int token : tokens_) transport_->Unsubscribe(token);
}

void Server::HandleMessage(const std::string& channel, const uint8_t* data, int size) noexcept {
  const double t0 = SteadySeconds();
  try {
    Dispatch(channel, data, size);
  } catch (...) {
    // only a failure to build or publish a reply gets here (e.g. out of memory): drop it
    ++counters_.dropped;
  }
  busy_s_ += SteadySeconds() - t0;
}

void Server::Dispatch(const std::string& channel, const uint8_t* data, int size) {
  // with a key, a request must end in the HMAC of its bytes; the trailer is then cut off
  if (!options_.auth.Verify(data, size)) {
    ++counters_.unauthenticated;
    return;
  }
  size = options_.auth.PayloadSize(size);
  if (channel == channels_.step) return HandleCached(Kind::kStep, data, size);
  if (channel == channels_.reset) return HandleCached(Kind::kReset, data, size);
  if (channel == channels_.observe) return HandleCached(Kind::kObserve, data, size);
  if (channel == channels_.spec_request) return HandleCached(Kind::kSpec, data, size);
  if (channel == channels_.status_request) return HandleStatus(data, size);
  if (channel == channels_.image_request) return HandleCached(Kind::kImage, data, size);
  ++counters_.dropped;
}

void Server::Publish(const std::string& channel, const std::vector<uint8_t>& bytes) {
  Send(channel, bytes);
  ++counters_.replies;
}

void Server::Send(const std::string& channel, const std::vector<uint8_t>& bytes) {
  if (!options_.auth.enabled()) {
    transport_->Publish(channel, bytes.data(), static_cast<int>(bytes.size()));
    return;
  }
  std::vector<uint8_t> signed_bytes = bytes;
  options_.auth.Sign(&signed_bytes);
  transport_->Publish(channel, signed_bytes.data(), static_cast<int>(signed_bytes.size()));
}

Server::ClientEntry* Server::FindOrAddClient(int64_t client_id, double now_s) {
  auto it = clients_.find(client_id);
  if (it != clients_.end()) return &it->second;
  if (static_cast<int>(clients_.size()) >= options_.max_clients) {
    // evict the least recently used session, but only one idle beyond the retry horizon: a
    // session inside it may still see a retry, which must not act twice
    auto oldest = clients_.begin();
    for (auto c = clients_.begin(); c != clients_.end(); ++c) {
      if (c->second.last_used_s < oldest->second.last_used_s) oldest = c;
    }
    if (now_s - oldest->second.last_used_s <= options_.retry_horizon_s) return nullptr;
    // its last request id stays as a tombstone (bounded, oldest forgotten first). Under a key a
    // session is forgotten only once the acceptance window refuses its every request: a
    // tombstone inside the window is kept, and a session that can be neither remembered nor
    // forgotten stays (the newcomer is refused)
    const size_t max_tombstones =
        static_cast<size_t>(options_.max_clients) * options_.tombstones_per_client;
    if (oldest->second.has_request) {
      while (!tombstone_order_.empty() && tombstone_order_.size() >= max_tombstones &&
             OutsideWindow(tombstones_.at(tombstone_order_.front()).newest_utime_us)) {
        tombstones_.erase(tombstone_order_.front());
        tombstone_order_.pop_front();
      }
      if (tombstone_order_.size() < max_tombstones) {
        const Tombstone t{oldest->second.last_request_id, oldest->second.newest_utime_us};
        if (tombstones_.emplace(oldest->first, t).second) tombstone_order_.push_back(oldest->first);
      } else if (!OutsideWindow(oldest->second.newest_utime_us)) {
        return nullptr;
      }
    }
    clients_.erase(oldest);
    ++counters_.evictions;
  }
  ClientEntry* entry = &clients_[client_id];
  // a session evicted earlier continues from its tombstone
  if (auto t = tombstones_.find(client_id); t != tombstones_.end()) {
    entry->has_request = true;
    entry->last_request_id = t->second.last_request_id;
    entry->newest_utime_us = t->second.newest_utime_us;
    tombstones_.erase(t);
    tombstone_order_.erase(std::find(tombstone_order_.begin(), tombstone_order_.end(), client_id));
  }
  return entry;
}

void Server::HandleCached(Kind kind, const uint8_t* data, int size) {
  // validate the raw bytes, then decode into the reused message of this kind
  WireError error = WireError::kNone;
  RequestHeader header;
  armenv_msgs::spec_request_t spec_request;
  switch (kind) {
    case Kind::kSpec:
      error = DecodeRequest(SpecRequestSchema(), data, size, &spec_request, &header);
      spec_protocol_version_ = spec_request.protocol_version;
      break;
    case Kind::kReset:
      error = DecodeRequest(ResetRequestSchema(), data, size, &reset_, &header);
      break;
    case Kind::kStep:
      error = DecodeRequest(StepRequestSchema(), data, size, &step_, &header);
      break;
    case Kind::kObserve:
      error = DecodeRequest(ObserveRequestSchema(), data, size, &observe_, &header);
      break;
    case Kind::kImage:
      error = DecodeRequest(ImageRequestSchema(), data, size, &image_request_, &header);
      break;
  }
  const int64_t client_id = header.client_id, request_id = header.request_id;
  request_incarnation_ = header.incarnation_id;
  request_utime_ = header.utime;
  if (error != WireError::kNone) {
    ++counters_.dropped;
    return;
  }
  ++counters_.requests;
  const std::string& reply_channel = kind == Kind::kSpec    ? channels_.spec_reply
                                     : kind == Kind::kImage ? channels_.image_reply
                                                            : channels_.reply;

  // a request built for another run of this server (it restarted) is refused unseen: its
  // session, if any, died with that run, and acting on it could act twice
  auto refuse = [&](int8_t status, const std::string& message) {
    ++counters_.errors;
    Publish(reply_channel, ErrorReply(kind, client_id, request_id, status, message));
  };
  if (request_incarnation_ != 0 && request_incarnation_ != incarnation_id_) {
    char text[80];
    std::snprintf(text, sizeof(text), "%016llx, this server is %016llx",
                  static_cast<unsigned long long>(request_incarnation_),
                  static_cast<unsigned long long>(incarnation_id_));
    return refuse(kStatusFailedPrecondition,
                  std::string("the request is for server incarnation ") + text +
                      " (it restarted): nothing was done; fetch the spec again");
  }
  // under a key: a request dated outside the acceptance window may be a recording (or its
  // sender's clock is off); refused unseen, the cache untouched
  if (!options_.auth.Fresh(request_utime_, WallNowMicros())) {
    ++counters_.expired;
    char text[96];
    std::snprintf(
        text, sizeof(text), "%+.1f s from this server's clock, outside the key's window of +-%g s",
        (static_cast<double>(request_utime_) - static_cast<double>(WallNowMicros())) * 1e-6,
        options_.auth.window_s());
    return refuse(kStatusFailedPrecondition,
                  std::string("the request is dated ") + text +
                      ": nothing was done (a replay, or the clocks differ: synchronise them, "
                      "or widen --auth-window on both sides)");
  }
  // spec requests are read-only: answered afresh, they make no session
  if (kind == Kind::kSpec) {
    bool ok = false;
    std::vector<uint8_t> reply = Process(kind, client_id, request_id, &ok);
    if (!ok) ++counters_.errors;
    return Publish(reply_channel, reply);
  }

  // exactly-once: a repeat gets the stored reply, an older id an error
  // (the digest skips the utime field, bytes 8..16, which a client may refresh on retry)
  const uint64_t digest = Fnv1a64(data + 16, size - 16, Fnv1a64(data, 8));
  const double now = Now();
  ClientEntry* entry = FindOrAddClient(client_id, now);
  if (entry == nullptr) {
    ++counters_.sessions_refused;
    return refuse(kStatusResourceExhausted,
                  "the reply cache holds " + std::to_string(clients_.size()) +
                      " sessions, all used within the last " + Number(options_.retry_horizon_s) +
                      " s: nothing was done; retry later (or start the server with a larger "
                      "--max-clients)");
  }
  entry->last_used_s = now;
  entry->newest_utime_us = std::max(entry->newest_utime_us, request_utime_);
  if (entry->has_request && request_id == entry->last_request_id) {
    if (digest == entry->digest && entry->channel != nullptr) {
      ++counters_.duplicates;
      Publish(*entry->channel, entry->reply);
      return;
    }
    ++counters_.stale;
    return refuse(kStatusAborted, "request_id " + std::to_string(request_id) +
                                      " was already used by a different request of this "
                                      "client_id: nothing was done");
  }
  if (entry->has_request && request_id < entry->last_request_id) {
    ++counters_.stale;
    return refuse(kStatusAborted, "stale request_id " + std::to_string(request_id) +
                                      ": this client_id's last request was " +
                                      std::to_string(entry->last_request_id) +
                                      "; nothing was done");
  }

  // act once, then remember the reply for repeats
  bool ok = false;
  std::vector<uint8_t> reply;
  try {
    reply = Process(kind, client_id, request_id, &ok);
  } catch (const std::exception& e) {
    reply = ErrorReply(kind, client_id, request_id, kStatusInternal,
                       std::string("internal error: ") + e.what());
  } catch (...) {
    reply = ErrorReply(kind, client_id, request_id, kStatusInternal, "internal error");
  }
  if (!ok) ++counters_.errors;
  entry->has_request = true;
  entry->last_request_id = request_id;
  entry->digest = digest;
  entry->channel = &reply_channel;
  entry->reply = std::move(reply);
  Publish(reply_channel, entry->reply);
}

template <typename Reply>
void Server::FillReplyHeader(Reply* r, int64_t client_id, int64_t request_id, int8_t status,
                             const std::string& message) const {
  r->utime = NowMicros();
  r->client_id = client_id;
  r->request_id = request_id;
  r->status = status;
  r->message = Clip(message);
  r->incarnation_id = incarnation_id_;
  r->spec_hash = spec_hash_;
}

int8_t Server::WireKind(Kind kind) {
  return kind == Kind::kReset ? kKindReset : kind == Kind::kStep ? kKindStep : kKindObserve;
}

std::vector<uint8_t> Server::ErrorReply(Kind kind, int64_t client_id, int64_t request_id,
                                        int8_t status, const std::string& message) {
  if (kind == Kind::kSpec) {
    armenv_msgs::spec_reply_t r;
    FillReplyHeader(&r, client_id, request_id, status, message);
    r.protocol_version = kProtocolVersion;
    r.server_name = options_.name;
    r.num_envs = r.max_envs_per_request = 0;
    r.spec = "";
    return Encode(r);
  }
  if (kind == Kind::kImage) {
    armenv_msgs::image_reply_t r;
    FillReplyHeader(&r, client_id, request_id, status, message);
    r.env_id = image_request_.env_id;
    r.episode_step = 0;
    r.sim_time = 0;
    r.width = r.height = r.channels = r.num_bytes = 0;
    return Encode(r);
  }
  armenv_msgs::batch_reply_t r;
  FillReplyHeader(&r, client_id, request_id, status, message);
  r.kind = WireKind(kind);
  r.num_envs = 0;
  r.obs_dim = backend_->spec().obs_dim;
  return Encode(r);
}

std::string Server::CheckEnvCount(const std::vector<int32_t>& ids, int8_t* status) {
  if (ids.empty()) {
    *status = kStatusInvalidArgument;
    return "the request names no env";
  }
  if (static_cast<int>(ids.size()) > max_envs_per_request_) {
    *status = kStatusResourceExhausted;
    return std::to_string(ids.size()) + " envs in one request; at most " +
           std::to_string(max_envs_per_request_) + " fit in a reply (split the batch)";
  }
  return "";
}

std::vector<uint8_t> Server::Process(Kind kind, int64_t client_id, int64_t request_id, bool* ok) {
  if (kind == Kind::kSpec) {
    if (spec_protocol_version_ != kProtocolVersion) {
      *ok = false;
      const std::string message = "client speaks protocol version " +
                                  std::to_string(spec_protocol_version_) + ", this server " +
                                  std::to_string(kProtocolVersion);
      // a protocol-5 client reads the error in its own layout (spec_reply_v5_t.lcm)
      if (spec_protocol_version_ == armenv_msgs::spec_reply_v5_t::PROTOCOL_VERSION) {
        armenv_msgs::spec_reply_v5_t r{};
        FillReplyHeader(&r, client_id, request_id, kStatusFailedPrecondition, message);
        r.spec_hash = 0;  // protocol 5's version error carried no spec hash
        r.protocol_version = kProtocolVersion;
        r.server_name = options_.name;
        r.goal_reward = "task";
        return Encode(r);
      }
      return ErrorReply(kind, client_id, request_id, kStatusFailedPrecondition, message);
    }
    spec_reply_.utime = NowMicros();
    spec_reply_.client_id = client_id;
    spec_reply_.request_id = request_id;
    *ok = true;
    return Encode(spec_reply_);
  }
  if (kind == Kind::kImage) return ProcessImage(client_id, request_id, ok);
  batch_.client_id = client_id;
  batch_.request_id = request_id;
  return ProcessBatch(kind, ok);
}

std::vector<uint8_t> Server::ProcessBatch(Kind kind, bool* ok) {
  const EnvSpec& spec = backend_->spec();
  const int64_t client_id = batch_.client_id;
  const int64_t request_id = batch_.request_id;
  auto fail = [&](int8_t status, const std::string& message) {
    *ok = false;
    return ErrorReply(kind, client_id, request_id, status, message);
  };
  const std::vector<int32_t>& ids = kind == Kind::kReset  ? reset_.env_ids
                                    : kind == Kind::kStep ? step_.env_ids
                                                          : observe_.env_ids;
  int8_t status = kStatusOk;
  if (std::string e = CheckEnvCount(ids, &status); !e.empty()) return fail(status, e);

  // the request's shape against the spec (the backend validates what it asks of the envs):
  // everything is checked before anything changes
  if (kind == Kind::kReset) {
    if (std::string e = CheckSeedCount(reset_.num_seeds, reset_.num_envs); !e.empty()) {
      return fail(kStatusInvalidArgument, e);
    }
    if (std::string e =
            CheckResetOptions(spec, reset_.option_names, reset_.option_values, &reset_options_);
        !e.empty()) {
      return fail(kStatusInvalidArgument, e);
    }
  } else if (kind == Kind::kStep) {
    if (std::string e = CheckActionLength(spec, step_.mode, step_.action_dim); !e.empty()) {
      return fail(kStatusInvalidArgument, e);
    }
  }

  // size the reply; the backend fills one row per env
  const int n = static_cast<int>(ids.size());
  FillReplyHeader(&batch_, client_id, request_id, kStatusOk, "");
  batch_.kind = WireKind(kind);
  batch_.num_envs = n;
  batch_.obs_dim = spec.obs_dim;
  batch_.env_ids = ids;
  batch_.observation.assign(static_cast<size_t>(n) * spec.obs_dim, 0.0);
  batch_.reward.assign(n, 0.0);
  batch_.terminated.assign(n, 0);
  batch_.truncated.assign(n, 0);
  batch_.diverged.assign(n, 0);
  batch_.step_type.assign(n, kStepMid);
  batch_.discount.assign(n, 1.0);
  batch_.episode_step.assign(n, 0);
  batch_.action_clipped.assign(n, 0);
  batch_.success.assign(n, 0);
  try {
    if (kind == Kind::kReset) {
      backend_->Reset(ids, reset_.num_seeds ? &reset_.seeds : nullptr, reset_options_, &batch_);
      counters_.env_resets += n;
    } else if (kind == Kind::kStep) {
      backend_->Step(ids, step_.mode, {step_.actions.data(), step_.actions.size()}, &batch_);
      counters_.env_steps += n;
    } else {
      backend_->Observe(ids, &batch_);
    }
  } catch (const StatusError& e) {
    return fail(static_cast<int8_t>(e.code()), e.what());
  } catch (const std::invalid_argument& e) {
    return fail(kStatusInvalidArgument, e.what());
  }
  // no NaN ever leaves the server: the backend guarantees it (sim::Env guards its state once)
#ifndef NDEBUG
  for (int i = 0; i < n; ++i) {
    assert(std::isfinite(batch_.reward[i]) && std::isfinite(batch_.discount[i]));
    for (int k = 0; k < batch_.obs_dim; ++k) assert(std::isfinite(batch_.row(i)[k]));
  }
#endif
  *ok = true;
  return Encode(batch_);
}

std::vector<uint8_t> Server::ProcessImage(int64_t client_id, int64_t request_id, bool* ok) {
  auto fail = [&](int8_t status, const std::string& message) {
    *ok = false;
    return ErrorReply(Kind::kImage, client_id, request_id, status, message);
  };
  const EnvSpec& spec = backend_->spec();
  const int32_t id = image_request_.env_id;
  if (id < 0 || id >= spec.num_envs) {
    return fail(kStatusNotFound, "unknown env id " + std::to_string(id) +
                                     " (this server hosts envs 0.." +
                                     std::to_string(spec.num_envs - 1) + ")");
  }
  FillReplyHeader(&image_reply_, client_id, request_id, kStatusOk, "");
  try {
    backend_->Image(id, &image_reply_);
  } catch (const StatusError& e) {
    return fail(static_cast<int8_t>(e.code()), e.what());
  }
  // the backend's image must be what the spec announced, or the client would misread it
  const int64_t expected = static_cast<int64_t>(spec.image_width) * spec.image_height * 3;
  if (image_reply_.width != spec.image_width || image_reply_.height != spec.image_height ||
      image_reply_.channels != 3 || image_reply_.num_bytes != expected ||
      static_cast<int64_t>(image_reply_.pixels.size()) != expected) {
    return fail(kStatusInternal, "env " + std::to_string(id) + ": the backend's image is " +
                                     std::to_string(image_reply_.width) + "x" +
                                     std::to_string(image_reply_.height) + ", not the spec's " +
                                     std::to_string(spec.image_width) + "x" +
                                     std::to_string(spec.image_height));
  }
  image_reply_.env_id = id;
  *ok = true;
  ++counters_.images;
  return Encode(image_reply_);
}

void Server::HandleStatus(const uint8_t* data, int size) {
  armenv_msgs::status_request_t request;
  if (SafeDecode(StatusRequestSchema(), data, size, &request) != WireError::kNone) {
    ++counters_.dropped;
    return;
  }
  ++counters_.requests;
  // read-only: answered whatever incarnation the request names (the reply names ours)
  armenv_msgs::status_reply_t r;
  r.utime = NowMicros();
  r.client_id = request.client_id;
  r.request_id = request.request_id;
  r.status = kStatusOk;
  r.server_name = options_.name;
  r.uptime_s = start_s_ < 0 ? 0.0 : SteadySeconds() - start_s_;
  r.num_envs = backend_->spec().num_envs;
  r.num_clients = static_cast<int32_t>(clients_.size());
  // the reply counts itself
  ++counters_.replies;
  r.requests = counters_.requests;
  r.replies = counters_.replies;
  r.errors = counters_.errors;
  r.dropped = counters_.dropped;
  r.duplicates = counters_.duplicates;
  r.stale = counters_.stale;
  r.env_steps = counters_.env_steps;
  r.env_resets = counters_.env_resets;
  r.incarnation_id = incarnation_id_;
  r.spec_hash = spec_hash_;
  r.unauthenticated = counters_.unauthenticated;
  r.sessions_refused = counters_.sessions_refused;
  r.socket_drops = transport_->SocketDrops();
  Send(channels_.status_reply, Encode(r));
}

void Server::Tick(double now_s) {
  last_tick_s_ = now_s;
  if (start_s_ < 0) {
    start_s_ = now_s;
    last_announce_s_ = now_s;
    next_joint_state_s_ = now_s;
    next_announce_s_ = now_s;
  }
  if (options_.publish_rate > 0 && now_s >= next_joint_state_s_) {
    PublishJointStates();
    const double period = 1.0 / options_.publish_rate;
    next_joint_state_s_ += period;
    // after a stall, restart the schedule instead of bursting to catch up
    if (next_joint_state_s_ < now_s) next_joint_state_s_ = now_s + period;
  }
  if (options_.announce_period > 0 && now_s >= next_announce_s_) {
    PublishAnnounce(now_s);
    next_announce_s_ = now_s + options_.announce_period;
  }
}

void Server::PublishJointStates() {
  const EnvSpec& spec = backend_->spec();
  const int nj = static_cast<int>(spec.joint_names.size());
  int names_bytes = 0;
  for (const std::string& n : spec.joint_names) names_bytes += 5 + static_cast<int>(n.size());
  const int per_env = 12 + 24 * nj;
  const int fit = (kMaxMessageBytes - kReplyOverheadBytes - names_bytes) / per_env;
  const int n = std::max(0, std::min(spec.num_envs, fit));
  armenv_msgs::joint_state_t js;
  js.utime = NowMicros();
  js.server_name = options_.name;
  js.num_envs = n;
  js.num_joints = nj;
  js.joint_names = spec.joint_names;
  js.env_ids.resize(n);
  js.sim_time.resize(n);
  js.position.assign(n, std::vector<double>(nj));
  js.velocity.assign(n, std::vector<double>(nj));
  js.effort.assign(n, std::vector<double>(nj));
  for (int i = 0; i < n; ++i) {
    js.env_ids[i] = i;
    backend_->JointState(i, &js.sim_time[i], js.position[i].data(), js.velocity[i].data(),
                         js.effort[i].data());
  }
  Send(channels_.joint_state, Encode(js));
  ++counters_.joint_states;
}

void Server::PublishAnnounce(double now_s) {
  armenv_msgs::announce_t a;
  a.utime = NowMicros();
  a.server_name = options_.name;
  a.channel_prefix = channels_.prefix;
  a.protocol_version = kProtocolVersion;
  a.spec_hash = spec_hash_;
  a.num_envs = backend_->spec().num_envs;
  a.num_clients = static_cast<int32_t>(clients_.size());
  const double span = now_s - last_announce_s_;
  a.load = span > 0 ? std::min(1.0, busy_s_ / span) : 0.0;
  a.requests = counters_.requests;
  a.uptime_s = now_s - start_s_;
  a.incarnation_id = incarnation_id_;
  busy_s_ = 0;
  last_announce_s_ = now_s;
  Send(kAnnounceChannel, Encode(a));
  ++counters_.announces;
}

void Server::Run(const std::atomic<bool>& stop) {
  // listen for a server that already has our name before taking requests
  if (!requests_subscribed_) {
    const double until = SteadySeconds() + options_.listen_s;
    while (!stop.load() && conflict_.empty() && SteadySeconds() < until) {
      const int wait_ms = std::max(1, static_cast<int>((until - SteadySeconds()) * 1000.0));
      transport_->Handle(std::min(wait_ms, 50));
    }
    if (stop.load() || !conflict_.empty()) return;
    SubscribeRequests();
  }
  Tick(SteadySeconds());
  int failures = 0;
  while (!stop.load() && conflict_.empty()) {
    // wake for the next due tick, and at least every 50 ms to notice `stop`
    double now = SteadySeconds();
    double next = now + 0.05;
    if (options_.publish_rate > 0) next = std::min(next, next_joint_state_s_);
    if (options_.announce_period > 0) next = std::min(next, next_announce_s_);
    const int wait_ms = std::max(0, static_cast<int>(std::ceil((next - now) * 1000.0)));
    // a signal interrupts LCM's select() (-1, EINTR): that is how SIGINT arrives, not a failure;
    // only a persistent error stops the loop
    if (transport_->Handle(wait_ms) < 0) {
      if (stop.load()) break;
      if (++failures > 100)
        throw std::runtime_error("LCM keeps failing while waiting for messages");
    } else {
      failures = 0;
    }
    Tick(SteadySeconds());
  }
}

std::string CheckSeedCount(int num_seeds, int num_envs) {
  if (num_seeds == 0 || num_seeds == num_envs) return "";
  return std::to_string(num_seeds) + " seeds for " + std::to_string(num_envs) +
         " envs (give none or one per env)";
}

std::string CheckResetOptions(const EnvSpec& spec, const std::vector<std::string>& names,
                              const std::vector<double>& values, ResetOptionValues* out) {
  out->clear();
  for (size_t i = 0; i < names.size() && i < values.size(); ++i) {
    const std::string& name = names[i];
    const double value = values[i];
    if (!PrintableName(name)) {
      return "reset option name '" + name + "' has bytes outside printable ASCII";
    }
    const sim::OptionDecl* option = spec.FindResetOption(name);
    if (option == nullptr) {
      std::string known;
      for (const sim::OptionDecl& k : spec.reset_options) {
        known += (known.empty() ? "" : ", ") + k.name;
      }
      return "unknown reset option '" + name + "' (known: " + (known.empty() ? "none" : known) +
             ")";
    }
    if (!std::isfinite(value)) return "reset option '" + name + "' is not finite";
    // the option's range (a target the arm can reach, a position inside the joint's range)
    const double low = option->low, high = option->high;
    if (!(value >= low && value <= high)) {
      return "reset option '" + name + "' = " + Number(value) + " is outside its range [" +
             Number(low) + ", " + Number(high) + "]";
    }
    for (const auto& [seen, v] : *out) {
      if (seen == name) return "reset option '" + name + "' twice";
    }
    out->emplace_back(name, value);
  }
  return "";
}

std::string CheckActionLength(const EnvSpec& spec, int8_t mode, int action_dim) {
  // the wire's actions array must have its mode's row length to reach the backend (a mode the
  // spec does not list is the backend's to name)
  const ModeSpec* m = spec.FindMode(mode);
  const int expected = m ? m->size() : spec.action_dim;
  if (action_dim == expected) return "";
  return "action length " + std::to_string(action_dim) + ", expected " + std::to_string(expected) +
         (m ? " for mode " + m->name : std::string());
}

}  // namespace armenv::net
