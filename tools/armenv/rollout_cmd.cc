// armenv rollout: headless batch rollouts of the env into an HDF5 file.
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "base/io/output_file.h"
#include "base/io/text_io.h"
#include "env/render/recorder.h"
#include "env/sim/dataset.h"
#include "env/sim/policy_process.h"
#include "env/sim/rollout.h"
#include "tools/common/command.h"
#include "tools/common/env_flags.h"
#include "tools/common/flags.h"

namespace {

using armenv::cli::kExitOk;
namespace sim = armenv::sim;

// progress lines: rewritten in place this often on a terminal, a new line this often otherwise
constexpr double kProgressTtySeconds = 0.5;
constexpr double kProgressLogSeconds = 5.0;

// (decimal digits only: no sign, no blanks, at most 9 of them) => the number, false otherwise
bool ParseCount(const std::string& text, int* value) {
  if (text.empty() || text.size() > 9 ||
      text.find_first_not_of("0123456789") != std::string::npos) {
    return false;
  }
  *value = std::stoi(text);
  return true;
}

// ("I/N", digits only) => shard index and count, false when malformed
bool ParseShard(const std::string& text, int* index, int* count) {
  const size_t slash = text.find('/');
  if (slash == std::string::npos) return false;
  return ParseCount(text.substr(0, slash), index) && ParseCount(text.substr(slash + 1), count) &&
         *count >= 1 && *index < *count;
}

// ("WxH") => width and height, false when malformed
bool ParseSize(const std::string& text, int* width, int* height) {
  const size_t x = text.find_first_of("xX");
  if (x == std::string::npos) return false;
  try {
    size_t a = 0, b = 0;
    *width = std::stoi(text.substr(0, x), &a);
    *height = std::stoi(text.substr(x + 1), &b);
    return a == x && b == text.size() - x - 1;
  } catch (const std::exception&) {
    return false;
  }
}

std::string Clock(double seconds) {
  const long long s = static_cast<long long>(std::llround(std::max(0.0, seconds)));
  char text[32];
  std::snprintf(text, sizeof(text), "%lld:%02lld:%02lld", s / 3600, s / 60 % 60, s % 60);
  return text;
}

int RunRollout(int argc, char** argv, int first) {
  armenv::cli::EnvFlags env;
  std::string policy = "random", out;
  int envs = 1, episodes = 1, threads = 1;
  long long seed = 0;
  armenv::cli::FlagParser flags(
      "armenv rollout",
      "armenv rollout --model MJCF [--controllers YAML] [--config ENV.yaml] [--randomize FILE] "
      "--envs N "
      "--episodes E --threads T --policy random|zero|pid-steps|actions:FILE|python:TARGET|"
      "ppo:CKPT --seed S --out FILE.h5|DIR [--format armenv|robomimic|minari] [--camera WxH] "
      "[--compression gzip[:L]|none] [--shard I/N] [--quiet]\n"
      "       armenv rollout merge OUT SHARD...");
  armenv::cli::AddEnvFlags(&flags, &env);
  flags.AddInt("envs", &envs, "parallel envs, default 1");
  flags.AddInt("episodes", &episodes, "episodes in total, default 1");
  flags.AddInt("threads", &threads, "worker threads, default 1");
  flags.AddString("policy", &policy,
                  "random (torques uniform in the limits), zero (zero torques), pid-steps "
                  "(position targets following the track reference; default: the paper-like "
                  "step sequence), actions:FILE (replay a dataset's actions, episode for "
                  "episode), python:MODULE:NAME or python:FILE.py:NAME (a Python policy process, "
                  "docs/datasets.md \"Policy processes\"), ppo:CKPT (a scripts/agents/ppo_reach.py "
                  "checkpoint); default random");
  std::string policy_arg, format_name = "armenv", dataset_id, camera, compression = "gzip:4", shard;
  bool quiet = false;
  flags.AddString("policy-arg", &policy_arg, "argument handed to a python: policy's factory");
  double policy_timeout = sim::kDefaultPolicyTimeout;
  flags.AddDouble("policy-timeout", &policy_timeout,
                  "seconds a python: or ppo: policy process may take to answer (its factory, "
                  "each batch of actions) before it is killed and the rollout ends, default 60");
  flags.AddString("format", &format_name,
                  "dataset layout: armenv (default), robomimic, minari (--out is then the "
                  "dataset directory)");
  flags.AddString("dataset-id", &dataset_id,
                  "minari dataset id, default armenv/<task>/<policy>-v0");
  flags.AddString("camera", &camera,
                  "store a WxH camera image per step (1..1024 a side; the reach target drawn)");
  flags.AddString("compression", &compression, "images: gzip[:LEVEL 0-9] (default gzip:4) or none");
  flags.AddString("shard", &shard,
                  "run shard I of N: episodes j with j % N == I (merge with `rollout merge`)");
  flags.AddBool("quiet", &quiet, "no progress lines on stderr");
  double progress_every = -1;
  flags.AddDouble("progress-every", &progress_every,
                  "seconds between progress lines, default 0.5 on a terminal (rewritten in "
                  "place), 5 otherwise (one line each)");
  flags.AddInt64("seed", &seed, "seed of episode 0 .. E-1 resets and the policy, default 0");
  flags.AddString("out", &out, "output HDF5 file, or directory for --format minari (required)");
  // video of one episode (env/render): a failure to record never stops the rollout
  std::string video_path;
  int video_episode = 0;
  double video_fps = 0;
  armenv::render::RecorderOptions video;
  flags.AddString("video", &video_path,
                  "also record one episode to this video file (.mp4 .mkv .mov .webm .gif)");
  flags.AddInt("video-episode", &video_episode, "episode to record, default 0");
  flags.AddDouble("video-fps", &video_fps,
                  "frames per second of simulated time, at most the control rate; default the "
                  "control rate (one frame per env step); the video plays in real time");
  flags.AddInt("video-width", &video.render.width, "video width, pixels, default 640");
  flags.AddInt("video-height", &video.render.height, "video height, pixels, default 480");
  flags.AddString("video-camera", &video.render.camera,
                  "'reach' (fixed view of all the arm can reach, default), 'pose' (follows the "
                  "arm) or a camera of the model");
  int rc = kExitOk;
  if (!flags.Parse(argc, argv, first, &rc)) return rc;
  if (env.model.empty()) return flags.UsageError("--model is required");
  if (out.empty()) return flags.UsageError("--out is required");
  if (envs < 1 || episodes < 1 || threads < 1) {
    return flags.UsageError("--envs, --episodes and --threads must be >= 1");
  }
  if (!(policy_timeout > 0 && policy_timeout <= sim::kMaxPolicyTimeout)) {
    return flags.UsageError("--policy-timeout must be in (0, 86400] seconds");
  }
  sim::RolloutOptions options;
  auto starts = [&](const char* prefix) { return policy.rfind(prefix, 0) == 0; };
  if (policy == "random") {
    options.policy = sim::RolloutPolicy::kRandom;
  } else if (policy == "zero") {
    options.policy = sim::RolloutPolicy::kZero;
  } else if (policy == "pid-steps") {
    options.policy = sim::RolloutPolicy::kPidSteps;
  } else if ((starts("actions:") || starts("python:") || starts("ppo:")) &&
             policy.find(':') + 1 < policy.size()) {
    options.policy = sim::RolloutPolicy::kExternal;
  } else {
    return flags.UsageError(
        "--policy must be random, zero, pid-steps, actions:FILE, python:TARGET or ppo:CKPT, "
        "got '" +
        policy + "'");
  }
  if (!sim::ParseDatasetFormat(format_name, &options.format)) {
    return flags.UsageError("--format must be armenv, robomimic or minari, got '" + format_name +
                            "'");
  }
  if (flags.Given("shard") && !ParseShard(shard, &options.shard_index, &options.shard_count)) {
    return flags.UsageError("--shard must be I/N with 0 <= I < N, got '" + shard + "'");
  }
  if (options.shard_index >= episodes) {
    return flags.UsageError("--shard " + shard + " would run no episode of --episodes " +
                            std::to_string(episodes) + " (shard I runs episodes I, I+N, ...)");
  }
  // the dataset replaces --out only when complete, through a temporary beside it: a device or
  // a FIFO is never renamed over, so it is refused (a minari dataset is a directory)
  if (options.format == sim::DatasetFormat::kMinari) {
    std::error_code ec;
    if (std::filesystem::exists(out, ec) && !std::filesystem::is_directory(out, ec)) {
      return flags.UsageError("--out " + out + " is not a directory (a minari dataset is one)");
    }
  } else if (std::string e = armenv::CheckReplaceableOutput(out); !e.empty()) {
    return flags.UsageError("--out " + out + " " + e +
                            " (a dataset is written beside it and renamed over it)");
  }
  if (!camera.empty()) {
    if (!ParseSize(camera, &options.camera_width, &options.camera_height) ||
        options.camera_width < 1 || options.camera_height < 1 ||
        options.camera_width > sim::kMaxDatasetImageSide ||
        options.camera_height > sim::kMaxDatasetImageSide) {
      return flags.UsageError("--camera must be WxH with sides 1.." +
                              std::to_string(sim::kMaxDatasetImageSide) + ", got '" + camera + "'");
    }
  }
  if (compression == "none") {
    options.gzip_level = -1;
  } else if (compression == "gzip") {
    options.gzip_level = 4;
  } else if (compression.rfind("gzip:", 0) == 0 && compression.size() == 6 &&
             compression[5] >= '0' && compression[5] <= '9') {
    options.gzip_level = compression[5] - '0';
  } else {
    return flags.UsageError("--compression must be gzip, gzip:0..gzip:9 or none, got '" +
                            compression + "' (lzf is h5py's own filter, not libhdf5's)");
  }

  // the env config, with command-line overrides
  sim::EnvConfig config;
  if (std::string e = armenv::cli::ResolveEnvConfig(env, &config); !e.empty()) {
    return flags.UsageError(e);
  }
  // pid-steps follows the track reference: the default step sequence unless the config has one
  if (options.policy == sim::RolloutPolicy::kPidSteps &&
      (config.task.name != "track" ||
       (!config.task.params.Has("steps") && !config.task.params.Has("trajectory_file")))) {
    sim::EnvConfig probe = config;
    probe.task = sim::TaskConfig();
    auto arm = sim::ArmModel::Load(env.model, env.controllers, probe);
    // the track task with the default steps (another task's own keys go with that task)
    config.task.name = "track";
    config.task.params = sim::TaskParams();
    config.task.params.SetNode("steps", sim::StepSequenceNode(sim::DefaultStepSequence(*arm)));
  }
  auto arm = sim::ArmModel::Load(env.model, env.controllers, config);
  for (const auto& w : arm->warnings()) std::fprintf(stderr, "warning: %s\n", w.c_str());

  if (options.policy == sim::RolloutPolicy::kExternal) {
    const std::string kind = policy.substr(0, policy.find(':'));
    const std::string rest = policy.substr(policy.find(':') + 1);
    try {
      if (kind == "actions") {
        options.external = std::make_shared<sim::ActionFilePolicy>(rest, arm->nu());
      } else if (kind == "python") {
        options.external = std::make_shared<sim::PolicyProcess>(
            rest, policy_arg, *arm, static_cast<uint64_t>(seed), policy_timeout);
      } else {
        options.external = std::make_shared<sim::PolicyProcess>(
            sim::ArmenvScriptsDir() + "/agents/rollout_policies.py:ppo", rest, *arm,
            static_cast<uint64_t>(seed), policy_timeout);
      }
    } catch (const std::exception& e) {
      std::fprintf(stderr, "armenv rollout: --policy %s: %s\n", policy.c_str(), e.what());
      return armenv::cli::kExitInvalidInput;
    }
  }
  options.dataset_id = dataset_id;
  options.envs = envs;
  options.episodes = episodes;
  options.threads = threads;
  options.seed = static_cast<uint64_t>(seed);
  options.out = out;
  options.model_path = env.model;
  options.controllers_path = env.controllers;
  // progress: steps/s, episodes done and the ETA, in place on a terminal, a line every few
  // seconds otherwise
  const bool tty = isatty(2);
  double last_print = -1e9;
  auto print_progress = [tty](const sim::RolloutProgress& p, bool final) {
    const double rate = p.seconds > 0 ? p.env_steps / p.seconds : 0;
    const double eta = p.fraction > 0 ? p.seconds * (1 - p.fraction) / p.fraction : 0;
    std::fprintf(stderr, "%sarmenv rollout: %d/%d episodes, %lld env steps, %.0f steps/s, %s%s%s",
                 tty ? "\r" : "", p.episodes_done, p.episodes_total,
                 static_cast<long long>(p.env_steps), rate, final ? "took " : "ETA ",
                 Clock(final ? p.seconds : eta).c_str(), tty && !final ? "   " : "\n");
    std::fflush(stderr);
  };
  sim::RolloutProgress last_progress;
  if (!quiet) {
    options.progress = [&](const sim::RolloutProgress& p) {
      last_progress = p;
      const double every = progress_every >= 0 ? progress_every
                           : tty               ? kProgressTtySeconds
                                               : kProgressLogSeconds;
      if (p.seconds - last_print < every) return;
      last_print = p.seconds;
      print_progress(p, false);
    };
  }
  // the video: frame k is the first state at or after time k / fps of the recorded episode
  std::unique_ptr<armenv::render::VideoRecorder> recorder;
  if (!video_path.empty()) {
    const double control_rate = 1.0 / arm->config().control_period;
    if (!flags.Given("video-fps")) video_fps = control_rate;
    if (!(video_fps > 0) || video_fps > control_rate * (1 + 1e-9)) {
      return flags.UsageError("--video-fps must be in (0, " + armenv::FormatDouble(control_rate) +
                              "], the control rate");
    }
    if (video_episode < 0 || video_episode >= episodes) {
      return flags.UsageError("--video-episode must be in [0, " + std::to_string(episodes) + ")");
    }
    video.video.fps = video_fps;
    recorder = std::make_unique<armenv::render::VideoRecorder>(arm->mj(), video_path, video);
    int next_frame = 0;
    const double half_step = 0.5 * arm->config().control_period;
    // the task's goal drawn as on camera images (a red sphere of the success threshold)
    armenv::render::Marker goal;
    options.observer = [&, next_frame, goal](int episode, const sim::Env& env) mutable {
      if (episode != video_episode) return;
      const mjData* d = env.data();
      if (d->time + half_step < next_frame / video_fps) return;
      const bool drawn = sim::GoalMarker(*arm, env, goal.pos, &goal.radius);
      recorder->Frame(d, &goal, drawn ? 1 : 0);
      ++next_frame;
    };
  }
  sim::RolloutSummary s;
  try {
    s = sim::RunRollout(arm, options);
  } catch (const std::exception& e) {
    if (tty && !quiet) std::fprintf(stderr, "\n");
    std::fprintf(stderr, "armenv rollout: %s\n", e.what());
    return armenv::cli::kExitInvalidInput;
  }
  if (!quiet) print_progress(last_progress, true);
  const double secs = s.seconds > 0 ? s.seconds : 1e-9;
  const double total = s.total_seconds > 0 ? s.total_seconds : 1e-9;
  std::printf("episodes %d, env steps %lld, env steps/s %s, physics steps/s %s, wrote %s\n",
              s.episodes, static_cast<long long>(s.env_steps),
              armenv::FormatDouble(std::round(s.env_steps / secs)).c_str(),
              armenv::FormatDouble(std::round(s.physics_steps / secs)).c_str(), out.c_str());
  std::printf(
      "wall %.3f s: stepping %.1f%%, policy %.1f%%, camera images %.1f%%, HDF5 writing %.1f%%; "
      "%s env steps/s overall\n",
      total, 100 * s.seconds / total, 100 * s.policy_seconds / total,
      100 * s.render_seconds / total, 100 * s.write_seconds / total,
      armenv::FormatDouble(std::round(s.env_steps / total)).c_str());
  if (recorder) {
    const armenv::render::Status video_status = recorder->Finish();
    if (!video_status.ok()) {
      std::fprintf(stderr, "armenv rollout: video not written (the rollout itself is): %s\n",
                   video_status.message().c_str());
      return armenv::cli::kExitInvalidInput;
    }
    std::printf("wrote %s (%d frames at %s fps)\n", video_path.c_str(), recorder->frames(),
                armenv::FormatDouble(video_fps).c_str());
  }
  return kExitOk;
}

int RunMerge(int argc, char** argv, int first) {
  armenv::cli::FlagParser flags("armenv rollout merge", "armenv rollout merge OUT SHARD...");
  std::vector<std::string> positionals;
  for (int i = first; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "-h" || a == "--help") {
      std::printf(
          "%s\nOUT: the merged dataset (a file; a directory for minari shards)\n"
          "SHARD: the outputs of `armenv rollout --shard I/N` (all N of them)\n",
          flags.HelpText().c_str());
      return kExitOk;
    }
    if (a.rfind("-", 0) == 0) return flags.UsageError("unknown flag " + a);
    positionals.push_back(a);
  }
  if (positionals.size() < 2) return flags.UsageError("give OUT and at least one SHARD");
  const std::string out = positionals[0];
  const std::vector<std::string> shards(positionals.begin() + 1, positionals.end());
  try {
    const int n = sim::MergeDatasets(out, shards);
    std::printf("merged %d episodes from %zu shards into %s\n", n, shards.size(), out.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "armenv rollout merge: %s\n", e.what());
    return armenv::cli::kExitInvalidInput;
  }
  return kExitOk;
}

}  // namespace

ARMENV_COMMAND("rollout", "headless batch rollouts of the env into an HDF5 file", RunRollout);
ARMENV_COMMAND("rollout merge", "join the shards of `armenv rollout --shard I/N` into one dataset",
               RunMerge);
