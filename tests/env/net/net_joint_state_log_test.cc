// Reading the joint-state stream from an LCM log (env/net/joint_state_log.h): rows as they were
// published, exact repeats dropped, resets split episodes, and every malformed or inconsistent
// log refused with one line naming the file and the event.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <lcm/lcm-cpp.hpp>

#include <armenv_msgs/batch_reply_t.hpp>
#include <armenv_msgs/joint_state_t.hpp>
#include <armenv_msgs/reset_request_t.hpp>
#include <armenv_msgs/step_request_t.hpp>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "env/net/joint_state_log.h"
#include "env/net/wire.h"

namespace armenv::net {
namespace {

const std::vector<std::string> kJoints = {"j1", "j2"};

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "/armenv_jsl_" + std::to_string(getpid()) + "_" + name;
}

// (server, env ids, time, value offset) => a joint_state_t of two joints per env: position
// v + time, velocity v + 2 time, effort v + 3 time
armenv_msgs::joint_state_t State(const std::string& server, std::vector<int> envs, double t,
                                 double v = 0) {
  armenv_msgs::joint_state_t js;
  js.server_name = server;
  js.num_envs = static_cast<int>(envs.size());
  js.num_joints = 2;
  js.joint_names = kJoints;
  js.env_ids = envs;
  js.sim_time.assign(envs.size(), t);
  for (size_t i = 0; i < envs.size(); ++i) {
    const double w = v + 10 * envs[i];
    js.position.push_back({w + t, w - t});
    js.velocity.push_back({w + 2 * t, w - 2 * t});
    js.effort.push_back({w + 3 * t, w - 3 * t});
  }
  return js;
}

// one event to write: its channel and bytes
struct Event {
  std::string channel;
  std::vector<uint8_t> bytes;
};

Event Js(const armenv_msgs::joint_state_t& js) {
  return {"ARMENV/" + js.server_name + "/JOINT_STATE", Encode(js)};
}

void WriteLog(const std::string& path, const std::vector<Event>& events) {
  std::remove(path.c_str());
  lcm::LogFile log(path, "w");
  ASSERT_TRUE(log.good());
  int64_t n = 0;
  for (const Event& e : events) {
    lcm::LogEvent ev;
    ev.eventnum = n;
    ev.timestamp = 1000 * n++;
    ev.channel = e.channel;
    ev.datalen = static_cast<int32_t>(e.bytes.size());
    ev.data = const_cast<uint8_t*>(e.bytes.data());
    ASSERT_EQ(log.writeEvent(&ev), 0);
  }
}

// ---- the commands: requests and replies of client 7
armenv_msgs::step_request_t Step(int64_t id, std::vector<int> envs, double a,
                                 int8_t mode = armenv_msgs::step_request_t::MODE_TORQUE) {
  armenv_msgs::step_request_t r{};
  r.client_id = 7;
  r.request_id = id;
  r.mode = mode;
  r.num_envs = static_cast<int32_t>(envs.size());
  r.action_dim = 2;
  r.env_ids = envs;
  for (int e : envs) r.actions.push_back({a + e, -a - e});
  return r;
}

armenv_msgs::reset_request_t Reset(int64_t id, std::vector<int> envs) {
  armenv_msgs::reset_request_t r{};
  r.client_id = 7;
  r.request_id = id;
  r.num_envs = static_cast<int32_t>(envs.size());
  r.env_ids = envs;
  return r;
}

// (request id, kind, env ids, each env's episode step and step type, status) => its reply
armenv_msgs::batch_reply_t Reply(int64_t id, int8_t kind, std::vector<int> envs, int step,
                                 int8_t type = armenv_msgs::batch_reply_t::STEP_MID,
                                 int8_t status = armenv_msgs::batch_reply_t::STATUS_OK) {
  armenv_msgs::batch_reply_t r{};
  r.client_id = 7;
  r.request_id = id;
  r.kind = kind;
  r.status = status;
  if (status != armenv_msgs::batch_reply_t::STATUS_OK) return r;
  const size_t n = envs.size();
  r.num_envs = static_cast<int32_t>(n);
  r.obs_dim = 0;
  r.env_ids = envs;
  r.observation.assign(n, {});
  r.reward.assign(n, 0);
  r.terminated.assign(n, 0);
  r.truncated.assign(n, 0);
  r.diverged.assign(n, 0);
  r.step_type.assign(n, type);
  r.discount.assign(n, 1);
  r.episode_step.assign(n, step);
  r.action_clipped.assign(n, 0);
  r.success.assign(n, 0);
  return r;
}

template <typename M>
Event On(const std::string& kind, const M& m) {
  return {"ARMENV/arm/" + kind, Encode(m)};
}

// (path, options) => the error's text, "" when it reads
std::string ErrorOf(const std::string& path, JointStateLogOptions o = {}) {
  try {
    (void)ReadJointStateLog(path, o);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(NetJointStateLog, ReadsOneEnvsRowsDroppingExactRepeatsAndSplittingAtResets) {
  std::vector<Event> events;
  events.push_back({"ARMENV/other/STEP", {1, 2, 3}});  // another channel: skipped
  for (int k = 0; k < 5; ++k) {
    events.push_back(Js(State("s", {0, 1}, 0.001 * k)));
    if (k == 2) events.push_back(Js(State("s", {0, 1}, 0.001 * k)));  // published twice
  }
  for (int k = 0; k < 3; ++k) events.push_back(Js(State("s", {0, 1}, 0.001 * k, 5)));  // reset
  const std::string path = TempPath("good.lcmlog");
  WriteLog(path, events);
  ASSERT_TRUE(IsLcmLog(path));
  JointStateLogOptions o;
  o.env_id = 1;
  o.joints = kJoints;
  JointStateLogSummary s;
  const sim::RecordedEpisode e = ReadJointStateLog(path, o, &s);
  EXPECT_EQ(s.events, 10);
  EXPECT_EQ(s.joint_states, 9);
  EXPECT_EQ(s.repeats, 1);
  EXPECT_EQ(s.episodes, 2);
  EXPECT_EQ(s.samples, 5);
  EXPECT_EQ(s.server, "s");
  ASSERT_EQ(e.obs_size, 7);
  ASSERT_EQ(e.observations.size(), 5u * 7);
  ASSERT_EQ(e.fields[1].first, "qpos");
  // row 3: time 0.003, env 1's values (offset 10)
  const double* r = e.observations.data() + 3 * 7;
  EXPECT_EQ(r[0], 0.003);
  EXPECT_EQ(r[1], 10.003);
  EXPECT_EQ(r[2], 10 - 0.003);
  EXPECT_EQ(r[3], 10 + 0.006);
  EXPECT_EQ(r[6], 10 - 0.009);
  o.episode = 1;
  const sim::RecordedEpisode second = ReadJointStateLog(path, o, &s);
  EXPECT_EQ(s.samples, 3);
  EXPECT_EQ(second.observations[1], 15.0);
  o.episode = 2;
  EXPECT_NE(ErrorOf(path, o).find("no episode 2"), std::string::npos) << ErrorOf(path, o);
}

TEST(NetJointStateLog, BadLogsNameTheFileAndTheEvent) {
  const std::string path = TempPath("bad.lcmlog");
  auto expect = [&](const std::vector<Event>& events, const std::string& want,
                    JointStateLogOptions o = {}) {
    WriteLog(path, events);
    const std::string e = ErrorOf(path, o);
    EXPECT_NE(e.find(want), std::string::npos) << want << " | " << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;
    EXPECT_EQ(e.rfind(path, 0), 0u) << e;
  };
  expect({{"ARMENV/s/STEP", {1}}}, "no joint-state events (channels: ARMENV/s/STEP)");
  expect({Js(State("a", {0}, 0)), Js(State("b", {0}, 0.001))}, "several servers (a, b)");
  JointStateLogOptions pick;
  pick.server = "c";
  expect({Js(State("a", {0}, 0))}, "no joint states of server 'c'", pick);
  JointStateLogOptions named;
  named.joints = {"j1", "elbow"};
  expect({Js(State("s", {0}, 0)), Js(State("s", {0}, 0.001))},
         "event 0 (ARMENV/s/JOINT_STATE): joint 1 is 'j2', the spec's is 'elbow'", named);
  named.joints = {"j1"};
  expect({Js(State("s", {0}, 0))}, "2 joints, the spec has 1", named);
  auto nan = State("s", {0}, 0.001);
  nan.velocity[0][1] = NAN;
  expect({Js(State("s", {0}, 0)), Js(nan)}, "event 1 (ARMENV/s/JOINT_STATE): velocity[1] is not");
  expect({Js(State("s", {0}, 0.002)), Js(State("s", {0}, 0.002, 1))},
         "sim_time 0.002000 s repeats with other joint values");
  expect({Js(State("s", {0}, 0.002)), Js(State("s", {0}, 0.001))},
         "sim_time goes back from 0.002000 to 0.001000 s");
  expect({Js(State("s", {0}, 0))}, "episode 0 has one sample");
  // a joint_state_t cut short, and a message of another type on the channel
  Event cut = Js(State("s", {0}, 0));
  cut.bytes.resize(cut.bytes.size() - 9);
  expect({cut}, "event 0 (ARMENV/s/JOINT_STATE): not a valid joint_state_t");
  expect({{"ARMENV/s/JOINT_STATE", std::vector<uint8_t>(40, 7)}}, "not a valid joint_state_t");
  // bytes after the last event that are no event
  WriteLog(path, {Js(State("s", {0}, 0)), Js(State("s", {0}, 0.001))});
  {
    std::ofstream tail(path, std::ios::app | std::ios::binary);
    tail << "garbage that is not an event";
  }
  EXPECT_NE(ErrorOf(path).find("unreadable bytes after event 2 (at byte"), std::string::npos)
      << ErrorOf(path);
  // an event whose data run past the end
  WriteLog(path, {Js(State("s", {0}, 0)), Js(State("s", {0}, 0.001))});
  truncate(path.c_str(), 300);
  EXPECT_NE(ErrorOf(path).find("event 1 at byte"), std::string::npos) << ErrorOf(path);
  EXPECT_NE(ErrorOf(path).find("cut short"), std::string::npos) << ErrorOf(path);
  // not a log at all: a text file, an empty file, a FIFO, a directory, a missing file
  std::ofstream(path) << "time,q\n0,1\n";
  EXPECT_NE(ErrorOf(path).find("not an LCM log"), std::string::npos) << ErrorOf(path);
  std::ofstream(path).close();
  EXPECT_NE(ErrorOf(path).find("not an LCM log"), std::string::npos) << ErrorOf(path);
  const std::string fifo = TempPath("fifo");
  std::remove(fifo.c_str());
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_NE(ErrorOf(fifo).find("FIFO"), std::string::npos) << ErrorOf(fifo);
  EXPECT_FALSE(IsLcmLog(fifo));
  std::remove(fifo.c_str());
  EXPECT_NE(ErrorOf(::testing::TempDir()).find("directory"), std::string::npos);
  EXPECT_NE(ErrorOf(TempPath("missing")).find("cannot open"), std::string::npos);
  std::remove(path.c_str());
}

}  // namespace
}  // namespace armenv::net

namespace armenv::net {
namespace {

constexpr int8_t kStep = armenv_msgs::batch_reply_t::KIND_STEP;
constexpr int8_t kReset = armenv_msgs::batch_reply_t::KIND_RESET;

TEST(NetJointStateLog, MatchesTheStepRequestsToTheRows) {
  // a state streamed before the reset, the reset, then steps of 0.001 s: each step's request,
  // its reply (one failed and retried, one answered twice), and the state after it; env 1's
  // steps in the same requests; a request whose reply is missing for env 0 at step 3 in the
  // second episode (autoreset by a STEP_FIRST reply)
  std::vector<Event> ev = {Js(State("arm", {0, 1}, 0)), On("RESET", Reset(1, {0, 1})),
                           On("REPLY", Reply(1, kReset, {0, 1}, 0)), Js(State("arm", {0, 1}, 0))};
  int64_t id = 2;
  for (int s = 1; s <= 5; ++s) {
    if (s == 2) {  // refused first (nothing acted), then retried under a new id
      ev.push_back(On("STEP", Step(id, {0, 1}, 99)));
      ev.push_back(On("REPLY", Reply(id, kStep, {}, 0, 0,
                                     armenv_msgs::batch_reply_t::STATUS_INVALID_ARGUMENT)));
      ++id;
    }
    ev.push_back(On("STEP", Step(id, {0, 1}, s)));
    ev.push_back(On("REPLY", Reply(id, kStep, {0, 1}, s)));
    if (s == 4) ev.push_back(On("REPLY", Reply(id, kStep, {0, 1}, s)));  // a retry's re-send
    ++id;
    ev.push_back(Js(State("arm", {0, 1}, 0.001 * s)));
  }
  // the autoreset: its action ignored, a new episode of the env's
  ev.push_back(On("STEP", Step(id, {0}, 50)));
  ev.push_back(On("REPLY", Reply(id++, kStep, {0}, 0, armenv_msgs::batch_reply_t::STEP_FIRST)));
  ev.push_back(Js(State("arm", {0}, 0, 1)));
  for (int s = 1; s <= 3; ++s) {
    ev.push_back(On("STEP", Step(id, {0}, 60 + s)));
    if (s != 2) ev.push_back(On("REPLY", Reply(id, kStep, {0}, s)));
    ++id;
    ev.push_back(Js(State("arm", {0}, 0.001 * s, 1)));
  }
  const std::string path = TempPath("commands.lcmlog");
  WriteLog(path, ev);
  JointStateLogSummary summary;
  sim::RecordedEpisode e = ReadJointStateLog(path, {}, &summary);
  EXPECT_EQ(summary.samples, 6);
  EXPECT_EQ(summary.command_note, "") << summary.command_note;
  EXPECT_EQ(summary.commands, 5);
  EXPECT_EQ(e.action_mode, "torque");
  ASSERT_EQ(e.nu, 2);
  ASSERT_EQ(e.actions.size(), 10u);
  for (int s = 1; s <= 5; ++s) {  // the action taking row s-1 to row s: step s's
    EXPECT_EQ(e.actions[2 * (s - 1)], s) << s;
    EXPECT_EQ(e.actions[2 * (s - 1) + 1], -s) << s;
  }
  // env 1: its own actions of the same requests
  JointStateLogOptions o1;
  o1.env_id = 1;
  e = ReadJointStateLog(path, o1, &summary);
  ASSERT_EQ(e.actions.size(), 10u);
  EXPECT_EQ(e.actions[0], 2);
  // env 0's second episode: step 2's reply is missing, so no commands, and the note says where
  JointStateLogOptions o2;
  o2.episode = 1;
  e = ReadJointStateLog(path, o2, &summary);
  EXPECT_TRUE(e.actions.empty());
  EXPECT_NE(summary.command_note.find("no command answered for episode step 2"), std::string::npos)
      << summary.command_note;
  // a joint-state log alone: rows, no commands, a note
  WriteLog(path, {Js(State("arm", {0}, 0)), Js(State("arm", {0}, 0.001))});
  e = ReadJointStateLog(path, {}, &summary);
  EXPECT_TRUE(e.actions.empty());
  EXPECT_NE(summary.command_note.find("no step requests"), std::string::npos);
  // a malformed step request or reply is refused, naming the event
  Event bad = On("STEP", Step(9, {0}, 1));
  bad.bytes.resize(bad.bytes.size() - 3);
  WriteLog(path, {Js(State("arm", {0}, 0)), bad, Js(State("arm", {0}, 0.001))});
  EXPECT_NE(ErrorOf(path).find("event 1 (ARMENV/arm/STEP): not a valid step_request_t"),
            std::string::npos)
      << ErrorOf(path);
  bad = On("REPLY", Reply(9, kStep, {0}, 1));
  bad.bytes[bad.bytes.size() / 2] ^= 0x7f;
  bad.bytes.resize(bad.bytes.size() - 1);
  WriteLog(path, {Js(State("arm", {0}, 0)), bad, Js(State("arm", {0}, 0.001))});
  EXPECT_NE(ErrorOf(path).find("event 1 (ARMENV/arm/REPLY): not a valid batch_reply_t"),
            std::string::npos)
      << ErrorOf(path);
  // a non-finite action of the env
  WriteLog(path, {Js(State("arm", {0}, 0)), On("STEP", Step(9, {0}, std::nan(""))),
                  Js(State("arm", {0}, 0.001))});
  EXPECT_NE(ErrorOf(path).find("an action of env 0 is not finite"), std::string::npos)
      << ErrorOf(path);
}

}  // namespace
}  // namespace armenv::net
