#include "env/net/joint_state_log.h"

#include <lcm/lcm-cpp.hpp>

#include <armenv_msgs/joint_state_t.hpp>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <stdexcept>

#include "base/io/input_file.h"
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
  int nj = -1;
  for (const lcm::LogEvent* ev = log.readNextEvent(); ev; ev = log.readNextEvent()) {
    ++s.events;
    ++channels[ev->channel];
    if (!EndsWith(ev->channel, kSuffix)) continue;
    const std::string where = "event " + std::to_string(ev->eventnum) + " (" + ev->channel + ")";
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
      if (episodes.empty()) episodes.emplace_back();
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
        }
      }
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
  out.observations.reserve(rows.size() * out.obs_size);
  for (const Row& r : rows) {
    out.observations.push_back(r.time);
    for (const auto* v : {&r.q, &r.qd, &r.tau}) {
      out.observations.insert(out.observations.end(), v->begin(), v->end());
    }
  }
  s.samples = static_cast<int>(rows.size());
  if (summary) *summary = s;
  return out;
}

}  // namespace armenv::net
