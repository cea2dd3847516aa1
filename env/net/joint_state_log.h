// Reading the joint-state stream from an LCM log (`lcm-logger` files of ARMENV/<server>/
// JOINT_STATE, or a real arm's driver publishing joint_state_t), for `armenv sysid fit --data
// LOG`: one env's samples as the episode a rollout dataset would give (env/sim/dataset.h).
//
// Every event is read with LCM's own log reader (lcm::LogFile) and every joint_state_t through
// the protocol's validating decoder (wire.h SafeDecode): a forged or truncated message is an
// error naming the event, never a crash. A stream samples its envs at a wall-clock rate, so it
// may publish the same state twice (no step in between): an exact repeat (the same sim_time and
// the same values) is dropped; the same sim_time with other values, NaN, or a sim_time that goes
// back other than to a reset is refused. A sim_time falling to (about) 0 starts a new episode
// (the env was reset).
#pragma once

#include <string>
#include <vector>

#include "env/sim/dataset.h"

namespace armenv::net {

struct JointStateLogOptions {
  std::string server;  // the server_name to read; "" = the log's only one (two are refused)
  int env_id = 0;      // the env whose rows are read
  int episode = 0;     // which of the env's episodes (0 = the first)
  // the joint names the samples must carry, in order (the spec's); empty = not checked
  std::vector<std::string> joints;
};

struct JointStateLogSummary {
  int events = 0;             // events in the log
  int joint_states = 0;       // joint_state_t events of the server
  int samples = 0;            // rows of the episode read
  int repeats = 0;            // exact repeats dropped
  int episodes = 0;           // the env's episodes in the log
  std::string server;         // the server read
  int step_requests = 0;      // step_request_t events (any server)
  int unmatched_replies = 0;  // replies to the env whose request (or episode) precedes the log
  int commands = 0;           // steps of the episode with their command
  std::string command_note;   // "" when every step has its command, else why not
};

// Commands: the env's step requests (ARMENV/<server>/STEP), resets (RESET) and the server's
// replies (REPLY, batch_reply_t) in the same log give each step's action: a request acted when
// an OK reply answers its (client_id, request_id) (a retry's second reply is ignored), at the
// reply's episode_step; a reset, or a step whose reply is STEP_FIRST (an autoreset, its action
// ignored), begins an episode. A joint-state episode takes the commands of the last reset
// requested before its first row, and the row at sim_time t follows episode step round(t / h)
// (h the rows' median step). Each request and reply goes through the validating decoder too.
//
// (path, options) => the episode: fields time (1), qpos, qvel, effort (joints each), and when
// every step between its rows has its command, actions (rows - 1 x joints) in that mode
// (action_mode its name); config_yaml empty, episodes = the env's episodes in the log,
// joint_names the stream's; summary filled when given (command_note says why there are no
// actions).
// Throws std::invalid_argument with one line naming the file and, where it applies, the event:
// not a regular file or over the input limit (input_file.h), not an LCM log, a log with no
// joint-state events (naming the channels it has), several servers and none chosen (naming
// them), a malformed joint_state_t, step_request_t, reset_request_t or batch_reply_t, a
// non-finite action of the env, joint names other than `joints` (naming the first that
// differs), a non-finite value, a conflicting repeat, a sim_time going back, fewer than two rows
// for the episode, or an episode the log does not have.
sim::RecordedEpisode ReadJointStateLog(const std::string& path, const JointStateLogOptions& options,
                                       JointStateLogSummary* summary = nullptr);

// (path) => true when the file starts with LCM's log-event sync word (0xEDA1DA01, big endian);
// false for anything else (an HDF5 file, a missing one)
bool IsLcmLog(const std::string& path);

}  // namespace armenv::net
