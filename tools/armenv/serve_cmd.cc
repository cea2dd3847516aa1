// armenv serve: host N envs of one arm model behind the LCM protocol until SIGINT/SIGTERM.
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>

#include "env/net/server.h"
#include "env/net/sim_backend.h"
#include "mjcf/controllers/ros_controllers.h"
#include "tools/common/command.h"
#include "tools/common/env_flags.h"
#include "tools/common/flags.h"

namespace {

using armenv::cli::kExitOk;
namespace net = armenv::net;
namespace sim = armenv::sim;

// ("WxH") => true and the two sizes when both are integers >= 1
bool ParseImageSize(const std::string& text, int* width, int* height) {
  const size_t x = text.find('x');
  if (x == std::string::npos || x == 0 || x + 1 >= text.size()) return false;
  const std::string w = text.substr(0, x), h = text.substr(x + 1);
  for (const std::string* part : {&w, &h}) {
    if (part->size() > 5 || part->find_first_not_of("0123456789") != std::string::npos) {
      return false;
    }
  }
  *width = std::stoi(w);
  *height = std::stoi(h);
  return *width >= 1 && *height >= 1;
}

// set by the signal handler, polled by the server loop (lock-free, so async-signal-safe)
std::atomic<bool> g_stop{false};
extern "C" void OnStopSignal(int) { g_stop.store(true); }

int RunServe(int argc, char** argv, int first) {
  armenv::cli::EnvFlags env;
  std::string url, name, camera_size, auth_key_file;
  std::string camera = armenv::render::kCameraReach;
  // the batch's worker threads; 0 = the machine's cores (at most --envs)
  int envs = 1, threads = 0, max_clients = 1024;
  double retry_horizon = 60, listen = -1, auth_window = net::kDefaultAuthWindowS;
  double publish_rate = -1;
  long long seed = 0;
  armenv::cli::FlagParser flags(
      "armenv serve",
      "armenv serve --model MJCF [--controllers YAML] [--config ENV.yaml] [--envs N] "
      "[--threads T] [--task NAME] [--lcm-url URL] [--name NAME] "
      "[--publish-rate HZ] [--camera-size WxH [--camera NAME]] [--auth-key-file FILE "
      "[--auth-window S]] "
      "[--max-clients N] [--retry-horizon S] [--listen S] [--randomize FILE]");
  armenv::cli::AddEnvFlags(&flags, &env);
  flags.AddInt("envs", &envs, "envs hosted, default 1");
  flags.AddInt("threads", &threads,
               "worker threads of the batch, default the machine's cores (at most --envs)");
  flags.AddInt64("seed", &seed,
                 "base seed of the envs' RNG streams (env i starts from seed + i until a reset "
                 "seeds it), default 0");
  flags.AddString("lcm-url", &url, "LCM URL, default $LCM_DEFAULT_URL (LCM's own default)");
  flags.AddString("name", &name, "unique server name, [A-Za-z0-9_-]{1,32}; default random");
  flags.AddDouble("publish-rate", &publish_rate,
                  "joint-state messages per second, 0 = off; default the controllers YAML's "
                  "joint_state_controller publish_rate, else the MJCF's armenv_publish_rate");
  flags.AddInt("max-clients", &max_clients,
               "sessions in the reply cache, default 1024 (a new client is refused with "
               "RESOURCE_EXHAUSTED while all are inside their retry horizon)");
  flags.AddDouble("retry-horizon", &retry_horizon,
                  "seconds a session is kept after its last request before it may be evicted, "
                  "default 60 (clients retry for 5 s by default)");
  flags.AddDouble("listen", &listen,
                  "seconds to listen for another server with this name before serving, default "
                  "1.5 heartbeat periods (1.5)");
  flags.AddDouble("auth-window", &auth_window,
                  "with --auth-key-file: signed messages dated more than this many seconds off "
                  "this host's clock are refused (replays; clocks must agree), default 30");
  flags.AddString("auth-key-file", &auth_key_file,
                  "shared key (at least 16 bytes, a final newline ignored): every request must "
                  "carry its HMAC-SHA256, others are dropped and counted; replies are signed");
  flags.AddString("camera-size", &camera_size,
                  "serve camera images of WxH pixels (RGB, e.g. 84x84; at most 19658 pixels so "
                  "one image fits a 64 KB message); default no camera");
  flags.AddString("camera", &camera,
                  "camera of the images: reach (fixed view of the workspace, default), pose "
                  "(frames the arm as it moves) or a camera of the MJCF");
  int rc = kExitOk;
  if (!flags.Parse(argc, argv, first, &rc)) return rc;
  if (env.model.empty()) return flags.UsageError("--model is required");
  if (threads == 0) {
    threads = std::min(envs, static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));
  }
  if (envs < 1 || threads < 1) return flags.UsageError("--envs and --threads must be >= 1");
  if (max_clients < 1) return flags.UsageError("--max-clients must be >= 1");
  if (!(retry_horizon >= 0) || !std::isfinite(retry_horizon)) {
    return flags.UsageError("--retry-horizon must be a finite number of seconds >= 0");
  }
  if (listen != -1 && (!(listen >= 0) || !std::isfinite(listen))) {
    return flags.UsageError("--listen must be a finite number of seconds >= 0");
  }
  net::AuthKey auth;
  if (!auth_key_file.empty()) {
    try {
      std::vector<std::string> warnings;
      auth = net::AuthKey::FromFile(auth_key_file, &warnings);
      for (const std::string& w : warnings)
        std::fprintf(stderr, "armenv serve: warning: %s\n", w.c_str());
      auth.set_window_s(auth_window);
    } catch (const std::invalid_argument& e) {
      return flags.UsageError(e.what());
    }
  }
  if (!name.empty() && !net::ValidServerName(name)) {
    return flags.UsageError("--name must be 1-32 characters of [A-Za-z0-9_-], got '" + name + "'");
  }
  int image_width = 0, image_height = 0;
  if (!camera_size.empty() && !ParseImageSize(camera_size, &image_width, &image_height)) {
    return flags.UsageError("--camera-size must be WxH with positive integers, e.g. 84x84, got '" +
                            camera_size + "'");
  }

  // the env config, with command-line overrides
  sim::EnvConfig config;
  if (std::string e = armenv::cli::ResolveEnvConfig(env, &config); !e.empty()) {
    return flags.UsageError(e);
  }
  auto arm = sim::ArmModel::Load(env.model, env.controllers, config);
  for (const auto& w : arm->warnings()) std::fprintf(stderr, "warning: %s\n", w.c_str());
  if (publish_rate < 0) {
    publish_rate = net::ModelPublishRate(arm->mj());
    if (!env.controllers.empty()) {
      const auto controllers = armenv::LoadControllersFile(env.controllers);
      if (!controllers.joint_state_controllers.empty()) {
        publish_rate = controllers.joint_state_controllers[0].publish_rate;
      }
    }
  }

  net::SimBackend backend(arm, envs, threads, static_cast<uint64_t>(seed));
  // a camera too large for one message is refused by the Server below (exit 1, with the limit)
  if (image_width > 0) {
    armenv::render::RenderOptions render =
        armenv::render::ObservationRenderOptions(image_width, image_height);
    render.camera = camera;
    if (armenv::render::Status s = backend.EnableCamera(render); !s.ok()) {
      std::fprintf(stderr, "armenv serve: camera: %s\n", s.message().c_str());
      return armenv::cli::kExitInvalidInput;
    }
  }
  net::LcmTransport lcm(url);
  net::ServerOptions options;
  options.name = name;
  options.publish_rate = publish_rate;
  options.max_clients = max_clients;
  options.retry_horizon_s = retry_horizon;
  options.listen_s = listen >= 0 ? listen : 1.5 * options.announce_period;
  options.auth = auth;
  net::Server server(&backend, &lcm, options);

  // clean shutdown on SIGINT and SIGTERM: the loop notices within 50 ms
  struct sigaction action {};
  action.sa_handler = OnStopSignal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);

  std::printf("armenv serve: %s serving %d env(s) of %s (task %s, spec hash %016llx) on %s\n",
              server.name().c_str(), envs, backend.spec().model_name.c_str(),
              backend.spec().task.c_str(), static_cast<unsigned long long>(server.spec_hash()),
              url.empty() ? "LCM_DEFAULT_URL" : url.c_str());
  std::printf(
      "armenv serve: channels %s{SPEC_REQUEST,RESET,STEP,OBSERVE,STATUS_REQUEST,IMAGE}, "
      "joint states at %g Hz, heartbeat on %s\n",
      server.channels().prefix.c_str(), publish_rate, net::kAnnounceChannel);
  if (image_width > 0) {
    std::printf("armenv serve: camera '%s', %dx%d RGB images on request\n", camera.c_str(),
                image_width, image_height);
  }
  if (auth.enabled()) std::printf("armenv serve: requests must be signed (--auth-key-file)\n");
  std::fflush(stdout);
  server.Run(g_stop);
  if (!server.conflict().empty()) {
    std::fprintf(stderr, "armenv serve: %s: not serving\n", server.conflict().c_str());
    std::printf("armenv serve: stopped; %s\n",
                net::FormatCounters(server.counters(), server.socket_drops()).c_str());
    return armenv::cli::kExitInvalidInput;
  }
  std::printf("armenv serve: stopped; %s\n",
              net::FormatCounters(server.counters(), server.socket_drops()).c_str());
  return kExitOk;
}

}  // namespace

ARMENV_COMMAND("serve", "serve reset/step/observe of N envs over LCM", RunServe);
