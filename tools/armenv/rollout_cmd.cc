// armenv rollout: headless batch rollouts of the env into an HDF5 file.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "env/render/recorder.h"
#include "env/sim/rollout.h"
#include "mjcf/text_io.h"
#include "tools/common/command.h"
#include "tools/common/env_flags.h"
#include "tools/common/flags.h"

namespace {

using armenv::cli::kExitOk;
namespace sim = armenv::sim;

int RunRollout(int argc, char** argv, int first) {
  armenv::cli::EnvFlags env;
  std::string policy = "random", out;
  int envs = 1, episodes = 1, threads = 1;
  long long seed = 0;
  armenv::cli::FlagParser flags(
      "armenv rollout",
      "armenv rollout --model MJCF [--controllers YAML] [--config ENV.yaml] --envs N "
      "--episodes E --threads T --policy random|zero|pid-steps --seed S --out FILE.h5");
  armenv::cli::AddEnvFlags(&flags, &env);
  flags.AddInt("envs", &envs, "parallel envs, default 1");
  flags.AddInt("episodes", &episodes, "episodes in total, default 1");
  flags.AddInt("threads", &threads, "worker threads, default 1");
  flags.AddString("policy", &policy,
                  "random (torques uniform in the limits), zero (zero torques), pid-steps "
                  "(position targets following the track reference; default: the paper-like "
                  "step sequence); default random");
  flags.AddInt64("seed", &seed, "seed of episode 0 .. E-1 resets and the policy, default 0");
  flags.AddString("out", &out, "output HDF5 file (required)");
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
  sim::RolloutOptions options;
  if (policy == "random") {
    options.policy = sim::RolloutPolicy::kRandom;
  } else if (policy == "zero") {
    options.policy = sim::RolloutPolicy::kZero;
  } else if (policy == "pid-steps") {
    options.policy = sim::RolloutPolicy::kPidSteps;
  } else {
    return flags.UsageError("--policy must be random, zero or pid-steps, got '" + policy + "'");
  }

  // the env config, with command-line overrides
  sim::EnvConfig config;
  if (std::string e = armenv::cli::ResolveEnvConfig(env, &config); !e.empty()) {
    return flags.UsageError(e);
  }
  // pid-steps follows the track reference: the default step sequence unless the config has one
  if (options.policy == sim::RolloutPolicy::kPidSteps &&
      (config.task.kind != sim::TaskKind::kTrack ||
       (config.task.steps.empty() && config.task.trajectory_file.empty()))) {
    sim::EnvConfig probe = config;
    probe.task = sim::TaskConfig();
    auto arm = sim::ArmModel::Load(env.model, env.controllers, probe);
    config.task.kind = sim::TaskKind::kTrack;
    config.task.steps = sim::DefaultStepSequence(*arm);
    config.task.trajectory_file.clear();
  }
  auto arm = sim::ArmModel::Load(env.model, env.controllers, config);
  for (const auto& w : arm->warnings()) std::fprintf(stderr, "warning: %s\n", w.c_str());

  options.envs = envs;
  options.episodes = episodes;
  options.threads = threads;
  options.seed = static_cast<uint64_t>(seed);
  options.out = out;
  options.model_path = env.model;
  options.controllers_path = env.controllers;
  const bool tty = isatty(2);
  if (tty) {
    options.progress = [](int done, int total) {
      std::fprintf(stderr, "\rarmenv rollout: episode %d/%d", done, total);
      if (done == total) std::fprintf(stderr, "\n");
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
    options.observer = [&, next_frame](int episode, const sim::Env& env) mutable {
      if (episode != video_episode) return;
      const mjData* d = env.data();
      if (d->time + half_step < next_frame / video_fps) return;
      recorder->Frame(d);
      ++next_frame;
    };
  }
  const sim::RolloutSummary s = sim::RunRollout(arm, options);
  const double secs = s.seconds > 0 ? s.seconds : 1e-9;
  std::printf("episodes %d, env steps %lld, env steps/s %s, physics steps/s %s, wrote %s\n",
              s.episodes, static_cast<long long>(s.env_steps),
              armenv::FormatDouble(std::round(s.env_steps / secs)).c_str(),
              armenv::FormatDouble(std::round(s.physics_steps / secs)).c_str(), out.c_str());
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

}  // namespace

ARMENV_COMMAND("rollout", "headless batch rollouts of the env into an HDF5 file", RunRollout);
