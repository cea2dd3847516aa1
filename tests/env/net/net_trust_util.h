// What the trust tests share (net_trust_*_test.cc): exactly-once, sessions, authentication,
// reply validation and identity under hostile peers (issue 13, "Protocol and trust"), in one
// process over memq:// on the toy backend. Each test reproduces a defect of the fault campaign
// and checks that it is gone. The freshness tests (issue 29, "Trust boundaries, round two")
// replay captured signed requests and heartbeats.
#pragma once

#include <gtest/gtest.h>
#include <armenv_msgs/announce_t.hpp>
#include <armenv_msgs/observe_request_t.hpp>
#include <armenv_msgs/reset_request_t.hpp>
#include <armenv_msgs/spec_request_t.hpp>
#include <armenv_msgs/status_reply_t.hpp>
#include <armenv_msgs/step_request_t.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <climits>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <thread>

#include "env/net/auth.h"
#include "env/net/client.h"
#include "env/net/pool.h"
#include "env/net/server.h"
#include "env/net/wire.h"
#include "tests/env/net/net_test_util.h"
#include "tests/env/net/net_toy_backend.h"

namespace armenv::net::testing {

using Msg = armenv_msgs::batch_reply_t;
inline constexpr int8_t kPosition = kModePosition;
// a timeout no scheduling hiccup reaches (nothing is lost in these tests)
inline constexpr int kPatientMs = 5000;
// the flood: fresh client ids inside one retry window with --max-clients 8
inline constexpr int kFloodClients = 84;
inline constexpr int kSmallCache = 8;
inline constexpr double kHorizon = 60;

inline std::vector<uint8_t> StepRequest(int64_t client_id, int64_t request_id,
                                        std::vector<int32_t> ids,
                                        std::vector<std::vector<double>> a,
                                        int64_t incarnation = 0) {
  armenv_msgs::step_request_t m{};
  m.utime = NowMicros();
  m.client_id = client_id;
  m.request_id = request_id;
  m.mode = kPosition;
  m.num_envs = static_cast<int32_t>(ids.size());
  m.action_dim = a.empty() ? 0 : static_cast<int32_t>(a[0].size());
  m.env_ids = std::move(ids);
  m.actions = std::move(a);
  m.incarnation_id = incarnation;
  return Encode(m);
}

inline std::vector<uint8_t> ResetRequest(int64_t client_id, int64_t request_id,
                                         std::vector<int32_t> ids,
                                         std::vector<std::string> names = {},
                                         std::vector<double> values = {}) {
  armenv_msgs::reset_request_t m{};
  m.utime = NowMicros();
  m.client_id = client_id;
  m.request_id = request_id;
  m.num_envs = static_cast<int32_t>(ids.size());
  m.env_ids = std::move(ids);
  m.num_options = static_cast<int32_t>(names.size());
  m.option_names = std::move(names);
  m.option_values = std::move(values);
  return Encode(m);
}

inline std::vector<uint8_t> ObserveRequest(int64_t client_id, int64_t request_id,
                                           std::vector<int32_t> ids) {
  armenv_msgs::observe_request_t m{};
  m.utime = NowMicros();
  m.client_id = client_id;
  m.request_id = request_id;
  m.num_envs = static_cast<int32_t>(ids.size());
  m.env_ids = std::move(ids);
  return Encode(m);
}

inline void Send(Transport* t, const std::string& channel, const std::vector<uint8_t>& bytes) {
  t->Publish(channel, bytes.data(), static_cast<int>(bytes.size()));
  Pump(t);
}

}  // namespace armenv::net::testing
