#include "env/sim/policy_process.h"

#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "env/sim/dataset.h"

namespace armenv::sim {

namespace {

constexpr char kProtocol[] = "armenv-policy/1";
constexpr size_t kMaxLine = 1 << 20;  // bytes, the longest handshake line read

nlohmann::json Bounds(const std::vector<double>& v) {
  nlohmann::json a = nlohmann::json::array();
  for (double x : v) a.push_back(std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr));
  return a;
}

}  // namespace

std::string ArmenvScriptsDir() {
  const char* dir = std::getenv("ARMENV_SCRIPTS_DIR");
  return dir && *dir ? dir : ARMENV_SCRIPTS_DIR;
}

ActionFilePolicy::ActionFilePolicy(const std::string& path, int nu) : path_(path), nu_(nu) {
  // episode 0 need not be there (a shard), so only the file and its mode are checked here
  ActionMode mode = ActionMode::kTorque;
  try {
    cache_[0] = ReadEpisodeActions(path, 0, nu, &mode);
  } catch (const std::invalid_argument& e) {
    if (std::string(e.what()).find("has no episode") == std::string::npos) throw;
  }
  // read the mode from any episode: ReadEpisodeActions sets it before looking for the episode
  mode_ = mode;
}

void ActionFilePolicy::Act(int n, const int* episodes, const int* steps, const double*,
                           double* actions) {
  for (int r = 0; r < n; ++r) {
    auto it = cache_.find(episodes[r]);
    if (it == cache_.end()) {
      ActionMode mode;
      try {
        it = cache_.emplace(episodes[r], ReadEpisodeActions(path_, episodes[r], nu_, &mode)).first;
      } catch (const std::invalid_argument& e) {
        throw std::runtime_error(std::string("policy ") + name() + ": " + e.what());
      }
      // the episodes before this one are done: drop them
      cache_.erase(cache_.begin(), cache_.lower_bound(episodes[r] - 1024));
    }
    const std::vector<double>& a = it->second;
    const size_t t = static_cast<size_t>(steps[r]);
    if ((t + 1) * nu_ > a.size()) {
      throw std::runtime_error("policy " + name() + ": episode " + std::to_string(episodes[r]) +
                               " has " + std::to_string(a.size() / nu_) +
                               " recorded actions but has not ended (a different env or config?)");
    }
    std::copy(a.begin() + t * nu_, a.begin() + (t + 1) * nu_,
              actions + static_cast<size_t>(r) * nu_);
  }
}

PolicyProcess::PolicyProcess(const std::string& target, const std::string& arg, const ArmModel& arm,
                             uint64_t seed)
    : obs_size_(arm.observation_spec().size), nu_(arm.nu()) {
  const char* host_env = std::getenv("ARMENV_POLICY_HOST");
  const std::string host =
      host_env && *host_env ? host_env : ArmenvScriptsDir() + "/armenv_client/policy_host.py";
  const char* python_env = std::getenv("ARMENV_PYTHON");
  const std::string python = python_env && *python_env ? python_env : "/usr/bin/python3";
  if (access(host.c_str(), R_OK) != 0) {
    throw std::runtime_error("policy process: cannot read the host script " + host +
                             " (set ARMENV_POLICY_HOST)");
  }
  int fds[2];
  if (socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, fds) != 0) {
    throw std::runtime_error(std::string("policy process: socketpair: ") + std::strerror(errno));
  }
  pid_ = fork();
  if (pid_ < 0) {
    close(fds[0]);
    close(fds[1]);
    throw std::runtime_error(std::string("policy process: fork: ") + std::strerror(errno));
  }
  if (pid_ == 0) {
    // the child: the socket is stdin and stdout
    dup2(fds[1], 0);
    dup2(fds[1], 1);
    execl(python.c_str(), python.c_str(), host.c_str(), target.c_str(), nullptr);
    std::fprintf(stderr, "policy process: cannot run %s: %s\n", python.c_str(),
                 std::strerror(errno));
    _exit(127);
  }
  close(fds[1]);
  fd_ = fds[0];

  // the handshake
  const ObservationSpec& os = arm.observation_spec();
  nlohmann::json fields = nlohmann::json::array();
  for (const auto& f : os.fields) {
    fields.push_back({{"name", f.name}, {"offset", f.offset}, {"size", f.size}});
  }
  const ActionSpec& torque = arm.action_spec(ActionMode::kTorque);
  const ActionSpec& position = arm.action_spec(ActionMode::kPosition);
  const nlohmann::json hello = {
      {"protocol", kProtocol},
      {"observation_size", obs_size_},
      {"action_size", nu_},
      {"observation_fields", fields},
      {"action_names", torque.names},
      {"torque_low", Bounds(torque.low)},
      {"torque_high", Bounds(torque.high)},
      {"position_low", Bounds(position.low)},
      {"position_high", Bounds(position.high)},
      {"has_gains", arm.has_gains()},
      {"control_period", arm.config().control_period},
      {"max_episode_steps", arm.config().max_episode_steps},
      {"task", arm.task().name()},
      {"seed", seed},
      {"arg", arg.empty() ? nlohmann::json(nullptr) : nlohmann::json(arg)}};
  try {
    const std::string line = hello.dump() + "\n";
    WriteAll(line.data(), line.size());
    const nlohmann::json reply = nlohmann::json::parse(ReadLine(), nullptr, false);
    if (reply.is_discarded() || !reply.is_object()) {
      throw std::runtime_error("policy process " + target + ": its handshake is not JSON");
    }
    if (reply.contains("error")) {
      throw std::runtime_error("policy process " + target + ": " + reply["error"].dump());
    }
    if (reply.value("protocol", "") != kProtocol) {
      throw std::runtime_error("policy process " + target + ": speaks '" +
                               reply.value("protocol", "") + "', expected " + kProtocol);
    }
    const std::string mode = reply.value("action_mode", "torque");
    if (mode == ActionModeName(ActionMode::kPosition)) {
      mode_ = ActionMode::kPosition;
    } else if (mode == ActionModeName(ActionMode::kTorque)) {
      mode_ = ActionMode::kTorque;
    } else {
      throw std::runtime_error("policy process " + target + ": unknown action_mode '" + mode + "'");
    }
    name_ = "python:" + target + (arg.empty() ? "" : " " + arg);
    if (reply.contains("name") && reply["name"].is_string()) {
      name_ += " (" + reply["name"].get<std::string>() + ")";
    }
  } catch (...) {
    Stop();
    throw;
  }
}

PolicyProcess::~PolicyProcess() { Stop(); }

void PolicyProcess::Stop() {
  if (fd_ >= 0) {
    const int32_t zero = 0;
    (void)send(fd_, &zero, sizeof(zero), MSG_NOSIGNAL);
    close(fd_);
    fd_ = -1;
  }
  if (pid_ > 0) {
    int status = 0;
    waitpid(pid_, &status, 0);
    pid_ = -1;
  }
}

void PolicyProcess::WriteAll(const void* data, size_t bytes) {
  const char* p = static_cast<const char*>(data);
  while (bytes > 0) {
    const ssize_t k = send(fd_, p, bytes, MSG_NOSIGNAL);
    if (k < 0 && errno == EINTR) continue;
    if (k <= 0) throw std::runtime_error("policy process " + name_ + ": it exited (write failed)");
    p += k;
    bytes -= static_cast<size_t>(k);
  }
}

void PolicyProcess::ReadAll(void* data, size_t bytes) {
  char* p = static_cast<char*>(data);
  while (bytes > 0) {
    const ssize_t k = recv(fd_, p, bytes, 0);
    if (k < 0 && errno == EINTR) continue;
    if (k <= 0)
      throw std::runtime_error("policy process " + name_ + ": it exited (see its stderr)");
    p += k;
    bytes -= static_cast<size_t>(k);
  }
}

std::string PolicyProcess::ReadLine() {
  std::string line;
  char c = 0;
  while (line.size() < kMaxLine) {
    ReadAll(&c, 1);
    if (c == '\n') return line;
    line += c;
  }
  throw std::runtime_error("policy process: handshake line too long");
}

void PolicyProcess::Act(int n, const int* episodes, const int* steps, const double* observations,
                        double* actions) {
  if (n <= 0) return;
  // one message: n, episodes (int64), steps (int32), observations (float64)
  const size_t bytes = 4 + 8 * static_cast<size_t>(n) + 4 * static_cast<size_t>(n) +
                       8 * static_cast<size_t>(n) * obs_size_;
  buffer_.resize(bytes);
  uint8_t* p = buffer_.data();
  const int32_t count = n;
  std::memcpy(p, &count, 4);
  p += 4;
  for (int r = 0; r < n; ++r, p += 8) {
    const int64_t e = episodes[r];
    std::memcpy(p, &e, 8);
  }
  for (int r = 0; r < n; ++r, p += 4) {
    const int32_t s = steps[r];
    std::memcpy(p, &s, 4);
  }
  std::memcpy(p, observations, 8 * static_cast<size_t>(n) * obs_size_);
  WriteAll(buffer_.data(), bytes);
  ReadAll(actions, 8 * static_cast<size_t>(n) * nu_);
}

}  // namespace armenv::sim
