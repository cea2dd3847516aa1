// The flags every command that builds envs shares (armenv rollout, armenv serve): the model,
// its gains, the env config file and the command-line overrides of that config (task, goal
// reward, episode length, the randomisation file).
//
//   EnvFlags env;
//   AddEnvFlags(&flags, &env);
//   ... flags.Parse ...
//   sim::EnvConfig config;
//   if (std::string e = ResolveEnvConfig(env, &config); !e.empty()) return flags.UsageError(e);
#pragma once

#include <stdexcept>
#include <string>

#include "env/sim/env_config.h"
#include "env/sim/randomize.h"
#include "env/sim/task.h"
#include "tools/common/flags.h"

namespace armenv::cli {

struct EnvFlags {
  std::string model;               // MJCF file
  std::string controllers;         // ros_control YAML, "" = the MJCF's armenv_pid_* numerics
  std::string config;              // env config YAML, "" = defaults
  std::string task;                // "" = the config's
  std::string reward;              // "" = the config's task.reward; task, sparse or dense
  int max_episode_steps = kUnset;  // kUnset = the config's; given, it must be > 0
  std::string randomize;           // randomisation file, "" = the config's randomize section
  static constexpr int kUnset = -2147483647 - 1;
};

// (parser, destination) => --model, --controllers, --config, --task, --reward,
// --max-episode-steps, --randomize added
inline void AddEnvFlags(FlagParser* flags, EnvFlags* env) {
  flags->AddString("model", &env->model, "MJCF file (required)");
  flags->AddString(
      "controllers", &env->controllers,
      "ros_control YAML with the PID gains (default: the MJCF's armenv_pid_* numerics)");
  flags->AddString("config", &env->config, "env config YAML (timing, episode length, task)");
  flags->AddString("task", &env->task,
                   "override the config's task: " + sim::TaskNames() +
                       " (the config's keys of another task are dropped)");
  flags->AddString("reward", &env->reward,
                   "a goal task's reward (its task.reward): task (its own, shaped), sparse (0 "
                   "within the success threshold, else -1) or dense (-distance), Fetch's; without "
                   "--config, sparse and dense serve the task's goal-env settings (reach: 50-step "
                   "episodes, no shaping). Goal tasks: " +
                       sim::GoalTaskNames());
  flags->AddInt("max-episode-steps", &env->max_episode_steps,
                "override the config's max_episode_steps (> 0)");
  flags->AddString("randomize", &env->randomize,
                   "randomisation file (the env config's randomize section, "
                   "docs/env.md \"Randomisation\"); replaces the config's section");
}

// (parsed flags) => *config loaded from --config with the overrides applied; returns "" or the
// usage error to report (--model missing, unknown --task, an unknown --reward). Sparse or dense
// for a task that is not a goal task throws std::invalid_argument; a bad config or randomisation
// file throws as sim::LoadEnvConfigFile / sim::LoadRandomizeFile do (std::invalid_argument naming
// the file, line and field: an input error).
inline std::string ResolveEnvConfig(const EnvFlags& env, sim::EnvConfig* config) {
  if (env.model.empty()) return "--model is required";
  *config = env.config.empty() ? sim::EnvConfig() : sim::LoadEnvConfigFile(env.config);
  if (!env.task.empty()) {
    if (!sim::FindTask(env.task)) {
      return "--task must be one of " + sim::TaskNames() + ", got '" + env.task + "'";
    }
    // another task than the config's: its own keys are that task's, not this one's
    if (env.task != config->task.name) config->task.params = sim::TaskParams();
    config->task.name = env.task;
  }
  if (!env.reward.empty()) {
    if (env.reward != "task" && env.reward != "sparse" && env.reward != "dense") {
      return "--reward must be task, sparse or dense, got '" + env.reward + "'";
    }
    if (env.reward != "task" && !sim::IsGoalTask(*sim::FindTask(config->task.name))) {
      // the flags are each fine: the task cannot serve the reward (an input error, exit 1)
      throw std::invalid_argument("--reward " + env.reward + ": task " + config->task.name +
                                  " is not a goal task, it has no " + env.reward +
                                  " reward (goal tasks: " + sim::GoalTaskNames() + ")");
    }
  }
  // no config file: the task's recommended settings (sim::RecommendedConfig), for the reward
  // asked (sparse and dense: the task's goal-env settings, without the shaping)
  if (env.config.empty()) {
    *config = sim::RecommendedConfig(config->task.name, env.reward.empty() ? "task" : env.reward);
  } else if (!env.reward.empty() && sim::IsGoalTask(*sim::FindTask(config->task.name))) {
    // over the file's reward; its shaping keys are then refused with their line
    config->task.params.SetText("reward", env.reward);
    sim::CheckTaskConfig(config->task);
  }
  if (env.max_episode_steps != EnvFlags::kUnset) {
    if (env.max_episode_steps <= 0) {
      return "--max-episode-steps must be > 0 (episodes are always truncated), got " +
             std::to_string(env.max_episode_steps);
    }
    config->max_episode_steps = env.max_episode_steps;
  }
  if (!env.randomize.empty()) config->randomize = sim::LoadRandomizeFile(env.randomize);
  return "";
}

}  // namespace armenv::cli
