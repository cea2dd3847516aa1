// The flags every command that builds envs shares (armenv rollout, armenv serve): the model,
// its gains, the env config file and the command-line overrides of that config.
//
//   EnvFlags env;
//   AddEnvFlags(&flags, &env);
//   ... flags.Parse ...
//   sim::EnvConfig config;
//   if (std::string e = ResolveEnvConfig(env, &config); !e.empty()) return flags.UsageError(e);
#pragma once

#include <string>

#include "env/sim/env_config.h"
#include "tools/common/flags.h"

namespace armenv::cli {

struct EnvFlags {
  std::string model;          // MJCF file
  std::string controllers;    // ros_control YAML, "" = the MJCF's armenv_pid_* numerics
  std::string config;         // env config YAML, "" = defaults
  std::string task;           // "" = the config's
  int max_episode_steps = kUnset;  // kUnset = the config's; given, it must be > 0
  static constexpr int kUnset = -2147483647 - 1;
};

// (parser, destination) => --model, --controllers, --config, --task, --max-episode-steps added
inline void AddEnvFlags(FlagParser* flags, EnvFlags* env) {
  flags->AddString("model", &env->model, "MJCF file (required)");
  flags->AddString(
      "controllers", &env->controllers,
      "ros_control YAML with the PID gains (default: the MJCF's armenv_pid_* numerics)");
  flags->AddString("config", &env->config, "env config YAML (timing, episode length, task)");
  flags->AddString("task", &env->task, "override the config's task: none | reach | track");
  flags->AddInt("max-episode-steps", &env->max_episode_steps,
                "override the config's max_episode_steps (> 0)");
}

// (parsed flags) => *config loaded from --config with the overrides applied; returns "" or the
// usage error to report (--model missing, unknown --task). A bad config file throws as
// sim::LoadEnvConfigFile does (an input error naming the file, line and field).
inline std::string ResolveEnvConfig(const EnvFlags& env, sim::EnvConfig* config) {
  if (env.model.empty()) return "--model is required";
  *config = env.config.empty() ? sim::EnvConfig() : sim::LoadEnvConfigFile(env.config);
  if (!env.task.empty() && !sim::ParseTaskKind(env.task, &config->task.kind)) {
    return "--task must be none, reach or track, got '" + env.task + "'";
  }
  if (env.max_episode_steps != EnvFlags::kUnset) {
    if (env.max_episode_steps <= 0) {
      return "--max-episode-steps must be > 0 (episodes are always truncated), got " +
             std::to_string(env.max_episode_steps);
    }
    config->max_episode_steps = env.max_episode_steps;
  }
  return "";
}

}  // namespace armenv::cli
