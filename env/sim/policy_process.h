// The external policies of `armenv rollout`: a recorded action file, and a policy process (any
// Python callable, run by /usr/bin/python3 through scripts/armenv_client/policy_host.py).
//
// Policy-process protocol "armenv-policy/1" (README.md "Policy processes"), over one socket that
// is the child's stdin and stdout (the host moves Python's own stdout to stderr):
//   1. armenv writes one line of JSON: {"protocol", "observation_size", "action_size",
//      "observation_fields": [{"name", "offset", "size"}], "action_names",
//      "torque_low"/"torque_high", "position_low"/"position_high" (null = unbounded),
//      "control_period", "max_episode_steps", "task", "seed", "arg"}.
//   2. the child answers one line of JSON: {"protocol": "armenv-policy/1", "action_mode":
//      "torque" | "position", "name": "..."} or {"error": "..."}.
//   3. per batch step armenv writes int32 n, then n int64 episode indices, n int32 episode steps,
//      n x observation_size float64; the child answers n x action_size float64 (little-endian,
//      row-major). n = 0 asks the child to exit.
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

// a Python policy in a child process
class PolicyProcess : public ExternalPolicy {
 public:
  // (target "MODULE:NAME" or "FILE.py:NAME", argument for the factory ("" = None), arm, seed)
  // => the child started and its handshake done. The host script is
  // $ARMENV_POLICY_HOST or <source>/scripts/armenv_client/policy_host.py, the interpreter
  // $ARMENV_PYTHON or /usr/bin/python3. Throws std::runtime_error with the child's error.
  PolicyProcess(const std::string& target, const std::string& arg, const ArmModel& arm,
                uint64_t seed);
  ~PolicyProcess() override;
  PolicyProcess(const PolicyProcess&) = delete;
  PolicyProcess& operator=(const PolicyProcess&) = delete;
  ActionMode mode() const override { return mode_; }
  std::string name() const override { return name_; }
  void Act(int n, const int* episodes, const int* steps, const double* observations,
           double* actions) override;

 private:
  void WriteAll(const void* data, size_t bytes);
  void ReadAll(void* data, size_t bytes);
  std::string ReadLine();
  void Stop();

  int fd_ = -1;
  pid_t pid_ = -1;
  int obs_size_ = 0, nu_ = 0;
  ActionMode mode_ = ActionMode::kTorque;
  std::string name_;
  std::vector<uint8_t> buffer_;
};

}  // namespace armenv::sim
