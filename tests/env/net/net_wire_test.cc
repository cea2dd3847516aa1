// The raw-bytes validator against lcm-gen's own encoder: every message lcm-gen encodes is
// accepted and consumed exactly; every truncation, extra byte, foreign fingerprint and hostile
// length (the ones that crash LCM 1.3.1's decode()) is refused without decoding.
#include <gtest/gtest.h>
#include <armenv_msgs/announce_t.hpp>
#include <armenv_msgs/batch_reply_t.hpp>
#include <armenv_msgs/image_reply_t.hpp>
#include <armenv_msgs/image_request_t.hpp>
#include <armenv_msgs/joint_state_t.hpp>
#include <armenv_msgs/observe_request_t.hpp>
#include <armenv_msgs/reset_request_t.hpp>
#include <armenv_msgs/spec_reply_t.hpp>
#include <armenv_msgs/spec_request_t.hpp>
#include <armenv_msgs/status_reply_t.hpp>
#include <armenv_msgs/status_request_t.hpp>
#include <armenv_msgs/step_request_t.hpp>

#include <random>
#include <string>
#include <vector>

#include "env/net/wire.h"

namespace armenv::net {
namespace {

// random messages per type in the cross-check
constexpr int kMessagesPerType = 20;

struct Gen {
  std::mt19937_64 rng{12345};
  int Len() { return static_cast<int>(rng() % 4); }
  double D() { return std::uniform_real_distribution<double>(-10, 10)(rng); }
  int64_t I() { return static_cast<int64_t>(rng()); }
  std::string S() { return std::string(rng() % 6, 'a' + static_cast<char>(rng() % 26)); }
  std::vector<double> Ds(int n) {
    std::vector<double> v(n);
    for (double& x : v) x = D();
    return v;
  }
  std::vector<std::string> Ss(int n) {
    std::vector<std::string> v(n);
    for (auto& x : v) x = S();
    return v;
  }
  template <typename T>
  std::vector<T> Is(int n) {
    std::vector<T> v(n);
    for (auto& x : v) x = static_cast<T>(rng());
    return v;
  }
  std::vector<std::vector<double>> D2(int a, int b) {
    std::vector<std::vector<double>> v(a);
    for (auto& row : v) row = Ds(b);
    return v;
  }
};

template <typename Msg>
void CheckAccepted(const MessageSchema& schema, const Msg& msg) {
  SCOPED_TRACE(schema.type_name);
  std::vector<uint8_t> bytes(msg.getEncodedSize());
  ASSERT_EQ(msg.encode(bytes.data(), 0, static_cast<int>(bytes.size())),
            static_cast<int>(bytes.size()));
  ASSERT_EQ(ValidateMessage(schema, bytes.data(), bytes.size()), WireError::kNone);
  // the decode that follows returns the same message
  Msg back;
  ASSERT_EQ(SafeDecode(schema, bytes.data(), bytes.size(), &back), WireError::kNone);
  std::vector<uint8_t> again(back.getEncodedSize());
  back.encode(again.data(), 0, static_cast<int>(again.size()));
  EXPECT_EQ(again, bytes);
  // every truncation is refused
  for (size_t n = 0; n < bytes.size(); ++n) {
    EXPECT_NE(ValidateMessage(schema, bytes.data(), n), WireError::kNone) << "prefix " << n;
  }
  // one trailing byte is refused
  std::vector<uint8_t> longer = bytes;
  longer.push_back(0);
  EXPECT_EQ(ValidateMessage(schema, longer.data(), longer.size()), WireError::kTrailingBytes);
  // every other type's schema refuses it on the fingerprint
  for (const MessageSchema* other : AllSchemas()) {
    if (other == &schema) continue;
    EXPECT_EQ(ValidateMessage(*other, bytes.data(), bytes.size()), WireError::kFingerprint)
        << other->type_name;
  }
}

TEST(NetWire, FingerprintsAreDistinctAndMatchGeneratedCode) {
  std::vector<int64_t> seen;
  for (const MessageSchema* s : AllSchemas()) {
    for (int64_t f : seen) EXPECT_NE(f, s->fingerprint) << s->type_name;
    seen.push_back(s->fingerprint);
  }
  // computed from the .lcm files by lcm_schema_gen, checked against lcm-gen's getHash()
  EXPECT_EQ(StepRequestSchema().fingerprint, armenv_msgs::step_request_t::getHash());
  EXPECT_EQ(ImageReplySchema().fingerprint, armenv_msgs::image_reply_t::getHash());
  EXPECT_EQ(SpecReplySchema().fingerprint, armenv_msgs::spec_reply_t::getHash());
  EXPECT_EQ(AllSchemas().size(), 13u);  // spec_reply_v5_t too
  // a fingerprint that is not lcm-gen's is a build error, found on first use
  EXPECT_THROW(BuildSchema("x_t", 1, 2, {{"utime", kI64}}), std::logic_error);
  EXPECT_THROW(BuildSchema("x_t", 1, 1, {{"v", kF64, "n"}}), std::logic_error);
}

TEST(NetWire, SchemasAcceptEveryMessageLcmGenEncodes) {
  Gen g;
  for (int k = 0; k < kMessagesPerType; ++k) {
    {
      armenv_msgs::spec_request_t m;
      m.utime = g.I();
      m.client_id = g.I();
      m.request_id = g.I();
      m.protocol_version = static_cast<int32_t>(g.I());
      m.incarnation_id = g.I();
      CheckAccepted(SpecRequestSchema(), m);
    }
    {
      armenv_msgs::status_request_t m;
      m.utime = g.I();
      m.client_id = g.I();
      m.request_id = g.I();
      m.incarnation_id = g.I();
      CheckAccepted(StatusRequestSchema(), m);
    }
    {
      armenv_msgs::reset_request_t m;
      m.utime = g.I();
      m.client_id = g.I();
      m.request_id = g.I();
      m.num_envs = g.Len();
      m.env_ids = g.Is<int32_t>(m.num_envs);
      m.num_seeds = g.Len();
      m.seeds = g.Is<int64_t>(m.num_seeds);
      m.num_options = g.Len();
      m.option_names = g.Ss(m.num_options);
      m.option_values = g.Ds(m.num_options);
      m.incarnation_id = g.I();
      CheckAccepted(ResetRequestSchema(), m);
    }
    {
      armenv_msgs::step_request_t m;
      m.utime = g.I();
      m.client_id = g.I();
      m.request_id = g.I();
      m.mode = static_cast<int8_t>(g.I());
      m.num_envs = g.Len();
      m.action_dim = g.Len();
      m.env_ids = g.Is<int32_t>(m.num_envs);
      m.actions = g.D2(m.num_envs, m.action_dim);
      m.incarnation_id = g.I();
      CheckAccepted(StepRequestSchema(), m);
    }
    {
      armenv_msgs::observe_request_t m;
      m.utime = g.I();
      m.client_id = g.I();
      m.request_id = g.I();
      m.num_envs = g.Len();
      m.env_ids = g.Is<int32_t>(m.num_envs);
      m.incarnation_id = g.I();
      CheckAccepted(ObserveRequestSchema(), m);
    }
    {
      armenv_msgs::batch_reply_t m;
      m.utime = g.I();
      m.client_id = g.I();
      m.request_id = g.I();
      m.kind = 2;
      m.status = 0;
      m.message = g.S();
      m.num_envs = g.Len();
      m.obs_dim = g.Len();
      const int n = m.num_envs;
      m.env_ids = g.Is<int32_t>(n);
      m.observation = g.D2(n, m.obs_dim);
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
      CheckAccepted(BatchReplySchema(), m);
    }
    {
      armenv_msgs::spec_reply_t m;
      m.utime = g.I();
      m.client_id = g.I();
      m.request_id = g.I();
      m.status = 0;
      m.message = g.S();
      m.protocol_version = 1;
      m.server_name = g.S();
      m.spec_hash = g.I();
      m.num_envs = 3;
      m.max_envs_per_request = 3;
      m.incarnation_id = g.I();
      m.spec = g.S();
      CheckAccepted(SpecReplySchema(), m);
    }
    {
      armenv_msgs::status_reply_t m;
      m.utime = g.I();
      m.client_id = g.I();
      m.request_id = g.I();
      m.status = 0;
      m.message = g.S();
      m.server_name = g.S();
      m.uptime_s = g.D();
      m.num_envs = 1;
      m.num_clients = 2;
      m.requests = g.I();
      m.replies = g.I();
      m.errors = g.I();
      m.dropped = g.I();
      m.duplicates = g.I();
      m.stale = g.I();
      m.env_steps = g.I();
      m.env_resets = g.I();
      m.incarnation_id = g.I();
      m.spec_hash = g.I();
      m.unauthenticated = g.I();
      m.sessions_refused = g.I();
      m.socket_drops = g.I();
      CheckAccepted(StatusReplySchema(), m);
    }
    {
      armenv_msgs::joint_state_t m;
      m.utime = g.I();
      m.server_name = g.S();
      m.num_envs = g.Len();
      m.num_joints = g.Len();
      m.joint_names = g.Ss(m.num_joints);
      m.env_ids = g.Is<int32_t>(m.num_envs);
      m.sim_time = g.Ds(m.num_envs);
      m.position = g.D2(m.num_envs, m.num_joints);
      m.velocity = g.D2(m.num_envs, m.num_joints);
      m.effort = g.D2(m.num_envs, m.num_joints);
      CheckAccepted(JointStateSchema(), m);
    }
    {
      armenv_msgs::announce_t m;
      m.utime = g.I();
      m.server_name = g.S();
      m.channel_prefix = g.S();
      m.protocol_version = 1;
      m.spec_hash = g.I();
      m.num_envs = 4;
      m.num_clients = 1;
      m.load = g.D();
      m.requests = g.I();
      m.uptime_s = g.D();
      m.incarnation_id = g.I();
      CheckAccepted(AnnounceSchema(), m);
    }
    {
      armenv_msgs::image_request_t m;
      m.utime = g.I();
      m.client_id = g.I();
      m.request_id = g.I();
      m.env_id = g.Len();
      m.incarnation_id = g.I();
      CheckAccepted(ImageRequestSchema(), m);
    }
    {
      armenv_msgs::image_reply_t m;
      m.utime = g.I();
      m.client_id = g.I();
      m.request_id = g.I();
      m.status = 0;
      m.message = g.S();
      m.env_id = g.Len();
      m.episode_step = g.Len();
      m.sim_time = g.D();
      m.width = g.Len();
      m.height = g.Len();
      m.channels = 3;
      m.num_bytes = g.Len();
      const std::vector<int8_t> bytes = g.Is<int8_t>(m.num_bytes);
      m.pixels.assign(bytes.begin(), bytes.end());
      m.incarnation_id = g.I();
      m.spec_hash = g.I();
      CheckAccepted(ImageReplySchema(), m);
    }
  }
}

// a valid step request with 2 envs of 3 actions, and the byte offsets of its length fields
std::vector<uint8_t> StepBytes() {
  armenv_msgs::step_request_t m{};
  m.utime = 1;
  m.client_id = 2;
  m.request_id = 3;
  m.mode = 1;
  m.num_envs = 2;
  m.action_dim = 3;
  m.env_ids = {0, 1};
  m.actions = {{1, 2, 3}, {4, 5, 6}};
  return Encode(m);
}
constexpr int kStepNumEnvsOffset = 8 + 24 + 1;
constexpr int kStepActionDimOffset = kStepNumEnvsOffset + 4;

void PutInt32(std::vector<uint8_t>* bytes, int offset, uint32_t v) {
  for (int i = 0; i < 4; ++i) (*bytes)[offset + i] = static_cast<uint8_t>(v >> (24 - 8 * i));
}

TEST(NetWire, HostileLengthsAreRefusedBeforeDecode) {
  const std::vector<uint8_t> good = StepBytes();
  ASSERT_EQ(ValidateMessage(StepRequestSchema(), good.data(), good.size()), WireError::kNone);
  // 2^28 elements: LCM 1.3.1's 32-bit bounds check overflows on this one and decode segfaults
  for (uint32_t hostile : {1u << 28, 1u << 30, 0x7fffffffu}) {
    std::vector<uint8_t> b = good;
    PutInt32(&b, kStepNumEnvsOffset, hostile);
    EXPECT_NE(ValidateMessage(StepRequestSchema(), b.data(), b.size()), WireError::kNone);
  }
  // negative lengths: decode() throws std::length_error from vector::resize
  for (uint32_t negative : {0xffffffffu, 0x80000000u}) {
    std::vector<uint8_t> b = good;
    PutInt32(&b, kStepActionDimOffset, negative);
    EXPECT_EQ(ValidateMessage(StepRequestSchema(), b.data(), b.size()), WireError::kBadLength);
  }
  // [huge][0]: no bytes needed, but decode() would allocate the outer vector
  {
    std::vector<uint8_t> b = good;
    PutInt32(&b, kStepNumEnvsOffset, 0x7fffffffu);
    PutInt32(&b, kStepActionDimOffset, 0);
    EXPECT_EQ(ValidateMessage(StepRequestSchema(), b.data(), b.size()), WireError::kBadLength);
  }
}

TEST(NetWire, BadStringsAreRefused) {
  armenv_msgs::reset_request_t m{};
  m.num_envs = 0;
  m.num_seeds = 0;
  m.num_options = 1;
  m.option_names = {"abc"};
  m.option_values = {1.0};
  const std::vector<uint8_t> good = Encode(m);
  ASSERT_EQ(ValidateMessage(ResetRequestSchema(), good.data(), good.size()), WireError::kNone);
  // the string's length field sits after utime, ids, 3 counts
  const int offset = 8 + 24 + 4 + 4 + 4;
  for (uint32_t len : {0u, 0xffffffffu, 1000u}) {
    std::vector<uint8_t> b = good;
    PutInt32(&b, offset, len);
    EXPECT_EQ(ValidateMessage(ResetRequestSchema(), b.data(), b.size()), WireError::kBadString)
        << len;
  }
  // no terminating NUL
  std::vector<uint8_t> b = good;
  b[offset + 4 + 3] = 'x';
  EXPECT_EQ(ValidateMessage(ResetRequestSchema(), b.data(), b.size()), WireError::kBadString);
}

TEST(NetWire, SizeLimits) {
  std::vector<uint8_t> big(kMaxMessageBytes + 1, 0);
  EXPECT_EQ(ValidateMessage(StepRequestSchema(), big.data(), big.size()), WireError::kTooLarge);
  EXPECT_EQ(ValidateMessage(StepRequestSchema(), big.data(), 7), WireError::kTooShort);
  // the encoder refuses to build an oversized message
  armenv_msgs::observe_request_t m{};
  m.num_envs = kMaxMessageBytes / 4 + 1;
  m.env_ids.assign(m.num_envs, 0);
  EXPECT_THROW(Encode(m), std::length_error);
}

TEST(NetWire, RandomBytesNeverPassAsAStepRequest) {
  // a cheap in-suite cousin of the fuzzer: random bit flips of a valid message either validate
  // (and then decode to something) or are refused; none may crash
  const std::vector<uint8_t> good = StepBytes();
  std::mt19937 rng(7);
  int accepted = 0;
  for (int k = 0; k < 2000; ++k) {
    std::vector<uint8_t> b = good;
    b[rng() % b.size()] ^= static_cast<uint8_t>(1u << (rng() % 8));
    armenv_msgs::step_request_t m{};
    if (SafeDecode(StepRequestSchema(), b.data(), b.size(), &m) == WireError::kNone) {
      ++accepted;
      EXPECT_EQ(static_cast<int>(m.env_ids.size()), m.num_envs);
    }
  }
  EXPECT_GT(accepted, 0);
}

TEST(NetWire, DescribeDifferencesNamesTheFirstDifferingFields) {
  armenv_msgs::announce_t a{};
  a.server_name = "s";
  a.channel_prefix = "ARMENV/s/";
  a.num_envs = 4;
  a.load = 0.25;
  armenv_msgs::announce_t b = a;
  EXPECT_EQ(DescribeDifferences(AnnounceSchema(), Encode(a), Encode(b)), "");
  b.num_envs = 5;
  b.load = 0.5;
  EXPECT_EQ(DescribeDifferences(AnnounceSchema(), Encode(a), Encode(b)),
            "num_envs: 4 vs 5; load: 0.25 vs 0.5");
  // arrays: the first differing element, by index (two indices for a 2-D array), or the lengths
  armenv_msgs::joint_state_t s{};
  s.server_name = "s";
  s.num_envs = 1;
  s.num_joints = 2;
  s.joint_names = {"j1", "j2"};
  s.env_ids = {0};
  s.sim_time = {0.5};
  s.position = s.velocity = s.effort = {{-1, -1}};
  armenv_msgs::joint_state_t t = s;
  t.joint_names[1] = "elbow";
  t.position[0][1] = -2;
  EXPECT_EQ(DescribeDifferences(JointStateSchema(), Encode(s), Encode(t)),
            "joint_names[1]: 'j2' vs 'elbow'; position[0][1]: -1 vs -2");
  EXPECT_EQ(DescribeDifferences(JointStateSchema(), Encode(s), Encode(t), 1),
            "joint_names[1]: 'j2' vs 'elbow'");
  t = s;
  t.num_joints = 1;
  t.joint_names = {"j1"};
  t.position = t.velocity = t.effort = {{-1}};
  EXPECT_EQ(DescribeDifferences(JointStateSchema(), Encode(s), Encode(t), 2),
            "num_joints: 2 vs 1; joint_names: 2 values vs 1");
  std::vector<uint8_t> broken = Encode(s);
  broken.pop_back();
  EXPECT_THROW(DescribeDifferences(JointStateSchema(), broken, Encode(s)), std::invalid_argument);
}

}  // namespace
}  // namespace armenv::net
