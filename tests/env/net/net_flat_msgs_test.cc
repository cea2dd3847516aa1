// The flat step messages (env/net/flat_msgs.h) against lcm-gen's own code: a step_request_t that
// lcm-gen encodes decodes into FlatStepRequest with the same fields and the actions row after
// row; a FlatBatchReply encodes to exactly the bytes of lcm-gen's batch_reply_t with the same
// values; and the decoder refuses what lcm-gen's decode refuses on bytes that passed validation.
#include <gtest/gtest.h>
#include <armenv_msgs/batch_reply_t.hpp>
#include <armenv_msgs/step_request_t.hpp>

#include <random>
#include <vector>

#include "env/net/flat_msgs.h"
#include "env/net/wire.h"

namespace armenv::net {
namespace {

// random messages per check, with 0..kMaxLen envs and values per env
constexpr int kMessages = 200;
constexpr int kMaxLen = 6;

struct Gen {
  std::mt19937_64 rng{777};
  int Len() { return static_cast<int>(rng() % (kMaxLen + 1)); }
  double D() { return std::uniform_real_distribution<double>(-1e3, 1e3)(rng); }
  int64_t I() { return static_cast<int64_t>(rng()); }
  template <typename T>
  std::vector<T> Is(int n) {
    std::vector<T> v(n);
    for (auto& x : v) x = static_cast<T>(rng());
    return v;
  }
  std::vector<double> Ds(int n) {
    std::vector<double> v(n);
    for (double& x : v) x = D();
    return v;
  }
};

template <typename Msg>
std::vector<uint8_t> LcmBytes(const Msg& m) {
  std::vector<uint8_t> bytes(m.getEncodedSize());
  EXPECT_EQ(m.encode(bytes.data(), 0, static_cast<int>(bytes.size())),
            static_cast<int>(bytes.size()));
  return bytes;
}

TEST(NetFlatMsgs, StepRequestDecodesAsLcmGenWithActionsFlat) {
  Gen g;
  for (int k = 0; k < kMessages; ++k) {
    armenv_msgs::step_request_t m{};
    m.utime = g.I();
    m.client_id = g.I();
    m.request_id = g.I();
    m.mode = static_cast<int8_t>(g.I());
    m.num_envs = g.Len();
    m.action_dim = g.Len();
    m.env_ids = g.Is<int32_t>(m.num_envs);
    m.actions.resize(m.num_envs);
    for (auto& row : m.actions) row = g.Ds(m.action_dim);
    m.incarnation_id = g.I();
    const std::vector<uint8_t> bytes = LcmBytes(m);
    FlatStepRequest f;
    ASSERT_EQ(SafeDecode(StepRequestSchema(), bytes.data(), bytes.size(), &f), WireError::kNone);
    EXPECT_EQ(f.utime, m.utime);
    EXPECT_EQ(f.client_id, m.client_id);
    EXPECT_EQ(f.request_id, m.request_id);
    EXPECT_EQ(f.mode, m.mode);
    EXPECT_EQ(f.num_envs, m.num_envs);
    EXPECT_EQ(f.action_dim, m.action_dim);
    EXPECT_EQ(f.env_ids, m.env_ids);
    EXPECT_EQ(f.incarnation_id, m.incarnation_id);
    std::vector<double> flat;
    for (const auto& row : m.actions) flat.insert(flat.end(), row.begin(), row.end());
    EXPECT_EQ(f.actions, flat);
    // every strict prefix fails to decode (the decoder never reads past the end)
    for (size_t n = 0; n < bytes.size(); n += 7) {
      FlatStepRequest p;
      EXPECT_LT(p.decode(bytes.data(), 0, static_cast<int>(n)), 0) << "prefix " << n;
    }
  }
  // another type's bytes are refused on the fingerprint
  armenv_msgs::batch_reply_t other{};
  const std::vector<uint8_t> bytes = LcmBytes(other);
  FlatStepRequest f;
  EXPECT_LT(f.decode(bytes.data(), 0, static_cast<int>(bytes.size())), 0);
}

TEST(NetFlatMsgs, BatchReplyEncodesToLcmGenBytes) {
  Gen g;
  for (int k = 0; k < kMessages; ++k) {
    armenv_msgs::batch_reply_t m{};
    m.utime = g.I();
    m.client_id = g.I();
    m.request_id = g.I();
    m.kind = static_cast<int8_t>(g.I());
    m.status = static_cast<int8_t>(g.I());
    m.message = std::string(g.Len() * 3, 'm');
    m.num_envs = g.Len();
    m.obs_dim = g.Len();
    const int n = m.num_envs;
    m.env_ids = g.Is<int32_t>(n);
    m.observation.resize(n);
    for (auto& row : m.observation) row = g.Ds(m.obs_dim);
    m.reward = g.Ds(n);
    m.terminated = g.Is<int8_t>(n);
    m.truncated = g.Is<int8_t>(n);
    m.diverged = g.Is<int8_t>(n);
    m.step_type = g.Is<int8_t>(n);
    m.discount = g.Ds(n);
    m.episode_step = g.Is<int32_t>(n);
    m.incarnation_id = g.I();
    m.spec_hash = g.I();
    m.action_clipped = g.Is<int8_t>(n);
    m.success = g.Is<int8_t>(n);

    FlatBatchReply f;
    f.utime = m.utime;
    f.client_id = m.client_id;
    f.request_id = m.request_id;
    f.kind = m.kind;
    f.status = m.status;
    f.message = m.message;
    f.num_envs = m.num_envs;
    f.obs_dim = m.obs_dim;
    f.env_ids = m.env_ids;
    for (const auto& row : m.observation) {
      f.observation.insert(f.observation.end(), row.begin(), row.end());
    }
    f.reward = m.reward;
    f.terminated = m.terminated;
    f.truncated = m.truncated;
    f.diverged = m.diverged;
    f.step_type = m.step_type;
    f.discount = m.discount;
    f.episode_step = m.episode_step;
    f.incarnation_id = m.incarnation_id;
    f.spec_hash = m.spec_hash;
    f.action_clipped = m.action_clipped;
    f.success = m.success;
    ASSERT_EQ(f.getEncodedSize(), m.getEncodedSize());
    EXPECT_EQ(Encode(f), LcmBytes(m)) << "message " << k;
    if (n > 0 && m.obs_dim > 0) {
      EXPECT_EQ(f.row(n - 1)[m.obs_dim - 1], m.observation[n - 1][m.obs_dim - 1]);
    }
    // a buffer too short is an error, never a write past its end
    std::vector<uint8_t> small(f.getEncodedSize() - 1);
    EXPECT_LT(f.encode(small.data(), 0, static_cast<int>(small.size())), 0);
  }
  // arrays shorter than num_envs are refused (lcm-gen would read out of bounds)
  FlatBatchReply bad;
  bad.num_envs = 2;
  bad.obs_dim = 1;
  std::vector<uint8_t> buffer(bad.getEncodedSize());
  EXPECT_LT(bad.encode(buffer.data(), 0, static_cast<int>(buffer.size())), 0);
}

}  // namespace
}  // namespace armenv::net
