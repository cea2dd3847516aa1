// The flags every command that builds envs shares (armenv rollout, armenv serve): the model,
// its gains, the env config file and the command-line overrides of that config (task, episode
// length, the randomisation file).
//
//   EnvFlags env;
//   AddEnvFlags(&flags, &env);
//   ... flags.Parse ...
//   sim::EnvConfig config;
//   if (std::string e = ResolveEnvConfig(env, &config); !e.empty()) return flags.UsageError(e);
#pragma once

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
  int max_episode_steps = kUnset;  // kUnset = the config's; given, it must be > 0
  std::string randomize;           // randomisation file, "" = the config's randomize section
  static constexpr int kUnset = -2147483647 - 1;
};

// (parser, destination) => --model, --controllers, --config, --task, --max-episode-steps,
// --randomize added
inline void AddEnvFlags(FlagParser* flags, EnvFlags* env) {
  flags->AddString("model", &env->model, "MJCF file (required)");
  flags->AddString(
      "controllers", &env->controllers,
      "ros_control YAML with the PID gains (default: the MJCF's armenv_pid_* numerics)");
  flags->AddString("config", &env->config, "env config YAML (timing, episode length, task)");
  flags->AddString("task", &env->task,
                   "override the config's task: " + sim::TaskNames() +
                       " (the config's keys of another task are dropped)");
  flags->AddInt("max-episode-steps", &env->max_episode_steps,
                "override the config's max_episode_steps (> 0)");
  flags->AddString("randomize", &env->randomize,
                   "randomisation file (the env config's randomize section, README "
                   "\"Randomisation\"); replaces the config's section");
}

// (parsed flags) => *config loaded from --config with the overrides applied; returns "" or the
// usage error to report (--model missing, unknown --task). A bad config or randomisation file
// throws as sim::LoadEnvConfigFile / sim::LoadRandomizeFile do (std::invalid_argument naming the
// file, line and field: an input error).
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
  // no config file: the task's recommended settings (sim::RecommendedConfig)
  if (env.config.empty()) *config = sim::RecommendedConfig(config->task.name);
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
