// The LCM server and C++ client in one process over memq:// (server and client share one
// lcm_t; the client's wait pumps the server's handlers). The backend is the toy of
// net_toy_backend.h, whose state shows every lost or doubled step.
#include <gtest/gtest.h>
#include <armenv_msgs/announce_t.hpp>
#include <armenv_msgs/joint_state_t.hpp>
#include <armenv_msgs/observe_request_t.hpp>
#include <armenv_msgs/reset_request_t.hpp>
#include <armenv_msgs/spec_reply_v5_t.hpp>
#include <armenv_msgs/spec_request_t.hpp>
#include <armenv_msgs/step_request_t.hpp>

#include <cmath>
#include <functional>
#include <memory>
#include <random>

#include "env/net/client.h"
#include "env/net/server.h"
#include "env/net/wire.h"
#include "tests/env/net/net_test_util.h"
#include "tests/env/net/net_toy_backend.h"

namespace armenv::net {
namespace {

using armenv::net::testing::Capture;
using armenv::net::testing::Pump;
using armenv::net::testing::ToyBackend;
using Msg = armenv_msgs::batch_reply_t;
constexpr int8_t kPosition = kModePosition;
constexpr int8_t kTorque = kModeTorque;

// the toy's arithmetic is exact up to rounding of a few operations
constexpr double kStateTolerance = 1e-12;
// a timeout no scheduling hiccup reaches: in these tests nothing is lost, and a spurious retry
// would leave a duplicate request queued for the next test step
constexpr int kPatientMs = 5000;
// messages in the flood test
constexpr int kFloodMessages = 5000;
// steps in the lossy-transport test
constexpr int kLossySteps = 300;

struct Rig {
  explicit Rig(int envs = 3, int joints = 4, int max_steps = 0, int extra_obs = 0)
      : backend(envs, joints, max_steps, extra_obs),
        server(&backend, &lcm, ServerOptions{"test_server"}),
        client(&lcm, ClientOptions{"test_server", kPatientMs, 3}) {}
  LcmTransport lcm{"memq://"};
  ToyBackend backend;
  Server server;
  Client client;
};

std::vector<uint8_t> StepRequest(int64_t client_id, int64_t request_id, std::vector<int32_t> ids,
                                 std::vector<std::vector<double>> a, int8_t mode = kPosition) {
  armenv_msgs::step_request_t m{};
  m.utime = NowMicros();
  m.client_id = client_id;
  m.request_id = request_id;
  m.mode = mode;
  m.num_envs = static_cast<int32_t>(ids.size());
  m.action_dim = a.empty() ? 0 : static_cast<int32_t>(a[0].size());
  m.env_ids = std::move(ids);
  m.actions = std::move(a);
  return Encode(m);
}

TEST(NetServer, SpecCarriesTheBackendsLayout) {
  Rig rig(3, 4);
  const ServedSpec& spec = rig.client.Spec();
  EXPECT_EQ(spec.protocol_version, kProtocolVersion);
  EXPECT_EQ(spec.server_name, "test_server");
  // a backend without goals: no goal fields, the task's own reward
  EXPECT_EQ(spec.goal_achieved_field, "");
  EXPECT_EQ(spec.goal_desired_field, "");
  EXPECT_EQ(spec.goal_reward, "task");
  EXPECT_EQ(spec.goal_threshold, 0.0);
  EXPECT_FALSE(spec.goal_terminates);
  EXPECT_EQ(spec.num_envs, 3);
  EXPECT_EQ(spec.joint_names.size(), 4u);
  EXPECT_EQ(spec.joint_names, rig.backend.spec().joint_names);
  EXPECT_EQ(spec.obs_dim, 5);
  ASSERT_EQ(spec.modes.size(), 2u);
  EXPECT_EQ(spec.modes[1].name, "torque");
  // every mode has its own length and bounds
  EXPECT_EQ(spec.modes[0].size(), 4);
  EXPECT_EQ(spec.modes[1].size(), 4);
  EXPECT_EQ(spec.modes[1].high[0], 100);
  // the document is the backend's spec, entry for entry
  EXPECT_EQ(spec.document, EncodeSpecDocument(rig.backend.spec()));
  EXPECT_EQ(spec.max_envs_per_request, 3);
  EXPECT_EQ(spec.spec_hash, rig.server.spec_hash());
  EXPECT_NE(spec.spec_hash, 0);
  // the hash covers content, not the server's name
  LcmTransport other{"memq://"};
  ToyBackend same(3, 4);
  Server renamed(&same, &other, ServerOptions{"another_name"});
  EXPECT_EQ(renamed.spec_hash(), rig.server.spec_hash());
  ToyBackend different(3, 5);
  Server changed(&different, &other, ServerOptions{"third"});
  EXPECT_NE(changed.spec_hash(), rig.server.spec_hash());
}

TEST(NetServer, ResetStepObserveMatchTheBackend) {
  Rig rig;
  Msg r = rig.client.Reset({0, 2}, {3, 5}, {{"q0", 0.25}});
  ASSERT_EQ(r.num_envs, 2);
  EXPECT_EQ(r.env_ids, (std::vector<int32_t>{0, 2}));
  EXPECT_EQ(r.step_type[0], kStepFirst);
  EXPECT_NEAR(r.observation[0][0], 0.25 + 0.3, kStateTolerance);
  EXPECT_NEAR(r.observation[1][0], 0.25 + 0.5, kStateTolerance);

  Msg s = rig.client.Step({2, 0}, kPosition, {{1, 1, 1, 1}, {-1, -1, -1, -1}});
  ASSERT_EQ(s.num_envs, 2);
  EXPECT_EQ(s.env_ids[0], 2);
  for (int j = 0; j < 4; ++j) {
    EXPECT_NEAR(s.observation[0][j], rig.backend.q(2)[j], kStateTolerance);
    EXPECT_NEAR(s.observation[1][j], rig.backend.q(0)[j], kStateTolerance);
  }
  EXPECT_NEAR(s.observation[0][0], 0.75 + ToyBackend::kGain * (1 - 0.75), kStateTolerance);
  EXPECT_EQ(s.episode_step[0], 1);
  EXPECT_EQ(s.step_type[0], kStepMid);

  // observe steps nothing
  Msg o = rig.client.Observe({0, 1, 2});
  EXPECT_EQ(o.num_envs, 3);
  EXPECT_EQ(rig.backend.steps(0), 1);
  EXPECT_EQ(o.observation[2], s.observation[0]);
  const auto st = rig.client.Status();
  EXPECT_EQ(st.env_steps, 2);
  EXPECT_EQ(st.env_resets, 2);
  EXPECT_EQ(st.errors, 0);
  EXPECT_EQ(st.dropped, 0);
}

// every bad request gets its status, changes nothing, and the next good request succeeds (the
// server answers the wire-level cases itself: no env, too many envs, action length, seeds,
// options; the env ids, mode, finiteness and step-before-reset come from the backend's
// StatusError, here the toy's, and reach the client as they are)
TEST(NetServer, BadRequestsGetErrorsAndChangeNothing) {
  Rig rig(3, 2);
  rig.client.Reset({0, 1});
  struct Case {
    const char* what;
    std::function<void(Client&)> call;
    int8_t status;
  };
  const double nan = std::nan("");
  const std::vector<Case> cases = {
      {"wrong action length",
       [](Client& c) {
         c.Step({0}, kPosition, {{1, 2, 3}});
       },
       kStatusInvalidArgument},
      {"NaN action",
       [&](Client& c) {
         c.Step({0, 1}, kPosition, {{1, 1}, {nan, 1}});
       },
       kStatusInvalidArgument},
      {"inf action",
       [](Client& c) {
         c.Step({0}, kTorque, {{INFINITY, 1}});
       },
       kStatusInvalidArgument},
      {"unknown env id",
       [](Client& c) {
         c.Step({0, 7}, kPosition, {{1, 1}, {1, 1}});
       },
       kStatusNotFound},
      {"negative env id", [](Client& c) { c.Observe({-1}); }, kStatusNotFound},
      {"repeated env id",
       [](Client& c) {
         c.Step({0, 0}, kPosition, {{1, 1}, {1, 1}});
       },
       kStatusInvalidArgument},
      {"unknown mode",
       [](Client& c) {
         c.Step({0}, 9, {{1, 1}});
       },
       kStatusInvalidArgument},
      {"step before reset",
       [](Client& c) {
         c.Step({0, 2}, kPosition, {{1, 1}, {1, 1}});
       },
       kStatusFailedPrecondition},
      {"no env", [](Client& c) { c.Observe({}); }, kStatusInvalidArgument},
      {"too many envs",
       [](Client& c) {
         c.Observe({0, 1, 2, 3});
       },
       kStatusResourceExhausted},
      {"seed count",
       [](Client& c) {
         c.Reset({0, 1}, {1});
       },
       kStatusInvalidArgument},
      {"unknown option",
       [](Client& c) {
         c.Reset({0}, {}, {{"qq", 1}});
       },
       kStatusInvalidArgument},
      {"NaN option",
       [&](Client& c) {
         c.Reset({0}, {}, {{"q0", nan}});
       },
       kStatusInvalidArgument},
  };
  int64_t errors = 0;
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    const std::vector<double> q0 = rig.backend.q(0);
    const int64_t steps = rig.backend.steps(0) + rig.backend.steps(1) + rig.backend.steps(2);
    try {
      c.call(rig.client);
      ADD_FAILURE() << "no error";
    } catch (const RequestError& e) {
      EXPECT_EQ(e.status(), c.status) << e.what();
      EXPECT_GT(std::string(e.what()).size(), StatusName(c.status).size() + 5) << e.what();
    }
    ++errors;
    EXPECT_EQ(rig.backend.q(0), q0);
    EXPECT_EQ(rig.backend.steps(0) + rig.backend.steps(1) + rig.backend.steps(2), steps);
    // the server is alive and the next valid request works
    Msg ok = rig.client.Step({0}, kPosition, {{0.5, 0.5}});
    EXPECT_EQ(ok.status, kStatusOk);
  }
  EXPECT_EQ(rig.server.counters().errors, errors);
  EXPECT_EQ(rig.server.counters().dropped, 0);
}

TEST(NetServer, MalformedBytesAreDroppedAndCounted) {
  Rig rig(2, 2);
  rig.client.Reset({0, 1});
  const std::string step = rig.server.channels().step;
  const std::vector<uint8_t> good = StepRequest(77, 1, {0}, {{1, 1}});
  std::vector<std::vector<uint8_t>> bad;
  // a wrong fingerprint: another type's bytes on the step channel
  armenv_msgs::observe_request_t obs{};
  obs.num_envs = 1;
  obs.env_ids = {0};
  bad.push_back(Encode(obs));
  // every truncation of a good request
  for (size_t n = 0; n < good.size(); ++n) bad.emplace_back(good.begin(), good.begin() + n);
  // hostile lengths: 2^28 envs, negative action_dim, [huge][0]
  for (uint32_t v : {1u << 28, 0xffffffffu, 0x7fffffffu}) {
    std::vector<uint8_t> b = good;
    const int offset = v == 0xffffffffu ? 8 + 24 + 1 + 4 : 8 + 24 + 1;
    for (int i = 0; i < 4; ++i) b[offset + i] = static_cast<uint8_t>(v >> (24 - 8 * i));
    bad.push_back(b);
  }
  // trailing garbage and an empty message
  bad.push_back(good);
  bad.back().push_back(1);
  bad.push_back({});
  for (const auto& b : bad) rig.lcm.Publish(step, b.data(), static_cast<int>(b.size()));
  Pump(&rig.lcm);
  EXPECT_EQ(rig.server.counters().dropped, static_cast<int64_t>(bad.size()));
  EXPECT_EQ(rig.backend.steps(0), 0);
  // still serving
  EXPECT_EQ(rig.client.Step({0}, kPosition, {{1, 1}}).status, kStatusOk);
  EXPECT_EQ(rig.backend.steps(0), 1);
}

TEST(NetServer, FloodOfGarbageIsCountedAndServingContinues) {
  Rig rig(2, 2);
  std::mt19937 rng(3);
  const std::string channels[] = {rig.server.channels().step, rig.server.channels().reset,
                                  rig.server.channels().observe, rig.server.channels().spec_request,
                                  rig.server.channels().status_request};
  for (int k = 0; k < kFloodMessages; ++k) {
    std::vector<uint8_t> b(rng() % 200);
    for (auto& x : b) x = static_cast<uint8_t>(rng());
    const std::string& ch = channels[k % 5];
    rig.lcm.Publish(ch, b.data(), static_cast<int>(b.size()));
  }
  Pump(&rig.lcm);
  EXPECT_EQ(rig.server.counters().dropped, kFloodMessages);
  EXPECT_EQ(rig.server.counters().requests, 0);
  EXPECT_EQ(rig.client.Reset({0}).status, kStatusOk);
  EXPECT_EQ(rig.client.Status().dropped, kFloodMessages);
}

TEST(NetServer, RepeatsAreAnsweredFromTheCacheAndStaleIdsRejected) {
  Rig rig(2, 2);
  rig.client.Reset({0, 1});
  Capture replies(&rig.lcm, rig.server.channels().reply);
  const std::string step = rig.server.channels().step;
  const std::vector<uint8_t> req = StepRequest(42, 10, {1}, {{2, 2}});
  for (int k = 0; k < 3; ++k) rig.lcm.Publish(step, req.data(), static_cast<int>(req.size()));
  Pump(&rig.lcm);
  ASSERT_EQ(replies.messages.size(), 3u);
  EXPECT_EQ(replies.messages[0], replies.messages[1]);
  EXPECT_EQ(replies.messages[0], replies.messages[2]);
  EXPECT_EQ(rig.backend.steps(1), 1);
  EXPECT_EQ(rig.server.counters().duplicates, 2);
  // a retry with a refreshed utime is still the same request
  std::vector<uint8_t> retimed = req;
  retimed[15] ^= 0xff;
  rig.lcm.Publish(step, retimed.data(), static_cast<int>(retimed.size()));
  Pump(&rig.lcm);
  EXPECT_EQ(rig.backend.steps(1), 1);
  EXPECT_EQ(replies.messages.back(), replies.messages[0]);

  // the same id with other content is refused, state unchanged
  const std::vector<uint8_t> other = StepRequest(42, 10, {1}, {{-2, -2}});
  rig.lcm.Publish(step, other.data(), static_cast<int>(other.size()));
  Pump(&rig.lcm);
  EXPECT_EQ(replies.LastBatch().status, kStatusAborted);
  EXPECT_EQ(rig.backend.steps(1), 1);

  // a newer id acts; then the older one is stale
  const std::vector<uint8_t> next = StepRequest(42, 11, {1}, {{2, 2}});
  rig.lcm.Publish(step, next.data(), static_cast<int>(next.size()));
  Pump(&rig.lcm);
  EXPECT_EQ(replies.LastBatch().status, kStatusOk);
  EXPECT_EQ(rig.backend.steps(1), 2);
  rig.lcm.Publish(step, req.data(), static_cast<int>(req.size()));
  Pump(&rig.lcm);
  Msg stale = replies.LastBatch();
  EXPECT_EQ(stale.status, kStatusAborted);
  EXPECT_NE(stale.message.find("stale"), std::string::npos) << stale.message;
  EXPECT_EQ(rig.backend.steps(1), 2);
  EXPECT_EQ(rig.server.counters().stale, 2);  // the reused id and the stale one
  // the stale error did not replace the cached reply of request 11
  rig.lcm.Publish(step, next.data(), static_cast<int>(next.size()));
  Pump(&rig.lcm);
  EXPECT_EQ(replies.LastBatch().status, kStatusOk);
  EXPECT_EQ(rig.backend.steps(1), 2);
}

// lost and duplicated requests and replies: retries lose no step and double none
TEST(NetServer, LossyTransportLosesNoStepAndDoublesNone) {
  LcmTransport lcm{"memq://"};
  FaultyTransport server_side(&lcm, 0.3, 0.3, 1, "ARMENV/");
  FaultyTransport client_side(&lcm, 0.3, 0.3, 2, "ARMENV/");
  ToyBackend backend(2, 3);
  ToyBackend reference(2, 3);
  Server server(&backend, &server_side, ServerOptions{"lossy"});
  Client client(&client_side, ClientOptions{"lossy", 5, 200});
  client.Reset({0, 1}, {4, 9});
  FlatBatchReply ref_reply;
  ref_reply.obs_dim = reference.spec().obs_dim;
  ref_reply.observation.assign(2 * ref_reply.obs_dim, 0.0);
  ref_reply.reward.assign(2, 0);
  ref_reply.episode_step.assign(2, 0);
  ref_reply.truncated.assign(2, 0);
  ref_reply.step_type.assign(2, 0);
  std::vector<int64_t> seeds = {4, 9};
  reference.Reset({0, 1}, &seeds, {}, &ref_reply);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int k = 0; k < kLossySteps; ++k) {
    const int8_t mode = k % 2 ? kPosition : kTorque;
    std::vector<std::vector<double>> a = {{u(rng), u(rng), u(rng)}, {u(rng), u(rng), u(rng)}};
    Msg r = client.Step({0, 1}, mode, a);
    std::vector<double> flat = a[0];
    flat.insert(flat.end(), a[1].begin(), a[1].end());
    reference.Step({0, 1}, mode, {flat.data(), flat.size()}, &ref_reply);
    ASSERT_EQ(r.episode_step[0], k + 1);
    for (int e = 0; e < 2; ++e) {
      for (int j = 0; j < 3; ++j) ASSERT_NEAR(r.observation[e][j], ref_reply.row(e)[j], 0);
    }
  }
  EXPECT_EQ(backend.steps(0), kLossySteps);
  EXPECT_EQ(backend.steps(1), kLossySteps);
  EXPECT_EQ(backend.resets(0), 1);
  // the faults really happened, on both sides
  EXPECT_GT(server_side.dropped(), 10);
  EXPECT_GT(server_side.duplicated(), 10);
  EXPECT_GT(client_side.dropped(), 10);
  EXPECT_GT(client_side.duplicated(), 10);
  EXPECT_GT(client.stats().retries, 10);
  EXPECT_GT(server.counters().duplicates, 10);
}

TEST(NetServer, BatchHelpersSplitLargeBatches) {
  // 500 padding values per observation: about 4 KB per env, so 14 envs per request
  Rig rig(50, 3, 0, 500);
  const int per_request = rig.client.Spec().max_envs_per_request;
  ASSERT_LT(per_request, 50);
  ASSERT_GE(per_request, 1);
  std::vector<int32_t> ids;
  std::vector<std::vector<double>> actions;
  for (int i = 49; i >= 0; --i) {
    ids.push_back(i);
    actions.push_back({0.01 * i, 0, 0});
  }
  const int64_t sends = rig.client.stats().sends;
  Msg r = rig.client.ResetBatch(ids);
  EXPECT_EQ(r.num_envs, 50);
  Msg s = rig.client.StepBatch(ids, kPosition, actions);
  EXPECT_EQ(rig.client.stats().sends - sends, 2 * ((50 + per_request - 1) / per_request));
  ASSERT_EQ(s.num_envs, 50);
  ASSERT_EQ(s.observation.size(), 50u);
  for (int k = 0; k < 50; ++k) {
    EXPECT_EQ(s.env_ids[k], ids[k]);
    EXPECT_NEAR(s.observation[k][0], ToyBackend::kGain * 0.01 * ids[k], kStateTolerance);
    EXPECT_EQ(rig.backend.steps(ids[k]), 1);
  }
  Msg o = rig.client.ObserveBatch(ids);
  EXPECT_EQ(o.observation, s.observation);
  // a single request over the limit is refused, not fragmented
  EXPECT_THROW(rig.client.Observe(ids), RequestError);
}

TEST(NetServer, JointStateStreamAndHeartbeat) {
  LcmTransport lcm{"memq://"};
  ToyBackend backend(2, 3);
  ServerOptions options{"streamer"};
  options.publish_rate = 50;
  options.announce_period = 1.0;
  Server server(&backend, &lcm, options);
  Capture states(&lcm, server.channels().joint_state);
  Capture announces(&lcm, kAnnounceChannel);
  // 1 s of ticks every 5 ms: 50 joint states, 1 heartbeat at the start and 1 at t = 1 s
  for (int k = 0; k <= 200; ++k) server.Tick(100.0 + k * 0.005);
  Pump(&lcm);
  EXPECT_NEAR(static_cast<double>(states.messages.size()), 51, 1);
  EXPECT_EQ(announces.messages.size(), 2u);
  armenv_msgs::joint_state_t js;
  ASSERT_EQ(
      SafeDecode(JointStateSchema(), states.messages[0].data(), states.messages[0].size(), &js),
      WireError::kNone);
  EXPECT_EQ(js.server_name, "streamer");
  EXPECT_EQ(js.num_envs, 2);
  EXPECT_EQ(js.joint_names, backend.spec().joint_names);
  armenv_msgs::announce_t a;
  ASSERT_EQ(
      SafeDecode(AnnounceSchema(), announces.messages[1].data(), announces.messages[1].size(), &a),
      WireError::kNone);
  EXPECT_EQ(a.server_name, "streamer");
  EXPECT_EQ(a.channel_prefix, "ARMENV/streamer/");
  EXPECT_EQ(a.spec_hash, server.spec_hash());
  EXPECT_EQ(a.protocol_version, kProtocolVersion);
  EXPECT_NEAR(a.uptime_s, 1.0, 1e-9);
}

TEST(NetServer, TwoServersOnOneBusStayApart) {
  LcmTransport lcm{"memq://"};
  ToyBackend a(1, 2), b(1, 2);
  Server sa(&a, &lcm, ServerOptions{"alpha"});
  Server sb(&b, &lcm, ServerOptions{"beta"});
  Client ca(&lcm, ClientOptions{"alpha", kPatientMs, 3});
  Client cb(&lcm, ClientOptions{"beta", kPatientMs, 3});
  ca.Reset({0});
  cb.Reset({0});
  ca.Step({0}, kPosition, {{1, 1}});
  EXPECT_EQ(a.steps(0), 1);
  EXPECT_EQ(b.steps(0), 0);
}

// a client of another protocol gets FAILED_PRECONDITION naming both versions: a protocol-5
// client in its own reply layout (spec_reply_v5_t, which it decodes as its spec_reply_t), any
// other in this one's; nothing else is answered
TEST(NetServer, OtherProtocolVersionsGetTheVersionError) {
  Rig rig;
  const std::string channel = rig.server.channels().spec_request;
  Capture replies(&rig.lcm, rig.server.channels().spec_reply);
  for (int32_t version : {5, 7, 1}) {
    SCOPED_TRACE(version);
    armenv_msgs::spec_request_t r{};
    r.utime = NowMicros();
    r.client_id = 900 + version;
    r.request_id = 1;
    r.protocol_version = version;
    const std::vector<uint8_t> bytes = Encode(r);
    replies.messages.clear();
    rig.lcm.Publish(channel, bytes.data(), static_cast<int>(bytes.size()));
    Pump(&rig.lcm);
    ASSERT_EQ(replies.messages.size(), 1u);
    const std::vector<uint8_t>& b = replies.messages[0];
    const std::string want = "client speaks protocol version " + std::to_string(version) +
                             ", this server " + std::to_string(kProtocolVersion);
    if (version == 5) {
      armenv_msgs::spec_reply_v5_t v5;
      ASSERT_EQ(SafeDecode(SpecReplyV5Schema(), b.data(), b.size(), &v5), WireError::kNone);
      EXPECT_EQ(v5.status, kStatusFailedPrecondition);
      EXPECT_EQ(v5.message, want);
      EXPECT_EQ(v5.client_id, r.client_id);
      // what protocol 5's spec_reply_t.lcm was: the same fingerprint
      EXPECT_EQ(armenv_msgs::spec_reply_v5_t::getHash(), static_cast<int64_t>(0xd566ad1752069a82));
    } else {
      armenv_msgs::spec_reply_t v6;
      ASSERT_EQ(SafeDecode(SpecReplySchema(), b.data(), b.size(), &v6), WireError::kNone);
      EXPECT_EQ(v6.status, kStatusFailedPrecondition);
      EXPECT_EQ(v6.message, want);
      EXPECT_EQ(v6.spec, "");
    }
  }
  EXPECT_EQ(rig.backend.resets(0), 0);
  // this build's client is served
  EXPECT_EQ(rig.client.Spec().protocol_version, 6);
}

TEST(NetServer, ClientTimesOutWithoutServer) {
  LcmTransport lcm{"memq://"};
  Client client(&lcm, ClientOptions{"nobody", 2, 3});
  EXPECT_THROW(client.Spec(), TimeoutError);
  EXPECT_EQ(client.stats().sends, 3);
}

TEST(NetServer, ReplyCacheIsBounded) {
  LcmTransport lcm{"memq://"};
  ToyBackend backend(1, 2);
  ServerOptions options{"small"};
  options.max_clients = 4;
  options.retry_horizon_s = 0;  // every idle session may go (net_trust_test covers the horizon)
  Server server(&backend, &lcm, options);
  for (int k = 0; k < 10; ++k) {
    Client c(&lcm, ClientOptions{"small", kPatientMs, 3});
    c.Observe({0});
  }
  EXPECT_EQ(server.num_clients(), 4);
}

TEST(NetServer, RejectsBadNames) {
  LcmTransport lcm{"memq://"};
  ToyBackend backend(1, 2);
  EXPECT_THROW(Server(&backend, &lcm, ServerOptions{"has space"}), std::invalid_argument);
  EXPECT_THROW(Server(&backend, &lcm, ServerOptions{std::string(40, 'a')}), std::invalid_argument);
  EXPECT_THROW(Client(&lcm, ClientOptions{"a/b"}), std::invalid_argument);
  Server unnamed(&backend, &lcm, ServerOptions{});
  EXPECT_TRUE(ValidServerName(unnamed.name())) << unnamed.name();
}

}  // namespace
}  // namespace armenv::net
