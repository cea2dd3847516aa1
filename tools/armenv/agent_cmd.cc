// armenv agent: drive an armenv server over LCM with a simple policy through the C++ client
// and print a summary (steps, episodes, mean return, round-trip percentiles).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "env/net/client.h"
#include "env/net/discovery.h"
#include "env/net/pool.h"
#include "env/render/image.h"
#include "env/sim/env.h"
#include "env/sim/policy.h"
#include "tools/common/command.h"
#include "tools/common/flags.h"

namespace {

using armenv::cli::kExitInvalidInput;
using armenv::cli::kExitOk;
namespace net = armenv::net;

// (sorted values, q in [0,1]) => the q-quantile (nearest rank)
double Quantile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return 0;
  const size_t k = std::min(sorted.size() - 1, static_cast<size_t>(q * sorted.size()));
  return sorted[k];
}

// (text "a,b,c") => the names, empty parts dropped
std::vector<std::string> SplitNames(const std::string& text) {
  std::vector<std::string> out;
  size_t b = 0;
  while (b <= text.size()) {
    const size_t e = std::min(text.find(',', b), text.size());
    if (e > b) out.push_back(text.substr(b, e - b));
    b = e + 1;
  }
  return out;
}

// (built-in policy) => the wire mode its actions are in (position targets or torques)
int8_t WireMode(armenv::sim::BuiltinPolicy builtin) {
  return armenv::sim::BuiltinPolicyMode(builtin) == armenv::sim::ActionMode::kPosition
             ? net::kModePosition
             : net::kModeTorque;
}

// armenv agent --pool: the envs over every server heard (or --servers), each step scattered to
// all at once; with --batch-size B < N, asynchronous (send / recv B envs at a time). Prints the
// per-server envs, requests, env steps (the pool's and the server's own count), round trips.
int RunPool(const armenv::sim::BuiltinPolicy builtin, const std::string& policy,
            net::PoolOptions options, int steps, uint64_t seed, const std::string& url) {
  net::LcmTransport lcm(url);
  net::Pool pool(&lcm, options);
  const auto& spec = pool.spec();
  const int8_t mode = WireMode(builtin);
  const net::ModeSpec* served = spec.FindMode(mode);
  if (served == nullptr) {
    std::fprintf(stderr, "armenv agent: the pool's servers have no %s mode\n",
                 mode == net::kModePosition ? "position" : "torque");
    return kExitInvalidInput;
  }
  const int n = pool.num_envs(), a = served->size();
  std::vector<armenv::sim::BuiltinActor> actors;
  for (int i = 0; i < n; ++i) {
    actors.emplace_back(builtin, served->low.data(), served->high.data(), a);
    actors.back().Seed(armenv::sim::DeriveEnvSeed(seed ^ armenv::sim::kPolicySeedSalt, i));
  }
  pool.ResetAll(seed);
  // where the envs are, before the first step (flushed: a script may wait for this line)
  std::string placed;
  for (const net::PoolServer& srv : pool.servers()) {
    placed += (placed.empty() ? "" : ", ") + srv.name + " " + std::to_string(srv.envs);
  }
  std::printf("armenv agent: pool of %d env(s) placed: %s\n", n, placed.c_str());
  std::fflush(stdout);
  std::vector<int> t(n, 0);  // steps sent per env
  std::vector<double> episode_return(n, 0.0);
  std::vector<double> finished;
  int64_t cut = 0;
  auto act = [&](const std::vector<int32_t>& ids) {
    std::vector<std::vector<double>> out(ids.size(), std::vector<double>(a, 0.0));
    for (size_t i = 0; i < ids.size(); ++i) actors[ids[i]].Act(t[ids[i]]++, nullptr, out[i].data());
    return out;
  };
  auto take = [&](const net::PoolBatch& b) {
    for (int i = 0; i < b.reply.num_envs; ++i) {
      const int32_t k = b.reply.env_ids[i];
      if (!b.lost[i].empty()) {
        ++cut;
        std::printf("env %d: episode cut: %s\n", k, b.lost[i].c_str());
      }
      if (b.reply.step_type[i] == net::kStepFirst) continue;
      episode_return[k] += b.reply.reward[i];
      if (b.reply.step_type[i] == net::kStepLast) {
        finished.push_back(episode_return[k]);
        episode_return[k] = 0;
      }
    }
  };
  std::vector<int32_t> all(n);
  for (int k = 0; k < n; ++k) all[k] = k;
  const auto t0 = std::chrono::steady_clock::now();
  int64_t env_steps = 0;
  std::string failure;  // why the pool stopped early ("" = it did not)
  try {
    if (options.batch_size == 0 || options.batch_size >= n) {
      for (int k = 0; k < steps; ++k) {
        take(pool.Step(all, mode, act(all)));
        env_steps += n;
      }
    } else {
      pool.Send(all, mode, act(all));
      while (pool.in_flight() > 0) {
        const net::PoolBatch b = pool.Recv();
        take(b);
        env_steps += b.reply.num_envs;
        std::vector<int32_t> again;
        for (int32_t k : b.reply.env_ids) {
          if (t[k] < steps) again.push_back(k);
        }
        if (!again.empty()) pool.Send(again, mode, act(again));
      }
    }
  } catch (const std::runtime_error& e) {
    // e.g. no live server left with room: the summary below still says what each server did
    failure = e.what();
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  double mean_return = 0;
  for (double v : finished) mean_return += v;
  if (!finished.empty()) mean_return /= finished.size();
  std::printf(
      "armenv agent: pool of %d env(s) over %zu server(s), policy %s%s: steps %lld, episodes %zu, "
      "mean return %s, env steps/s %.0f, cut episodes %lld\n",
      n, pool.servers().size(), policy.c_str(),
      options.batch_size > 0 && options.batch_size < n
          ? (", async batch " + std::to_string(options.batch_size)).c_str()
          : "",
      static_cast<long long>(env_steps), finished.size(),
      finished.empty() ? "n/a" : std::to_string(mean_return).c_str(), env_steps / wall,
      static_cast<long long>(cut));
  for (size_t s = 0; s < pool.servers().size(); ++s) {
    const net::PoolServer& srv = pool.servers()[s];
    std::string counted = "n/a";
    if (srv.alive && failure.empty()) {
      counted = std::to_string(pool.ServerStatus(static_cast<int>(s)).env_steps);
    }
    std::printf(
        "armenv agent: pool server %s: %s, envs %d, requests %lld, round trip mean %.1f us, "
        "retries %lld, env steps %lld (server counted %s), resets %lld\n",
        srv.name.c_str(), srv.alive ? "alive" : ("lost: " + srv.lost_reason).c_str(), srv.envs,
        static_cast<long long>(srv.requests),
        srv.requests ? 1e6 * srv.round_trip_s / srv.requests : 0.0,
        static_cast<long long>(pool.retries(static_cast<int>(s))),
        static_cast<long long>(srv.env_steps), counted.c_str(),
        static_cast<long long>(srv.env_resets));
  }
  if (!failure.empty()) {
    std::fprintf(stderr, "armenv agent: the pool stopped: %s\n", failure.c_str());
    return kExitInvalidInput;
  }
  return kExitOk;
}

int RunAgent(int argc, char** argv, int first) {
  std::string policy = "random", url, name, save_image, auth_key_file;
  std::string servers;
  bool images = false, use_pool = false;
  int envs = 1, steps = 100, timeout_ms = 200, attempts = 25, batch_size = 0;
  double heartbeat_timeout = 3.0, auth_window = net::kDefaultAuthWindowS;
  long long seed = 0;
  armenv::cli::FlagParser flags(
      "armenv agent",
      "armenv agent --policy random|zero|pid-steps --envs N --steps K "
      "[--lcm-url URL] [--name NAME] [--images] [--save-image PNG] "
      "[--auth-key-file FILE [--auth-window S]] [--pool [--servers A,B,...] "
      "[--batch-size B] [--heartbeat-timeout S]]");
  flags.AddString("policy", &policy,
                  "random (torques uniform in the bounds), zero (zero torques), pid-steps "
                  "(position targets switching every 50 steps); default random");
  flags.AddInt("envs", &envs, "envs to drive, ids 0..N-1 (at most the server's), default 1");
  flags.AddInt("steps", &steps, "step requests to send (each steps every env), default 100");
  flags.AddInt64("seed", &seed, "seed of the resets and the policy, default 0");
  flags.AddString("lcm-url", &url, "LCM URL, default $LCM_DEFAULT_URL");
  flags.AddString("name", &name, "server name; default the first one heard on ARMENV_ANNOUNCE");
  flags.AddInt("timeout-ms", &timeout_ms, "per-attempt reply timeout, default 200");
  flags.AddInt("attempts", &attempts, "sends per request before giving up, default 25");
  flags.AddBool("images", &images,
                "after every step also fetch each env's camera image (server: --camera-size)");
  flags.AddString("save-image", &save_image,
                  "write env 0's camera image after the last step to this PNG file");
  flags.AddDouble("auth-window", &auth_window,
                  "with --auth-key-file: signed messages dated more than this many seconds off "
                  "this host's clock are refused (replays; clocks must agree), default 30");
  flags.AddString("auth-key-file", &auth_key_file,
                  "the server's shared key: requests are signed, unsigned replies ignored");
  flags.AddBool("pool", &use_pool,
                "spread the envs over every server heard on ARMENV_ANNOUNCE (or --servers) by "
                "their announced capacity; each step goes to all at once");
  flags.AddString("servers", &servers, "with --pool: the servers' names, comma-separated");
  flags.AddInt("batch-size", &batch_size,
               "with --pool: asynchronous stepping, B envs received at a time (default N: sync)");
  flags.AddDouble("heartbeat-timeout", &heartbeat_timeout,
                  "with --pool: drop a server silent this many seconds, default 3 (0 = never)");
  int rc = kExitOk;
  if (!flags.Parse(argc, argv, first, &rc)) return rc;
  armenv::sim::BuiltinPolicy builtin;
  if (!armenv::sim::ParseBuiltinPolicy(policy, &builtin)) {
    return flags.UsageError("--policy must be random, zero or pid-steps, got '" + policy + "'");
  }
  if (envs < 1 || steps < 1) return flags.UsageError("--envs and --steps must be >= 1");
  net::ClientOptions client_options{name, timeout_ms, attempts};
  if (!auth_key_file.empty()) {
    try {
      std::vector<std::string> warnings;
      client_options.auth = net::AuthKey::FromFile(auth_key_file, &warnings);
      for (const std::string& w : warnings)
        std::fprintf(stderr, "armenv agent: warning: %s\n", w.c_str());
      client_options.auth.set_window_s(auth_window);
    } catch (const std::invalid_argument& e) {
      return flags.UsageError(e.what());
    }
  }
  if (!use_pool && (!servers.empty() || batch_size != 0)) {
    return flags.UsageError("--servers and --batch-size need --pool");
  }
  if (use_pool) {
    if (!name.empty() || images || !save_image.empty()) {
      return flags.UsageError("--pool takes --servers, not --name, --images or --save-image");
    }
    if (batch_size < 0 || batch_size > envs) {
      return flags.UsageError("--batch-size must be in 1..--envs");
    }
    if (!(heartbeat_timeout >= 0)) return flags.UsageError("--heartbeat-timeout must be >= 0");
    net::PoolOptions pool_options;
    pool_options.num_envs = envs;
    pool_options.servers = SplitNames(servers);
    pool_options.discover_ms = 3000;
    pool_options.timeout_ms = timeout_ms;
    pool_options.max_attempts = attempts;
    pool_options.auth = client_options.auth;
    pool_options.heartbeat_timeout_s = heartbeat_timeout;
    pool_options.batch_size = batch_size;
    try {
      return RunPool(builtin, policy, pool_options, steps, static_cast<uint64_t>(seed), url);
    } catch (const std::invalid_argument& e) {
      std::fprintf(stderr, "armenv agent: %s\n", e.what());
      return kExitInvalidInput;
    }
  }

  net::LcmTransport lcm(url);
  if (!name.empty()) {
    // a named server that is still starting (loading its model, listening for a name conflict)
    // has not subscribed yet: wait for its first heartbeat, then talk; without one the requests
    // below still try, and time out with their own message
    net::DiscoverServer(&lcm, 10000, client_options.auth, name);
  } else {
    name = net::DiscoverServer(&lcm, 10000, client_options.auth);
    if (name.empty()) {
      std::fprintf(stderr, "armenv agent: no server announced itself on %s within 10 s\n",
                   net::kAnnounceChannel);
      return kExitInvalidInput;
    }
  }
  client_options.server_name = name;
  net::Client client(&lcm, client_options);
  const auto& spec = client.Spec();
  if (envs > spec.num_envs) {
    std::fprintf(stderr, "armenv agent: --envs %d but server '%s' hosts %d\n", envs, name.c_str(),
                 spec.num_envs);
    return kExitInvalidInput;
  }
  // the policy's mode and bounds
  const int8_t mode = WireMode(builtin);
  const net::ModeSpec* served = spec.FindMode(mode);
  if ((images || !save_image.empty()) && spec.image_width == 0) {
    std::fprintf(stderr,
                 "armenv agent: server '%s' has no camera (start it with --camera-size WxH)\n",
                 name.c_str());
    return kExitInvalidInput;
  }
  if (served == nullptr) {
    std::fprintf(stderr, "armenv agent: server '%s' has no %s mode\n", name.c_str(),
                 mode == net::kModePosition ? "position" : "torque");
    return kExitInvalidInput;
  }
  // one actor per env, in the bounds of the policy's mode (unbounded: +-1), each on its own RNG
  const int a = served->size();
  std::vector<armenv::sim::BuiltinActor> actors;
  for (int i = 0; i < envs; ++i) {
    actors.emplace_back(builtin, served->low.data(), served->high.data(), a);
    actors.back().Seed(
        armenv::sim::DeriveEnvSeed(static_cast<uint64_t>(seed) ^ armenv::sim::kPolicySeedSalt, i));
  }

  std::vector<int32_t> ids(envs);
  std::vector<int64_t> seeds(envs);
  for (int i = 0; i < envs; ++i) {
    ids[i] = i;
    seeds[i] = static_cast<int64_t>(armenv::sim::DeriveEnvSeed(static_cast<uint64_t>(seed), i));
  }
  std::vector<double> round_trips, image_trips;
  round_trips.reserve(steps);
  client.ResetBatch(ids, seeds);
  std::vector<double> episode_return(envs, 0.0);
  std::vector<double> finished_returns;
  std::vector<std::vector<double>> actions(envs, std::vector<double>(a, 0.0));
  const auto loop_start = std::chrono::steady_clock::now();
  for (int k = 0; k < steps; ++k) {
    // pid-steps without a reference: the policy's own step sequence
    for (int i = 0; i < envs; ++i) actors[i].Act(k, nullptr, actions[i].data());
    const auto t0 = std::chrono::steady_clock::now();
    const armenv_msgs::batch_reply_t r = client.StepBatch(ids, mode, actions);
    round_trips.push_back(
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
    for (int i = 0; images && i < envs; ++i) {
      const auto t1 = std::chrono::steady_clock::now();
      const armenv_msgs::image_reply_t image = client.Image(ids[i]);
      image_trips.push_back(
          std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t1).count());
      if (image.num_bytes != spec.image_width * spec.image_height * 3) {
        std::fprintf(stderr, "armenv agent: env %d: image of %d bytes\n", ids[i], image.num_bytes);
        return kExitInvalidInput;
      }
    }
    for (int i = 0; i < envs; ++i) {
      if (r.step_type[i] == net::kStepFirst) continue;  // autoreset step: reward 0, new episode
      episode_return[i] += r.reward[i];
      if (r.step_type[i] == net::kStepLast) {
        finished_returns.push_back(episode_return[i]);
        std::printf("episode %zu (env %d): return %.4f over %d steps\n", finished_returns.size(), i,
                    episode_return[i], r.episode_step[i]);
        episode_return[i] = 0;
      }
    }
  }
  // env steps/s over the whole loop (policy, images and printing included), as the pool's line
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - loop_start).count();
  std::sort(round_trips.begin(), round_trips.end());
  std::sort(image_trips.begin(), image_trips.end());
  if (images) {
    std::printf("armenv agent: images %zu of %dx%d, round trip p50 %.1f us p99 %.1f us\n",
                image_trips.size(), spec.image_width, spec.image_height, Quantile(image_trips, 0.5),
                Quantile(image_trips, 0.99));
  }
  if (!save_image.empty()) {
    const armenv_msgs::image_reply_t reply = client.Image(ids[0]);
    armenv::render::Image image;
    image.width = reply.width;
    image.height = reply.height;
    image.rgb.assign(reply.pixels.begin(), reply.pixels.end());
    if (armenv::render::Status s = armenv::render::WritePng(image, save_image); !s.ok()) {
      std::fprintf(stderr, "armenv agent: %s\n", s.message().c_str());
      return kExitInvalidInput;
    }
    std::printf("armenv agent: wrote env %d's image to %s\n", ids[0], save_image.c_str());
  }
  double mean_return = 0;
  for (double v : finished_returns) mean_return += v;
  if (!finished_returns.empty()) mean_return /= finished_returns.size();
  const auto status = client.Status();
  std::printf(
      "armenv agent: server %s, policy %s, %d env(s): steps %lld, episodes %zu, mean return "
      "%s, env steps/s %.0f, round trip p50 %.1f us p99 %.1f us, retries %lld\n",
      name.c_str(), policy.c_str(), envs, static_cast<long long>(steps) * envs,
      finished_returns.size(),
      finished_returns.empty() ? "n/a" : std::to_string(mean_return).c_str(),
      wall > 0 ? static_cast<double>(steps) * envs / wall : 0.0, Quantile(round_trips, 0.5),
      Quantile(round_trips, 0.99), static_cast<long long>(client.stats().retries));
  std::printf(
      "armenv agent: server counters: requests %lld errors %lld dropped %lld duplicates "
      "%lld env_steps %lld\n",
      static_cast<long long>(status.requests), static_cast<long long>(status.errors),
      static_cast<long long>(status.dropped), static_cast<long long>(status.duplicates),
      static_cast<long long>(status.env_steps));
  return kExitOk;
}

}  // namespace

ARMENV_COMMAND("agent", "drive an armenv server over LCM with a simple policy", RunAgent);
