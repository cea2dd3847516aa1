#include "env/net/client.h"

#include <armenv_msgs/image_request_t.hpp>
#include <armenv_msgs/observe_request_t.hpp>
#include <armenv_msgs/reset_request_t.hpp>
#include <armenv_msgs/spec_request_t.hpp>
#include <armenv_msgs/status_request_t.hpp>
#include <armenv_msgs/step_request_t.hpp>

#include <algorithm>
#include <chrono>

#include "env/net/wire.h"

namespace armenv::net {
namespace {

using Clock = std::chrono::steady_clock;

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

void Client::Call(const std::string& channel, const std::vector<uint8_t>& request,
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
      return;
    }
  }
  expect_ = Expect::kNone;
  throw TimeoutError("no reply from server '" + options_.server_name + "' on " + channel +
                     " after " + std::to_string(options_.max_attempts) + " attempts of " +
                     std::to_string(options_.timeout_ms) + " ms");
}

const armenv_msgs::spec_reply_t& Client::Spec() {
  if (spec_) return *spec_;
  armenv_msgs::spec_request_t r;
  r.utime = NowMicros();
  r.client_id = options_.client_id;
  r.request_id = next_request_id_++;
  r.protocol_version = kProtocolVersion;
  Call(channels_.spec_request, Encode(r), r.request_id, Expect::kSpec);
  if (spec_reply_.status != kStatusOk) throw RequestError(spec_reply_.status, spec_reply_.message);
  if (spec_reply_.protocol_version != kProtocolVersion) {
    throw std::runtime_error("server '" + options_.server_name + "' speaks protocol version " +
                             std::to_string(spec_reply_.protocol_version) + ", this client " +
                             std::to_string(kProtocolVersion));
  }
  spec_ = spec_reply_;
  return *spec_;
}

armenv_msgs::batch_reply_t Client::TakeBatch() {
  if (batch_reply_.status != kStatusOk) {
    throw RequestError(batch_reply_.status, batch_reply_.message);
  }
  return std::move(batch_reply_);
}

armenv_msgs::batch_reply_t Client::Reset(const std::vector<int32_t>& env_ids,
                                         const std::vector<int64_t>& seeds,
                                         const ResetOptions& options) {
  armenv_msgs::reset_request_t r;
  r.utime = NowMicros();
  r.client_id = options_.client_id;
  r.request_id = next_request_id_++;
  r.num_envs = static_cast<int32_t>(env_ids.size());
  r.env_ids = env_ids;
  r.num_seeds = static_cast<int32_t>(seeds.size());
  r.seeds = seeds;
  r.num_options = static_cast<int32_t>(options.size());
  for (const auto& [name, value] : options) {
    r.option_names.push_back(name);
    r.option_values.push_back(value);
  }
  Call(channels_.reset, Encode(r), r.request_id, Expect::kBatch);
  return TakeBatch();
}

armenv_msgs::batch_reply_t Client::Step(const std::vector<int32_t>& env_ids, int8_t mode,
                                        const std::vector<std::vector<double>>& actions) {
  armenv_msgs::step_request_t r;
  r.utime = NowMicros();
  r.client_id = options_.client_id;
  r.request_id = next_request_id_++;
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
  Call(channels_.step, Encode(r), r.request_id, Expect::kBatch);
  return TakeBatch();
}

armenv_msgs::batch_reply_t Client::Observe(const std::vector<int32_t>& env_ids) {
  armenv_msgs::observe_request_t r;
  r.utime = NowMicros();
  r.client_id = options_.client_id;
  r.request_id = next_request_id_++;
  r.num_envs = static_cast<int32_t>(env_ids.size());
  r.env_ids = env_ids;
  Call(channels_.observe, Encode(r), r.request_id, Expect::kBatch);
  return TakeBatch();
}

armenv_msgs::image_reply_t Client::Image(int32_t env_id) {
  armenv_msgs::image_request_t r;
  r.utime = NowMicros();
  r.client_id = options_.client_id;
  r.request_id = next_request_id_++;
  r.env_id = env_id;
  Call(channels_.image_request, Encode(r), r.request_id, Expect::kImage);
  if (image_reply_.status != kStatusOk) {
    throw RequestError(image_reply_.status, image_reply_.message);
  }
  return std::move(image_reply_);
}

armenv_msgs::status_reply_t Client::Status() {
  armenv_msgs::status_request_t r;
  r.utime = NowMicros();
  r.client_id = options_.client_id;
  r.request_id = next_request_id_++;
  Call(channels_.status_request, Encode(r), r.request_id, Expect::kStatus);
  if (status_reply_.status != kStatusOk) {
    throw RequestError(status_reply_.status, status_reply_.message);
  }
  return status_reply_;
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
                                              const ResetOptions& options) {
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
