// The external policies of `armenv rollout`: a recorded action file, and a policy process (any
// Python callable, run by /usr/bin/python3 through scripts/armenv_client/policy_host.py).
//
// Policy-process protocol "armenv-policy/2" (docs/datasets.md "Policy processes"), over one socket
// that is the child's stdin and stdout (the host moves Python's own stdout to stderr and its stdin
// to /dev/null):
//   1. armenv writes one line of JSON: {"protocol", "modes" ({name: length} of every mode the
//      arm offers), "observation_size", "action_size" (the joints),
//      "observation_fields": [{"name", "offset", "size"}], "action_names",
//      "torque_low"/"torque_high", "position_low"/"position_high" (null = unbounded),
//      "control_period", "max_episode_steps", "task", "seed", "arg"}.
//   2. the child answers one line of JSON: {"protocol": "armenv-policy/2", "action_mode": any
//      offered mode ("torque", "position", "ee_delta_cyl", ...), "name": "..."} or
//      {"error": "..."}; its actions then have that mode's length.
//   3. then framed messages, little-endian: a 16-byte header (4-byte magic, uint32 sequence
//      number, int32 n, uint32 payload bytes), the payload, and the CRC-32 (zlib's) of header
//      and payload (uint32). Per batch step armenv sends a request ("APQ2", sequence 1, 2, ...;
//      payload n int64 episode indices, n int32 episode steps, n x observation_size float64);
//      the child answers with the same sequence number either actions ("APA2", payload
//      n x the mode's length float64, row-major) or an error ("APE2", payload UTF-8 text, after
//      which it exits). A request with n = 0 and no payload asks the child to exit.
//   Any other byte is an error: a bad magic, sequence number, size or CRC, or bytes arriving
//   before they were asked for end the rollout with one line, never shift the actions. Every
//   answer (the handshake and each reply) must come within the timeout, else the child is
//   killed and the rollout ends with one line.
#pragma once

#include <sys/types.h>

#include <map>
#include <string>
#include <vector>

#include "env/sim/rollout.h"

namespace armenv::sim {

// => the project's scripts/ folder: $ARMENV_SCRIPTS_DIR, else the source tree's
std::string ArmenvScriptsDir();

// replays the actions of a rollout dataset (any format): episode j gets episode j's actions;
// the action mode is the file's. Act throws std::runtime_error when an episode outlasts its
// recorded actions (the env or its config is not the recorded one).
class ActionFilePolicy : public ExternalPolicy {
 public:
  // (dataset path, actions per step) => the file checked (opened, action mode read); throws
  // std::invalid_argument naming the file
  ActionFilePolicy(const std::string& path, int nu);
  ActionMode mode() const override { return mode_; }
  std::string name() const override { return "actions:" + path_; }
  void Act(int n, const int* episodes, const int* steps, const double* observations,
           double* actions) override;

 private:
  std::string path_;
  int nu_;
  ActionMode mode_ = ActionMode::kTorque;
  std::map<int, std::vector<double>> cache_;  // episode => (T x nu)
};

// the longest a policy process may take to answer (its factory, one batch of actions), seconds
inline constexpr double kDefaultPolicyTimeout = 60;
// the longest timeout accepted, seconds (a day)
inline constexpr double kMaxPolicyTimeout = 86400;

// a Python policy in a child process
class PolicyProcess : public ExternalPolicy {
 public:
  // (target "MODULE:NAME" or "FILE.py:NAME", argument for the factory ("" = None), arm, seed,
  // timeout in seconds, 0 < timeout <= kMaxPolicyTimeout) => the child started and its
  // handshake done. The host script is $ARMENV_POLICY_HOST or
  // <source>/scripts/armenv_client/policy_host.py, the interpreter $ARMENV_PYTHON or
  // /usr/bin/python3. Throws std::invalid_argument for a bad timeout, std::runtime_error with
  // the child's error, or when it does not answer within the timeout (the child is killed).
  PolicyProcess(const std::string& target, const std::string& arg, const ArmModel& arm,
                uint64_t seed, double timeout = kDefaultPolicyTimeout);
  ~PolicyProcess() override;
  PolicyProcess(const PolicyProcess&) = delete;
  PolicyProcess& operator=(const PolicyProcess&) = delete;
  ActionMode mode() const override { return mode_; }
  std::string name() const override { return name_; }
  void Act(int n, const int* episodes, const int* steps, const double* observations,
           double* actions) override;

 private:
  // (bytes, deadline) => all written, or throws (timeout: the child is killed)
  void WriteAll(const void* data, size_t bytes, double deadline, const char* what);
  // (bytes, deadline) => all read, or throws (timeout: the child is killed)
  void ReadAll(void* data, size_t bytes, double deadline, const char* what);
  std::string ReadLine(double deadline);
  // => throws when the child has sent bytes nobody asked for (or exited)
  void CheckNothingPending();
  // (what was awaited) => the child killed and reaped; throws the timeout error
  [[noreturn]] void TimedOut(const char* what);
  [[noreturn]] void Malformed(const std::string& what);
  void Stop();

  int fd_ = -1;
  pid_t pid_ = -1;
  double timeout_ = kDefaultPolicyTimeout;  // seconds
  uint32_t sequence_ = 0;                   // of the last request sent
  int obs_size_ = 0, nu_ = 0;
  ActionMode mode_ = ActionMode::kTorque;
  std::string name_;   // with the policy's own name, for the dataset
  std::string label_;  // "python:TARGET", for error messages
  std::vector<uint8_t> buffer_;
  std::vector<uint8_t> reply_;
};

}  // namespace armenv::sim
