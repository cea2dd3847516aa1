#include "env/net/joint_state_log.h"

#include <lcm/lcm-cpp.hpp>

#include <armenv_msgs/batch_reply_t.hpp>
#include <armenv_msgs/joint_state_t.hpp>
#include <armenv_msgs/reset_request_t.hpp>
#include <armenv_msgs/step_request_t.hpp>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <stdexcept>

#include "base/io/input_file.h"
#include "base/vocab/action_mode.h"
#include "env/net/protocol.h"
#include "env/net/wire.h"

namespace armenv::net {
namespace {

// LCM's log-event sync word
constexpr unsigned char kLogMagic[4] = {0xED, 0xA1, 0xDA, 0x01};
// a sim_time at or below this after a later one is a reset (the env's time restarts at 0), s
constexpr double kResetTime = 1e-9;
// the channel suffix of the joint-state stream (protocol.cc's Channels)
const std::string kSuffix = "/JOINT_STATE";
// the longest channel name a log event may carry (LCM's own limit is 63 characters)
constexpr uint32_t kMaxChannelBytes = 256;

bool EndsWith(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

// (channel "ARMENV/<server>/<KIND>", kind) => true and the server's name when it is that kind
bool ServerChannel(const std::string& channel, const std::string& kind, std::string* server) {
  const std::string head = "ARMENV/", tail = "/" + kind;
  if (channel.size() <= head.size() + tail.size() || channel.compare(0, head.size(), head) != 0 ||
      !EndsWith(channel, tail)) {
    return false;
  }
  *server = channel.substr(head.size(), channel.size() - head.size() - tail.size());
  return true;
}

// a step request as the env sees it: one env's action
struct StepCommand {
  int8_t mode = 0;
  std::vector<double> action;
};

// the request a reply answers: a reset (no command) or one env's step
struct Pending {
  bool reset = false;
  int64_t event = 0;  // the request's event number in the log
  StepCommand command;
};

// one env's episode as the commands tell it: where it began (the event of the reset or of the
// autoresetting step) and the action of each of its steps, by episode_step
struct CommandEpisode {
  int64_t start_event = 0;
  std::map<int, StepCommand> steps;
};

// a STEP, RESET or REPLY event as logged, decoded once the server read is known
struct CommandEvent {
  std::string kind, server, where;
  int64_t event = 0;
  std::vector<uint8_t> bytes;
};

// one sample of one env
struct Row {
  double time;
  std::vector<double> q, qd, tau;
  bool operator==(const Row& o) const {
    return time == o.time && q == o.q && qd == o.qd && tau == o.tau;
  }
};

// (path) => "" when the file is a whole number of well-framed log events (LCM's format: the sync
// word, event number and timestamp (int64 each), channel length and data length (int32 each),
// the channel, the data; all big endian), else where it is not. LCM's reader, given bytes that
// are not an event, prints to stderr and resynchronises on the next sync word; checked first,
// nothing malformed reaches it.
std::string CheckFraming(const std::string& path, int* events) {
  std::ifstream in(path, std::ios::binary);
  in.seekg(0, std::ios::end);
  const long long size = in.tellg();
  in.seekg(0);
  long long at = 0;
  *events = 0;
  while (at < size) {
    unsigned char h[28];
    if (size - at < 28 || !in.read(reinterpret_cast<char*>(h), 28) ||
        !std::equal(h, h + 4, kLogMagic)) {
      return "unreadable bytes after event " + std::to_string(*events) + " (at byte " +
             std::to_string(at) + ")";
    }
    auto be32 = [&](int o) {
      return (uint32_t{h[o]} << 24) | (uint32_t{h[o + 1]} << 16) | (uint32_t{h[o + 2]} << 8) |
             uint32_t{h[o + 3]};
    };
    const uint32_t channel = be32(20), data = be32(24);
    const long long next = at + 28 + static_cast<long long>(channel) + data;
    if (channel > kMaxChannelBytes || next > size) {
      return "event " + std::to_string(*events) + " at byte " + std::to_string(at) +
             " is cut short or malformed (channel " + std::to_string(channel) + " bytes, data " +
             std::to_string(data) + " bytes, " + std::to_string(size - at - 28) + " left)";
    }
    in.seekg(next);
    at = next;
    ++*events;
  }
  return "";
}

}  // namespace

namespace {

// (the command events of the log, the server read, the env, summary, fail) => the env's
// episodes as the server's commands tell them: requests of the env await their reply, by
// (client, request id)
template <typename Fail>
std::vector<CommandEpisode> DecodeCommands(const std::vector<CommandEvent>& events,
                                           const std::string& server, int env_id,
                                           JointStateLogSummary* summary, const Fail& fail) {
  std::map<std::pair<int64_t, int64_t>, Pending> pending;
  std::vector<CommandEpisode> episodes;
  for (const CommandEvent& c : events) {
    if (c.server != server) continue;
    const uint8_t* bytes = c.bytes.data();
    const int64_t size = static_cast<int64_t>(c.bytes.size());
    const std::string& where = c.where;
    if (c.kind == "STEP") {
      armenv_msgs::step_request_t r;
      if (const WireError e = SafeDecode(StepRequestSchema(), bytes, size, &r);
          e != WireError::kNone) {
        fail(where + ": not a valid step_request_t (" + WireErrorName(e) + ")");
      }
      ++summary->step_requests;
      for (int i = 0; i < r.num_envs; ++i) {
        if (r.env_ids[i] != env_id) continue;
        Pending p{false, c.event, {r.mode, r.actions[i]}};
        for (double a : p.command.action) {
          if (!std::isfinite(a)) {
            fail(where + ": an action of env " + std::to_string(env_id) + " is not finite");
          }
        }
        pending.emplace(std::make_pair(r.client_id, r.request_id), std::move(p));
      }
    } else if (c.kind == "RESET") {
      armenv_msgs::reset_request_t r;
      if (const WireError e = SafeDecode(ResetRequestSchema(), bytes, size, &r);
          e != WireError::kNone) {
        fail(where + ": not a valid reset_request_t (" + WireErrorName(e) + ")");
      }
      for (int i = 0; i < r.num_envs; ++i) {
        if (r.env_ids[i] != env_id) continue;
        pending.emplace(std::make_pair(r.client_id, r.request_id), Pending{true, c.event, {}});
      }
    } else {
      armenv_msgs::batch_reply_t r;
      if (const WireError e = SafeDecode(BatchReplySchema(), bytes, size, &r);
          e != WireError::kNone) {
        fail(where + ": not a valid batch_reply_t (" + WireErrorName(e) + ")");
      }
      if (r.status != kStatusOk || (r.kind != kKindStep && r.kind != kKindReset)) continue;
      const auto it = pending.find({r.client_id, r.request_id});
      for (int i = 0; i < r.num_envs; ++i) {
        if (r.env_ids[i] != env_id) continue;
        if (it == pending.end()) {
          ++summary->unmatched_replies;  // its request was sent before the log began
          continue;
        }
        const Pending& p = it->second;
        if (r.kind == kKindReset || r.step_type[i] == kStepFirst) {
          // a reset, or an autoreset: the step's action was ignored, an episode begins
          episodes.push_back({p.event, {}});
        } else if (!episodes.empty()) {
          episodes.back().steps[r.episode_step[i]] = p.command;
        } else {
          ++summary->unmatched_replies;  // a step of an episode that began before the log
        }
      }
      // a retry of it is answered from the server's store: the first reply counts
      if (it != pending.end()) pending.erase(it);
    }
  }
  return episodes;
}

// (the env's command episodes, the event of the joint-state episode's first row, its rows,
// joints, the episode out, commands matched out) => "" with out->actions (T - 1 rows) and
// out->action_mode set when every step between the rows has its command, else why not. The
// episode's commands are those of the last reset (or autoreset) requested before its first row;
// the row at sim_time t follows episode step round(t / h), h the rows' median step, and the
// action taking row r to row r + 1 is the command of row r + 1's step.
std::string AttachCommands(const std::vector<CommandEpisode>& episodes, int64_t first_event,
                           const std::vector<Row>& rows, int nj, sim::RecordedEpisode* out,
                           int* matched) {
  *matched = 0;
  const CommandEpisode* episode = nullptr;
  for (const CommandEpisode& e : episodes) {
    if (e.start_event < first_event) episode = &e;
  }
  if (!episode || episode->steps.empty()) {
    return "the log has no step requests answered for this episode (log the server's STEP, "
           "RESET and REPLY channels with its JOINT_STATE)";
  }
  std::vector<double> steps;
  for (size_t r = 1; r < rows.size(); ++r) steps.push_back(rows[r].time - rows[r - 1].time);
  std::nth_element(steps.begin(), steps.begin() + steps.size() / 2, steps.end());
  const double h = steps[steps.size() / 2];
  if (!(h > 0)) return "the rows' time step is not positive";
  std::vector<double> actions;
  int8_t mode = 0;
  for (size_t r = 1; r < rows.size(); ++r) {
    const double at = rows[r].time / h;
    const long long step = std::llround(at);
    if (std::abs(at - step) > 1e-3) {
      return "sim_time " + std::to_string(rows[r].time) + " s is not a whole number of steps of " +
             std::to_string(h) + " s";
    }
    const auto it = episode->steps.find(static_cast<int>(step));
    if (it == episode->steps.end()) {
      return "no command answered for episode step " + std::to_string(step) + " (sim_time " +
             std::to_string(rows[r].time) + " s); " + std::to_string(*matched) +
             " matched before it";
    }
    if (mode == 0) mode = it->second.mode;
    if (it->second.mode != mode) {
      return "the commands change action mode at episode step " + std::to_string(step);
    }
    if (static_cast<int>(it->second.action.size()) != nj) {
      return "the commands have " + std::to_string(it->second.action.size()) +
             " values a step, the joint states " + std::to_string(nj) + " joints (" +
             (mode >= 1 && mode <= kMaxActionMode ? ActionModeName(static_cast<ActionMode>(mode))
                                                  : "?") +
             " mode)";
    }
    actions.insert(actions.end(), it->second.action.begin(), it->second.action.end());
    ++*matched;
  }
  out->actions = std::move(actions);
  out->nu = nj;
  out->action_mode = mode >= 1 && mode <= kMaxActionMode
                         ? ActionModeName(static_cast<ActionMode>(mode))
                         : "mode " + std::to_string(mode);
  return "";
}

}  // namespace

bool IsLcmLog(const std::string& path) {
  if (!CheckInputFile(path).empty()) return false;
  std::ifstream in(path, std::ios::binary);
  unsigned char head[4] = {0, 0, 0, 0};
  in.read(reinterpret_cast<char*>(head), 4);
  return in.gcount() == 4 && std::equal(head, head + 4, kLogMagic);
}

sim::RecordedEpisode ReadJointStateLog(const std::string& path, const JointStateLogOptions& options,
                                       JointStateLogSummary* summary) {
  auto fail = [&](const std::string& what) { throw std::invalid_argument(path + ": " + what); };
  if (std::string e = CheckInputFile(path); !e.empty()) fail(e);
  if (!IsLcmLog(path)) fail("not an LCM log (no log-event sync word at its start)");
  int framed = 0;
  if (std::string e = CheckFraming(path, &framed); !e.empty()) fail(e);
  lcm::LogFile log(path, "r");
  if (!log.good()) fail("cannot open it as an LCM log");

  JointStateLogSummary s;
  std::map<std::string, int> channels;  // every channel seen, with its event count
  std::vector<std::string> servers;
  std::vector<std::vector<Row>> episodes;  // the env's, in order
  // the event of each episode's first row after its start (sim_time > 0: after the reset
  // request, even when the reset state repeats a state streamed before it)
  std::vector<int64_t> episode_start;
  std::vector<CommandEvent> command_events;  // every server's, in log order
  int nj = -1;
  std::vector<std::string> names;  // the first joint state's joint names
  for (const lcm::LogEvent* ev = log.readNextEvent(); ev; ev = log.readNextEvent()) {
    ++s.events;
    ++channels[ev->channel];
    const std::string where = "event " + std::to_string(ev->eventnum) + " (" + ev->channel + ")";
    // the commands: step and reset requests and replies, kept for the server read (decoded
    // after the pass, when it is known: another server's traffic is not ours to judge)
    {
      CommandEvent c;
      for (const char* kind : {"STEP", "RESET", "REPLY"}) {
        if (ServerChannel(ev->channel, kind, &c.server)) c.kind = kind;
      }
      if (!c.kind.empty()) {
        c.event = ev->eventnum;
        c.where = where;
        const uint8_t* bytes = static_cast<const uint8_t*>(ev->data);
        c.bytes.assign(bytes, bytes + ev->datalen);
        command_events.push_back(std::move(c));
        continue;
      }
    }
    if (!EndsWith(ev->channel, kSuffix)) continue;
    armenv_msgs::joint_state_t js;
    const WireError err =
        SafeDecode(JointStateSchema(), static_cast<const uint8_t*>(ev->data), ev->datalen, &js);
    if (err != WireError::kNone) {
      fail(where + ": not a valid joint_state_t (" + WireErrorName(err) + ")");
    }
    if (std::find(servers.begin(), servers.end(), js.server_name) == servers.end()) {
      servers.push_back(js.server_name);
    }
    if (!options.server.empty() ? js.server_name != options.server : servers.size() > 1) {
      if (options.server.empty()) {
        fail("joint states of several servers (" + servers[0] + ", " + js.server_name +
             "): choose one");
      }
      continue;
    }
    ++s.joint_states;
    s.server = js.server_name;
    if (nj < 0) {
      nj = js.num_joints;
      names = js.joint_names;
      if (!options.joints.empty()) {
        if (static_cast<int>(options.joints.size()) != nj) {
          fail(where + ": " + std::to_string(nj) + " joints, the spec has " +
               std::to_string(options.joints.size()));
        }
        for (int k = 0; k < nj; ++k) {
          if (js.joint_names[k] != options.joints[k]) {
            fail(where + ": joint " + std::to_string(k) + " is '" + js.joint_names[k] +
                 "', the spec's is '" + options.joints[k] + "'");
          }
        }
      }
    } else if (js.num_joints != nj) {
      fail(where + ": " + std::to_string(js.num_joints) + " joints, earlier events had " +
           std::to_string(nj));
    }
    for (int i = 0; i < js.num_envs; ++i) {
      if (js.env_ids[i] != options.env_id) continue;
      Row row{js.sim_time[i], js.position[i], js.velocity[i], js.effort[i]};
      auto finite = [&](const std::vector<double>& v, const char* name) {
        for (int k = 0; k < nj; ++k) {
          if (!std::isfinite(v[k])) {
            fail(where + ": " + name + "[" + std::to_string(k) + "] is not finite");
          }
        }
      };
      if (!std::isfinite(row.time)) fail(where + ": sim_time is not finite");
      finite(row.q, "position");
      finite(row.qd, "velocity");
      finite(row.tau, "effort");
      if (episodes.empty()) {
        episodes.emplace_back();
        episode_start.push_back(-1);
      }
      std::vector<Row>& rows = episodes.back();
      if (!rows.empty()) {
        const Row& last = rows.back();
        if (row == last) {
          ++s.repeats;
          continue;
        }
        if (row.time == last.time) {
          fail(where + ": sim_time " + std::to_string(row.time) +
               " s repeats with other joint values");
        }
        if (row.time < last.time) {
          if (row.time > kResetTime) {
            fail(where + ": sim_time goes back from " + std::to_string(last.time) + " to " +
                 std::to_string(row.time) + " s");
          }
          episodes.emplace_back();  // a reset
          episode_start.push_back(-1);
        }
      }
      if (episode_start.back() < 0 && row.time > kResetTime) episode_start.back() = ev->eventnum;
      episodes.back().push_back(std::move(row));
    }
  }
  if (s.events != framed) {
    fail("LCM's reader stopped after event " + std::to_string(s.events) + " of " +
         std::to_string(framed));
  }
  if (s.joint_states == 0) {
    std::string seen;
    for (const auto& [name, n] : channels) seen += (seen.empty() ? "" : ", ") + name;
    fail(options.server.empty()
             ? "no joint-state events (channels: " + (seen.empty() ? "none" : seen) + ")"
             : "no joint states of server '" + options.server + "'");
  }
  s.episodes = static_cast<int>(episodes.size());
  if (options.episode >= s.episodes) {
    fail("env " + std::to_string(options.env_id) + " has " + std::to_string(s.episodes) +
         " episode(s) in the log, no episode " + std::to_string(options.episode));
  }
  const std::vector<Row>& rows = episodes[options.episode];
  if (rows.size() < 2) fail("episode " + std::to_string(options.episode) + " has one sample");
  sim::RecordedEpisode out;
  out.fields = {{"time", 1}, {"qpos", nj}, {"qvel", nj}, {"effort", nj}};
  out.obs_size = 1 + 3 * nj;
  out.episodes = s.episodes;
  out.joint_names = names;
  out.has_joint_names = true;
  out.observations.reserve(rows.size() * out.obs_size);
  for (const Row& r : rows) {
    out.observations.push_back(r.time);
    for (const auto* v : {&r.q, &r.qd, &r.tau}) {
      out.observations.insert(out.observations.end(), v->begin(), v->end());
    }
  }
  s.samples = static_cast<int>(rows.size());
  const int64_t moved = episode_start[options.episode];
  s.command_note = AttachCommands(
      DecodeCommands(command_events, s.server, options.env_id, &s, fail),
      moved < 0 ? std::numeric_limits<int64_t>::max() : moved, rows, nj, &out, &s.commands);
  if (summary) *summary = s;
  return out;
}

}  // namespace armenv::net
