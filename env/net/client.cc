#include "env/net/client.h"

#include <armenv_msgs/image_request_t.hpp>
#include <armenv_msgs/observe_request_t.hpp>
#include <armenv_msgs/reset_request_t.hpp>
#include <armenv_msgs/spec_request_t.hpp>
#include <armenv_msgs/status_request_t.hpp>
#include <armenv_msgs/step_request_t.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "env/net/server.h"
#include "env/net/wire.h"

namespace armenv::net {
namespace {

using Clock = std::chrono::steady_clock;

std::string Hex(int64_t v) {
  char text[24];
  std::snprintf(text, sizeof(text), "%016llx", static_cast<unsigned long long>(v));
  return text;
}

// (the client's key, whether the server ever answered it) => why a running server may stay
// silent: a keyed server drops what is not signed with its key, an unkeyed one what carries a
// trailer ("" once it answered: then the key was right)
std::string NoReplyHint(const AuthKey& auth, bool answered_before) {
  if (answered_before) return "";
  if (auth.enabled()) {
    return " (is it running? it may require another key than this client's, or none)";
  }
  return " (is it running? it may require a key: give the client the server's --auth-key-file)";
}

bool KnownStatus(int8_t s) { return StatusCodeName(static_cast<StatusCode>(s)) != nullptr; }

bool Finite(const std::vector<double>& v) {
  for (double x : v) {
    if (!std::isfinite(x)) return false;
  }
  return true;
}

}  // namespace

Client::Client(Transport* transport, ClientOptions options)
    : transport_(transport), options_(std::move(options)), channels_(options_.server_name) {
  if (!ValidServerName(options_.server_name)) {
    throw std::invalid_argument("server name '" + options_.server_name +
                                "' must be 1-32 characters of [A-Za-z0-9_-]");
  }
  if (options_.timeout_ms < 1 || options_.max_attempts < 1) {
    throw std::invalid_argument("timeout_ms and max_attempts must be >= 1");
  }
  if (options_.client_id == 0) options_.client_id = RandomClientId();
  // request ids start at the wall clock (us): a client restarted with the same id continues
  // above the ids of its earlier run (each request takes far more than 1 us)
  next_request_id_ = std::max<int64_t>(1, NowMicros());
  tokens_.push_back(transport_->Subscribe(
      channels_.spec_reply,
      [this](const std::string&, const uint8_t* d, int n) { OnReply(Expect::kSpec, d, n); }));
  tokens_.push_back(transport_->Subscribe(
      channels_.reply,
      [this](const std::string&, const uint8_t* d, int n) { OnReply(Expect::kBatch, d, n); }));
  tokens_.push_back(transport_->Subscribe(
      channels_.status_reply,
      [this](const std::string&, const uint8_t* d, int n) { OnReply(Expect::kStatus, d, n); }));
  tokens_.push_back(transport_->Subscribe(
      channels_.image_reply,
      [this](const std::string&, const uint8_t* d, int n) { OnReply(Expect::kImage, d, n); }));
}

Client::~Client() {
  for (int token : tokens_) transport_->Unsubscribe(token);
}

void Client::OnReply(Expect kind, const uint8_t* data, int size) {
  // peek at client_id and request_id (after the fingerprint and utime) before decoding
  if (size < 32 || kind != expect_ || got_ || ReadInt64BigEndian(data, 16) != options_.client_id ||
      ReadInt64BigEndian(data, 24) != pending_id_) {
    ++stats_.ignored;
    return;
  }
  // with a key, only replies signed with it count (a forged one is ignored, the real one waited
  // for)
  if (!options_.auth.Verify(data, size)) {
    ++stats_.unauthenticated;
    return;
  }
  size = options_.auth.PayloadSize(size);
  // decode into fresh messages: lcm-gen's decode() leaves an array untouched when its length
  // is 0, so a reused message would keep the previous reply's entries
  WireError error = WireError::kNone;
  switch (kind) {
    case Expect::kSpec:
      spec_reply_ = {};
      error = SafeDecode(SpecReplySchema(), data, size, &spec_reply_);
      break;
    case Expect::kBatch:
      batch_reply_ = {};
      error = SafeDecode(BatchReplySchema(), data, size, &batch_reply_);
      break;
    case Expect::kStatus:
      status_reply_ = {};
      error = SafeDecode(StatusReplySchema(), data, size, &status_reply_);
      break;
    case Expect::kImage:
      image_reply_ = {};
      error = SafeDecode(ImageReplySchema(), data, size, &image_reply_);
      break;
    case Expect::kNone:
      break;
  }
  if (error != WireError::kNone) {
    ++stats_.ignored;
    return;
  }
  got_ = true;
}

int Client::Call(const std::string& channel, const std::vector<uint8_t>& request,
                 int64_t request_id, Expect expect) {
  expect_ = expect;
  pending_id_ = request_id;
  got_ = false;
  const Clock::time_point start = Clock::now();
  for (int attempt = 0; attempt < options_.max_attempts; ++attempt) {
    if (attempt > 0) ++stats_.retries;
    ++stats_.sends;
    if (transport_->Publish(channel, request.data(), static_cast<int>(request.size())) < 0) {
      throw std::runtime_error("cannot publish on " + channel);
    }
    const Clock::time_point deadline =
        Clock::now() + std::chrono::milliseconds(options_.timeout_ms);
    while (!got_) {
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
      if (left.count() <= 0) break;
      if (transport_->Handle(static_cast<int>(left.count())) < 0) {
        throw std::runtime_error("LCM failed while waiting for a reply");
      }
    }
    if (got_) {
      expect_ = Expect::kNone;
      ++stats_.requests;
      last_round_trip_s_ = std::chrono::duration<double>(Clock::now() - start).count();
      return attempt + 1;
    }
  }
  expect_ = Expect::kNone;
  throw TimeoutError("no reply from server '" + options_.server_name + "' on " + channel +
                     " after " + std::to_string(options_.max_attempts) + " attempts of " +
                     std::to_string(options_.timeout_ms) + " ms" +
                     NoReplyHint(options_.auth, spec_.has_value()));
}

void Client::Fail(const std::string& what) const {
  throw ProtocolError("protocol error from server '" + options_.server_name + "': " + what);
}

template <typename Request>
int Client::Send(const std::string& channel, Request* r, Expect expect) {
  r->utime = NowMicros();
  r->client_id = options_.client_id;
  r->request_id = next_request_id_++;
  r->incarnation_id = spec_ ? spec_->incarnation_id : 0;
  std::vector<uint8_t> bytes = Encode(*r);
  options_.auth.Sign(&bytes);
  return Call(channel, bytes, r->request_id, expect);
}

template <typename Request>
void Client::SendActing(const std::string& channel, Request* r, Expect expect) {
  Spec();  // the incarnation every acting request names
  const int sends = Send(channel, r, expect);
  const int8_t status = expect == Expect::kImage ? image_reply_.status : batch_reply_.status;
  // ABORTED: another sender advanced this client id's session. Sent once, the request cannot
  // have acted: send it again under a fresh id. Sent more often, it may have: report that.
  if (status != kStatusAborted) return;
  if (sends != 1) {
    std::string& message = expect == Expect::kImage ? image_reply_.message : batch_reply_.message;
    message += " (after " + std::to_string(sends) +
               " sends of this request: it may have acted before; another sender uses client_id " +
               std::to_string(options_.client_id) + ")";
    return;
  }
  options_.client_id = RandomClientId();
  next_request_id_ = std::max(next_request_id_, NowMicros());
  ++stats_.rekeys;
  Send(channel, r, expect);
}

void Client::CheckIdentity(int64_t incarnation_id, int64_t spec_hash, const char* what) const {
  if (!spec_) return;
  if (incarnation_id != spec_->incarnation_id || spec_hash != spec_->spec_hash) {
    Fail(std::string(what) + " comes from server incarnation " + Hex(incarnation_id) +
         " with spec hash " + Hex(spec_hash) + ", but this client's spec is incarnation " +
         Hex(spec_->incarnation_id) + " with spec hash " + Hex(spec_->spec_hash) +
         ": the server restarted or another server answers under its name; make a new client");
  }
}

ServedSpec Client::CheckSpec(const armenv_msgs::spec_reply_t& r) const {
  auto need = [&](bool ok, const std::string& what) {
    if (!ok) Fail("spec reply: " + what);
  };
  need(r.server_name == options_.server_name, "server name '" + r.server_name + "'");
  need(r.incarnation_id != 0, "incarnation id 0");
  need(r.num_envs >= 1, "num_envs " + std::to_string(r.num_envs));
  need(r.max_envs_per_request >= 1 && r.max_envs_per_request <= r.num_envs,
       "max_envs_per_request " + std::to_string(r.max_envs_per_request) + " for " +
           std::to_string(r.num_envs) + " envs");
  // the env's document: typed, bounded, consistent (spec_document.h)
  ServedSpec spec;
  try {
    spec = ReadSpecReply(r);
  } catch (const SpecDocumentError& e) {
    Fail(std::string("spec reply: ") + e.what());
  }
  need(static_cast<int64_t>(spec.image_width) * spec.image_height * 3 <= kMaxImageBytes,
       "image size " + std::to_string(spec.image_width) + "x" + std::to_string(spec.image_height));
  return spec;
}

const ServedSpec& Client::Spec() {
  if (spec_) return *spec_;
  armenv_msgs::spec_request_t r;
  r.protocol_version = kProtocolVersion;
  Send(channels_.spec_request, &r, Expect::kSpec);
  if (!KnownStatus(spec_reply_.status))
    Fail("unknown status " + std::to_string(spec_reply_.status));
  if (spec_reply_.status != kStatusOk) throw RequestError(spec_reply_.status, spec_reply_.message);
  if (spec_reply_.protocol_version != kProtocolVersion) {
    throw std::runtime_error("server '" + options_.server_name + "' speaks protocol version " +
                             std::to_string(spec_reply_.protocol_version) + ", this client " +
                             std::to_string(kProtocolVersion));
  }
  spec_ = CheckSpec(spec_reply_);
  return *spec_;
}

armenv_msgs::batch_reply_t Client::TakeBatch(int8_t kind, const std::vector<int32_t>& env_ids) {
  const armenv_msgs::batch_reply_t& r = batch_reply_;
  CheckIdentity(r.incarnation_id, r.spec_hash, "the reply");
  if (!KnownStatus(r.status)) Fail("unknown status " + std::to_string(r.status));
  if (r.kind != kind) {
    Fail("reply of kind " + std::to_string(r.kind) + " to a request of kind " +
         std::to_string(kind));
  }
  if (r.status != kStatusOk) throw RequestError(r.status, r.message);
  // an OK reply has one row per requested env, in the request's order, of the spec's size
  const int n = static_cast<int>(env_ids.size());
  if (r.num_envs != n || r.env_ids != env_ids) {
    Fail("an OK reply with " + std::to_string(r.num_envs) + " env(s) to a request of " +
         std::to_string(n) + " (or other env ids)");
  }
  if (r.obs_dim != spec_->obs_dim) {
    Fail("observations of " + std::to_string(r.obs_dim) + " values, the spec says " +
         std::to_string(spec_->obs_dim));
  }
  for (int i = 0; i < n; ++i) {
    const std::string env = "env " + std::to_string(env_ids[i]) + ": ";
    if (!Finite(r.observation[i])) Fail(env + "non-finite observation");
    if (!std::isfinite(r.reward[i]) || !std::isfinite(r.discount[i])) {
      Fail(env + "non-finite reward or discount");
    }
    if ((r.terminated[i] & ~1) || (r.truncated[i] & ~1) || (r.diverged[i] & ~1) ||
        (r.success[i] & ~1) || r.step_type[i] < kStepFirst || r.step_type[i] > kStepLast ||
        r.episode_step[i] < 0) {
      Fail(env + "flags, step type or episode step out of range");
    }
  }
  return std::move(batch_reply_);
}

armenv_msgs::batch_reply_t Client::Reset(const std::vector<int32_t>& env_ids,
                                         const std::vector<int64_t>& seeds,
                                         const ResetOptionValues& options) {
  armenv_msgs::reset_request_t r;
  r.num_envs = static_cast<int32_t>(env_ids.size());
  r.env_ids = env_ids;
  r.num_seeds = static_cast<int32_t>(seeds.size());
  r.seeds = seeds;
  r.num_options = static_cast<int32_t>(options.size());
  for (const auto& [name, value] : options) {
    r.option_names.push_back(name);
    r.option_values.push_back(value);
  }
  SendActing(channels_.reset, &r, Expect::kBatch);
  return TakeBatch(kKindReset, env_ids);
}

armenv_msgs::batch_reply_t Client::Step(const std::vector<int32_t>& env_ids, int8_t mode,
                                        const std::vector<std::vector<double>>& actions) {
  armenv_msgs::step_request_t r;
  r.mode = mode;
  r.num_envs = static_cast<int32_t>(env_ids.size());
  r.action_dim = actions.empty() ? 0 : static_cast<int32_t>(actions[0].size());
  // every row must have action_dim entries, or encode() would read past a short row
  for (const auto& a : actions) {
    if (static_cast<int32_t>(a.size()) != r.action_dim) {
      throw std::invalid_argument("actions rows differ in length");
    }
  }
  if (actions.size() != env_ids.size()) {
    throw std::invalid_argument(std::to_string(actions.size()) + " actions for " +
                                std::to_string(env_ids.size()) + " envs");
  }
  r.env_ids = env_ids;
  r.actions = actions;
  SendActing(channels_.step, &r, Expect::kBatch);
  return TakeBatch(kKindStep, env_ids);
}

armenv_msgs::batch_reply_t Client::Observe(const std::vector<int32_t>& env_ids) {
  armenv_msgs::observe_request_t r;
  r.num_envs = static_cast<int32_t>(env_ids.size());
  r.env_ids = env_ids;
  SendActing(channels_.observe, &r, Expect::kBatch);
  return TakeBatch(kKindObserve, env_ids);
}

armenv_msgs::image_reply_t Client::Image(int32_t env_id) {
  armenv_msgs::image_request_t r;
  r.env_id = env_id;
  SendActing(channels_.image_request, &r, Expect::kImage);
  const armenv_msgs::image_reply_t& m = image_reply_;
  CheckIdentity(m.incarnation_id, m.spec_hash, "the image reply");
  if (!KnownStatus(m.status)) Fail("unknown status " + std::to_string(m.status));
  if (m.status != kStatusOk) throw RequestError(m.status, m.message);
  const int64_t bytes = static_cast<int64_t>(spec_->image_width) * spec_->image_height * 3;
  if (m.env_id != env_id || m.width != spec_->image_width || m.height != spec_->image_height ||
      m.channels != 3 || m.num_bytes != bytes || m.episode_step < 0 || !std::isfinite(m.sim_time)) {
    Fail("image reply for env " + std::to_string(m.env_id) + " of " + std::to_string(m.width) +
         "x" + std::to_string(m.height) + "x" + std::to_string(m.channels) +
         " to a request for env " + std::to_string(env_id) + " of the spec's " +
         std::to_string(spec_->image_width) + "x" + std::to_string(spec_->image_height) + "x3");
  }
  return std::move(image_reply_);
}

armenv_msgs::status_reply_t Client::Status() {
  armenv_msgs::status_request_t r;
  Send(channels_.status_request, &r, Expect::kStatus);
  CheckIdentity(status_reply_.incarnation_id, status_reply_.spec_hash, "the status reply");
  if (!KnownStatus(status_reply_.status)) {
    Fail("unknown status " + std::to_string(status_reply_.status));
  }
  if (status_reply_.status != kStatusOk) {
    throw RequestError(status_reply_.status, status_reply_.message);
  }
  return status_reply_;
}

void Client::AsyncSend() {
  Async& a = async_;
  auto header = [&](auto* r) {
    r->utime = NowMicros();
    r->client_id = options_.client_id;
    r->request_id = next_request_id_++;
    r->incarnation_id = spec_->incarnation_id;
    a.bytes = Encode(*r);
    pending_id_ = r->request_id;
  };
  if (a.kind == kKindReset) {
    header(&a.reset);
    a.channel = channels_.reset;
  } else if (a.kind == kKindStep) {
    header(&a.step);
    a.channel = channels_.step;
  } else {
    header(&a.observe);
    a.channel = channels_.observe;
  }
  options_.auth.Sign(&a.bytes);
  expect_ = Expect::kBatch;
  got_ = false;
  a.sends = 1;
  ++stats_.sends;
  if (transport_->Publish(a.channel, a.bytes.data(), static_cast<int>(a.bytes.size())) < 0) {
    throw std::runtime_error("cannot publish on " + a.channel);
  }
  a.deadline = Clock::now() + std::chrono::milliseconds(options_.timeout_ms);
}

void Client::StartReset(const std::vector<int32_t>& env_ids, const std::vector<int64_t>& seeds,
                        const ResetOptionValues& options) {
  if (async_.active) throw std::logic_error("a request is already in flight");
  Spec();
  auto& r = async_.reset;
  r = {};
  r.num_envs = static_cast<int32_t>(env_ids.size());
  r.env_ids = env_ids;
  r.num_seeds = static_cast<int32_t>(seeds.size());
  r.seeds = seeds;
  r.num_options = static_cast<int32_t>(options.size());
  for (const auto& [name, value] : options) {
    r.option_names.push_back(name);
    r.option_values.push_back(value);
  }
  async_.kind = kKindReset;
  async_.env_ids = env_ids;
  async_.active = true;
  async_.rekeyed = false;
  async_.start = Clock::now();
  AsyncSend();
}

void Client::StartStep(const std::vector<int32_t>& env_ids, int8_t mode,
                       const std::vector<double>& actions) {
  if (async_.active) throw std::logic_error("a request is already in flight");
  // the mode's length; for a mode the spec does not list, whatever the rows hold (the server
  // names the mode in its refusal)
  const ModeSpec* served = Spec().FindMode(mode);
  const int a = served            ? served->size()
                : env_ids.empty() ? 0
                                  : static_cast<int>(actions.size() / env_ids.size());
  if (actions.size() != env_ids.size() * static_cast<size_t>(a)) {
    throw std::invalid_argument(std::to_string(actions.size()) + " action values for " +
                                std::to_string(env_ids.size()) + " envs of " + std::to_string(a));
  }
  auto& r = async_.step;
  r.mode = mode;
  r.num_envs = static_cast<int32_t>(env_ids.size());
  r.action_dim = a;
  r.env_ids = env_ids;
  r.actions.resize(env_ids.size());
  for (size_t i = 0; i < env_ids.size(); ++i) {
    r.actions[i].assign(actions.begin() + i * a, actions.begin() + (i + 1) * a);
  }
  async_.kind = kKindStep;
  async_.env_ids = env_ids;
  async_.active = true;
  async_.rekeyed = false;
  async_.start = Clock::now();
  AsyncSend();
}

void Client::StartObserve(const std::vector<int32_t>& env_ids) {
  if (async_.active) throw std::logic_error("a request is already in flight");
  Spec();
  auto& r = async_.observe;
  r.num_envs = static_cast<int32_t>(env_ids.size());
  r.env_ids = env_ids;
  async_.kind = kKindObserve;
  async_.env_ids = env_ids;
  async_.active = true;
  async_.rekeyed = false;
  async_.start = Clock::now();
  AsyncSend();
}

bool Client::Poll() {
  Async& a = async_;
  if (!a.active) throw std::logic_error("no request in flight");
  if (got_) {
    // ABORTED: another sender advanced this session. Sent once, the request cannot have acted:
    // send it again under a fresh id (as SendActing does). Sent more often, it may have.
    if (batch_reply_.status == kStatusAborted && a.sends == 1 && !a.rekeyed) {
      options_.client_id = RandomClientId();
      next_request_id_ = std::max(next_request_id_, NowMicros());
      ++stats_.rekeys;
      a.rekeyed = true;
      AsyncSend();
      return false;
    }
    if (batch_reply_.status == kStatusAborted && a.sends != 1) {
      batch_reply_.message += " (after " + std::to_string(a.sends) +
                              " sends of this request: it may have acted before; another sender "
                              "uses client_id " +
                              std::to_string(options_.client_id) + ")";
    }
    return true;
  }
  if (Clock::now() < a.deadline) return false;
  if (a.sends >= options_.max_attempts) {
    a.active = false;
    expect_ = Expect::kNone;
    throw TimeoutError("no reply from server '" + options_.server_name + "' on " + a.channel +
                       " after " + std::to_string(options_.max_attempts) + " attempts of " +
                       std::to_string(options_.timeout_ms) + " ms" +
                       NoReplyHint(options_.auth, spec_.has_value()));
  }
  ++a.sends;
  ++stats_.sends;
  ++stats_.retries;
  if (transport_->Publish(a.channel, a.bytes.data(), static_cast<int>(a.bytes.size())) < 0) {
    throw std::runtime_error("cannot publish on " + a.channel);
  }
  a.deadline = Clock::now() + std::chrono::milliseconds(options_.timeout_ms);
  return false;
}

int Client::PollDueMs() const {
  if (!async_.active || got_) return 0;
  const auto left =
      std::chrono::duration_cast<std::chrono::milliseconds>(async_.deadline - Clock::now());
  return static_cast<int>(std::max<int64_t>(0, left.count()));
}

armenv_msgs::batch_reply_t Client::Finish() {
  if (!async_.active || !got_) throw std::logic_error("no reply to finish");
  async_.active = false;
  expect_ = Expect::kNone;
  ++stats_.requests;
  last_round_trip_s_ = std::chrono::duration<double>(Clock::now() - async_.start).count();
  return TakeBatch(async_.kind, async_.env_ids);
}

void Client::Abandon() {
  async_.active = false;
  expect_ = Expect::kNone;
  got_ = false;
}

armenv_msgs::batch_reply_t ConcatReplies(const std::vector<armenv_msgs::batch_reply_t>& parts) {
  armenv_msgs::batch_reply_t out;
  if (parts.empty()) return out;
  out = parts.front();
  for (size_t p = 1; p < parts.size(); ++p) {
    const auto& r = parts[p];
    out.num_envs += r.num_envs;
    out.env_ids.insert(out.env_ids.end(), r.env_ids.begin(), r.env_ids.end());
    out.observation.insert(out.observation.end(), r.observation.begin(), r.observation.end());
    out.reward.insert(out.reward.end(), r.reward.begin(), r.reward.end());
    out.terminated.insert(out.terminated.end(), r.terminated.begin(), r.terminated.end());
    out.truncated.insert(out.truncated.end(), r.truncated.begin(), r.truncated.end());
    out.diverged.insert(out.diverged.end(), r.diverged.begin(), r.diverged.end());
    out.step_type.insert(out.step_type.end(), r.step_type.begin(), r.step_type.end());
    out.discount.insert(out.discount.end(), r.discount.begin(), r.discount.end());
    out.episode_step.insert(out.episode_step.end(), r.episode_step.begin(), r.episode_step.end());
    out.action_clipped.insert(out.action_clipped.end(), r.action_clipped.begin(),
                              r.action_clipped.end());
    out.success.insert(out.success.end(), r.success.begin(), r.success.end());
    out.request_id = r.request_id;
  }
  return out;
}

namespace {
// (n, chunk) => [begin, end) ranges covering 0..n
std::vector<std::pair<size_t, size_t>> Chunks(size_t n, size_t chunk) {
  std::vector<std::pair<size_t, size_t>> out;
  for (size_t b = 0; b < n; b += chunk) out.emplace_back(b, std::min(n, b + chunk));
  return out;
}
}  // namespace

armenv_msgs::batch_reply_t Client::ResetBatch(const std::vector<int32_t>& env_ids,
                                              const std::vector<int64_t>& seeds,
                                              const ResetOptionValues& options) {
  if (!seeds.empty() && seeds.size() != env_ids.size()) {
    throw std::invalid_argument(std::to_string(seeds.size()) + " seeds for " +
                                std::to_string(env_ids.size()) + " envs");
  }
  std::vector<armenv_msgs::batch_reply_t> parts;
  for (auto [b, e] : Chunks(env_ids.size(), Spec().max_envs_per_request)) {
    std::vector<int64_t> s;
    if (!seeds.empty()) s.assign(seeds.begin() + b, seeds.begin() + e);
    parts.push_back(Reset({env_ids.begin() + b, env_ids.begin() + e}, s, options));
  }
  return ConcatReplies(parts);
}

armenv_msgs::batch_reply_t Client::StepBatch(const std::vector<int32_t>& env_ids, int8_t mode,
                                             const std::vector<std::vector<double>>& actions) {
  if (actions.size() != env_ids.size()) {
    throw std::invalid_argument(std::to_string(actions.size()) + " actions for " +
                                std::to_string(env_ids.size()) + " envs");
  }
  std::vector<armenv_msgs::batch_reply_t> parts;
  for (auto [b, e] : Chunks(env_ids.size(), Spec().max_envs_per_request)) {
    parts.push_back(Step({env_ids.begin() + b, env_ids.begin() + e}, mode,
                         {actions.begin() + b, actions.begin() + e}));
  }
  return ConcatReplies(parts);
}

armenv_msgs::batch_reply_t Client::ObserveBatch(const std::vector<int32_t>& env_ids) {
  std::vector<armenv_msgs::batch_reply_t> parts;
  for (auto [b, e] : Chunks(env_ids.size(), Spec().max_envs_per_request)) {
    parts.push_back(Observe({env_ids.begin() + b, env_ids.begin() + e}));
  }
  return ConcatReplies(parts);
}

}  // namespace armenv::net
