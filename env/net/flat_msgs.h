// The two messages of the step path with their 2-D arrays flat: step_request_t's actions and
// batch_reply_t's observation are one contiguous (num_envs x dim) vector instead of lcm-gen's
// vector of rows, so the server decodes actions straight into the span the backend steps from
// and encodes the observations the backend wrote in place, without copying them row by row.
// Same fields, same names, same bytes: decode/encode follow lcm-gen's code for the .lcm files
// field for field with LCM's own primitives (lcm_coretypes.h), and a test checks both against
// lcm-gen's encoding of random messages (tests/env/net_wire_test.cc).
#pragma once

#include <lcm/lcm_coretypes.h>
#include <armenv_msgs/batch_reply_t.hpp>
#include <armenv_msgs/step_request_t.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace armenv::net {

// step_request_t with actions flat (num_envs x action_dim)
struct FlatStepRequest {
  int64_t utime = 0;
  int64_t client_id = 0;
  int64_t request_id = 0;
  int8_t mode = 0;
  int32_t num_envs = 0;
  int32_t action_dim = 0;
  std::vector<int32_t> env_ids;  // (num_envs)
  std::vector<double> actions;   // (num_envs x action_dim), row-major
  int64_t incarnation_id = 0;

  static const char* getTypeName() { return "step_request_t"; }

  // (bytes, offset, length) => bytes consumed, or < 0 (lcm-gen's decode contract). Only for bytes
  // that passed ValidateMessage(StepRequestSchema()), as SafeDecode does.
  int decode(const void* buf, int offset, int maxlen) {
    int pos = 0;
    int64_t hash = 0;
    if (!Read(__int64_t_decode_array(buf, offset + pos, maxlen - pos, &hash, 1), &pos)) return -1;
    if (hash != armenv_msgs::step_request_t::getHash()) return -1;
    auto field = [&](int tlen) { return Read(tlen, &pos); };
    if (!field(__int64_t_decode_array(buf, offset + pos, maxlen - pos, &utime, 1)) ||
        !field(__int64_t_decode_array(buf, offset + pos, maxlen - pos, &client_id, 1)) ||
        !field(__int64_t_decode_array(buf, offset + pos, maxlen - pos, &request_id, 1)) ||
        !field(__int8_t_decode_array(buf, offset + pos, maxlen - pos, &mode, 1)) ||
        !field(__int32_t_decode_array(buf, offset + pos, maxlen - pos, &num_envs, 1)) ||
        !field(__int32_t_decode_array(buf, offset + pos, maxlen - pos, &action_dim, 1))) {
      return -1;
    }
    if (num_envs < 0 || action_dim < 0 || num_envs > (maxlen - pos) / 4) return -1;
    env_ids.resize(num_envs);
    if (num_envs > 0 &&
        !field(__int32_t_decode_array(buf, offset + pos, maxlen - pos, env_ids.data(), num_envs))) {
      return -1;
    }
    const int64_t values = static_cast<int64_t>(num_envs) * action_dim;
    if (values > (maxlen - pos) / 8) return -1;
    actions.resize(static_cast<size_t>(values));
    if (values > 0 && !field(__double_decode_array(buf, offset + pos, maxlen - pos, actions.data(),
                                                   static_cast<int>(values)))) {
      return -1;
    }
    if (!field(__int64_t_decode_array(buf, offset + pos, maxlen - pos, &incarnation_id, 1))) {
      return -1;
    }
    return pos;
  }

 private:
  static bool Read(int tlen, int* pos) {
    if (tlen < 0) return false;
    *pos += tlen;
    return true;
  }
};

// batch_reply_t with observation flat (num_envs x obs_dim)
struct FlatBatchReply {
  static constexpr int8_t STATUS_OK = armenv_msgs::batch_reply_t::STATUS_OK;

  int64_t utime = 0;
  int64_t client_id = 0;
  int64_t request_id = 0;
  int8_t kind = 0;
  int8_t status = 0;
  std::string message;
  int32_t num_envs = 0;
  int32_t obs_dim = 0;
  std::vector<int32_t> env_ids;       // (num_envs)
  std::vector<double> observation;    // (num_envs x obs_dim), row-major
  std::vector<double> reward;         // (num_envs)
  std::vector<int8_t> terminated;     // (num_envs)
  std::vector<int8_t> truncated;      // (num_envs)
  std::vector<int8_t> diverged;       // (num_envs)
  std::vector<int8_t> step_type;      // (num_envs)
  std::vector<double> discount;       // (num_envs)
  std::vector<int32_t> episode_step;  // (num_envs)
  int64_t incarnation_id = 0;
  int64_t spec_hash = 0;
  std::vector<int8_t> action_clipped;  // (num_envs)
  std::vector<int8_t> success;         // (num_envs)

  static const char* getTypeName() { return "batch_reply_t"; }

  // row i of the observation (obs_dim values)
  double* row(int i) { return observation.data() + static_cast<size_t>(i) * obs_dim; }
  const double* row(int i) const { return observation.data() + static_cast<size_t>(i) * obs_dim; }

  // the encoded size, hash included (lcm-gen's getEncodedSize)
  int getEncodedSize() const {
    const int n = num_envs;
    return 8 + 8 * 3 + 1 + 1 + 4 + static_cast<int>(message.size()) + 1 + 4 + 4 + 4 * n +
           8 * n * obs_dim + 8 * n + 4 * n + 8 * n + 4 * n + 8 + 8 + n + n;
  }

  // (buffer, offset, length) => bytes written, or < 0: lcm-gen's encode() of the same message
  int encode(void* buf, int offset, int maxlen) const {
    int pos = 0;
    bool ok = true;
    auto put = [&](int tlen) {
      if (tlen < 0) ok = false;
      if (ok) pos += tlen;
    };
    const int64_t hash = armenv_msgs::batch_reply_t::getHash();
    const int n = num_envs;
    put(__int64_t_encode_array(buf, offset + pos, maxlen - pos, &hash, 1));
    put(__int64_t_encode_array(buf, offset + pos, maxlen - pos, &utime, 1));
    put(__int64_t_encode_array(buf, offset + pos, maxlen - pos, &client_id, 1));
    put(__int64_t_encode_array(buf, offset + pos, maxlen - pos, &request_id, 1));
    put(__int8_t_encode_array(buf, offset + pos, maxlen - pos, &kind, 1));
    put(__int8_t_encode_array(buf, offset + pos, maxlen - pos, &status, 1));
    char* message_cstr = const_cast<char*>(message.c_str());
    put(__string_encode_array(buf, offset + pos, maxlen - pos, &message_cstr, 1));
    put(__int32_t_encode_array(buf, offset + pos, maxlen - pos, &num_envs, 1));
    put(__int32_t_encode_array(buf, offset + pos, maxlen - pos, &obs_dim, 1));
    if (!ok) return -1;
    if (n > 0) {
      if (static_cast<int>(env_ids.size()) < n || static_cast<int>(reward.size()) < n ||
          static_cast<int>(terminated.size()) < n || static_cast<int>(truncated.size()) < n ||
          static_cast<int>(diverged.size()) < n || static_cast<int>(step_type.size()) < n ||
          static_cast<int>(discount.size()) < n || static_cast<int>(episode_step.size()) < n ||
          static_cast<int>(action_clipped.size()) < n || static_cast<int>(success.size()) < n ||
          observation.size() < static_cast<size_t>(n) * obs_dim) {
        return -1;  // lcm-gen would read out of bounds here
      }
      put(__int32_t_encode_array(buf, offset + pos, maxlen - pos, env_ids.data(), n));
      if (obs_dim > 0) {
        put(__double_encode_array(buf, offset + pos, maxlen - pos, observation.data(),
                                  n * obs_dim));
      }
      put(__double_encode_array(buf, offset + pos, maxlen - pos, reward.data(), n));
      put(__int8_t_encode_array(buf, offset + pos, maxlen - pos, terminated.data(), n));
      put(__int8_t_encode_array(buf, offset + pos, maxlen - pos, truncated.data(), n));
      put(__int8_t_encode_array(buf, offset + pos, maxlen - pos, diverged.data(), n));
      put(__int8_t_encode_array(buf, offset + pos, maxlen - pos, step_type.data(), n));
      put(__double_encode_array(buf, offset + pos, maxlen - pos, discount.data(), n));
      put(__int32_t_encode_array(buf, offset + pos, maxlen - pos, episode_step.data(), n));
    }
    put(__int64_t_encode_array(buf, offset + pos, maxlen - pos, &incarnation_id, 1));
    put(__int64_t_encode_array(buf, offset + pos, maxlen - pos, &spec_hash, 1));
    if (n > 0) {
      put(__int8_t_encode_array(buf, offset + pos, maxlen - pos, action_clipped.data(), n));
      put(__int8_t_encode_array(buf, offset + pos, maxlen - pos, success.data(), n));
    }
    return ok ? pos : -1;
  }
};

}  // namespace armenv::net
