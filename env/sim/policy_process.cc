#include "env/sim/policy_process.h"

#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "env/sim/dataset.h"

namespace armenv::sim {

namespace {

constexpr char kProtocol[] = "armenv-policy/2";
constexpr size_t kMaxLine = 1 << 20;  // bytes, the longest handshake line read
// the frames' magics: request, actions, error
constexpr char kRequestMagic[4] = {'A', 'P', 'Q', '2'};
constexpr char kActionsMagic[4] = {'A', 'P', 'A', '2'};
constexpr char kErrorMagic[4] = {'A', 'P', 'E', '2'};
constexpr size_t kHeaderBytes = 16;        // magic, sequence, n, payload bytes
constexpr size_t kTrailerBytes = 4;        // CRC-32 of header and payload
constexpr uint32_t kMaxErrorBytes = 4096;  // the longest error text read from the child
// after the end request: how long the child may take to exit before it is killed, seconds
constexpr double kExitGrace = 5;

// => seconds on a monotonic clock
double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// (bytes, running crc) => CRC-32 with zlib's polynomial (reflected 0xEDB88320), as Python's
// zlib.crc32
uint32_t Crc32(const uint8_t* data, size_t bytes, uint32_t crc = 0) {
  static const std::array<uint32_t, 256> table = [] {
    std::array<uint32_t, 256> t{};
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  crc = ~crc;
  for (size_t i = 0; i < bytes; ++i) crc = table[(crc ^ data[i]) & 0xff] ^ (crc >> 8);
  return ~crc;
}

void PutU32(uint8_t* p, uint32_t v) { std::memcpy(p, &v, 4); }
uint32_t GetU32(const uint8_t* p) {
  uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}

// (4 bytes) => printable text of a magic, for error messages
std::string Printable(const uint8_t* p, size_t n) {
  std::string out;
  for (size_t i = 0; i < n; ++i) {
    const unsigned char c = p[i];
    if (c >= 0x20 && c < 0x7f) {
      out += static_cast<char>(c);
    } else {
      char hex[8];
      std::snprintf(hex, sizeof(hex), "\\x%02x", c);
      out += hex;
    }
  }
  return out;
}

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
  // read the mode from any episode: ReadEpisodeActions sets it before looking for the episode;
  // the rows then have that mode's length
  mode_ = mode;
  nu_ = ActionModeLength(mode, nu);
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
                             uint64_t seed, double timeout)
    : timeout_(timeout), obs_size_(arm.observation_spec().size), nu_(arm.nu()) {
  if (!(timeout > 0 && timeout <= kMaxPolicyTimeout)) {
    throw std::invalid_argument("policy process: the timeout must be in (0, " +
                                std::to_string(static_cast<int>(kMaxPolicyTimeout)) +
                                "] seconds, got " + std::to_string(timeout));
  }
  name_ = label_ = "python:" + target;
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
  // every mode the arm offers with its length (the policy's answer names one)
  nlohmann::json modes = nlohmann::json::object();
  for (ActionMode m : arm.offered_modes()) modes[ActionModeName(m)] = arm.action_spec(m).size;
  // the Cartesian modes' scales (0 without them): m and rad per step at |a| = 1
  const CartesianConstants& cartesian = arm.cartesian();
  const nlohmann::json hello = {
      {"modes", modes},
      {"ee_step", cartesian.ee_step},
      {"ee_rot_step", cartesian.ee_rot_step},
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
    const double deadline = Now() + timeout_;
    WriteAll(line.data(), line.size(), deadline, "the handshake (its factory did not return)");
    const nlohmann::json reply = nlohmann::json::parse(ReadLine(deadline), nullptr, false);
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
    if (!ParseActionMode(mode.c_str(), &mode_)) {
      throw std::runtime_error("policy process " + target + ": unknown action_mode '" + mode + "'");
    }
    if (const std::string& why = arm.mode_unavailable(mode_); !why.empty()) {
      throw std::runtime_error("policy process " + target + ": " + why);
    }
    // its actions have the mode's length (ee_delta_pos: 3, the joint modes: nu)
    nu_ = arm.action_spec(mode_).size;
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
    // the end request (n = 0), without waiting: a child that does not read it is killed below
    uint8_t end[kHeaderBytes + kTrailerBytes] = {};
    std::memcpy(end, kRequestMagic, 4);
    PutU32(end + 4, sequence_ + 1);
    PutU32(end + kHeaderBytes, Crc32(end, kHeaderBytes));
    (void)send(fd_, end, sizeof(end), MSG_NOSIGNAL | MSG_DONTWAIT);
    close(fd_);
    fd_ = -1;
  }
  if (pid_ > 0) {
    // a grace period to exit, then SIGKILL: a hung child never hangs armenv
    int status = 0;
    const double deadline = Now() + std::min(kExitGrace, timeout_);
    pid_t done = 0;
    while ((done = waitpid(pid_, &status, WNOHANG)) == 0 && Now() < deadline) {
      usleep(2000);
    }
    if (done == 0) {
      kill(pid_, SIGKILL);
      while (waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
      }
    }
    pid_ = -1;
  }
}

void PolicyProcess::TimedOut(const char* what) {
  if (pid_ > 0) {
    kill(pid_, SIGKILL);
    int status = 0;
    while (waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
    }
    pid_ = -1;
  }
  char seconds[32];
  std::snprintf(seconds, sizeof(seconds), "%g", timeout_);
  throw std::runtime_error("policy process " + label_ + ": no answer within " + seconds + " s to " +
                           what + "; killed it (--policy-timeout sets the limit)");
}

void PolicyProcess::Malformed(const std::string& what) {
  throw std::runtime_error("policy process " + label_ + ": malformed reply to request " +
                           std::to_string(sequence_) + ": " + what +
                           " (does something in the policy write to the protocol socket?)");
}

// (fd, events, deadline) => true when ready, false at the deadline
static bool WaitFor(int fd, short events, double deadline) {
  for (;;) {
    const double left = deadline - Now();
    if (left <= 0) return false;
    pollfd p{fd, events, 0};
    const int ms = static_cast<int>(std::min(left * 1000 + 1, 1e9));
    const int r = poll(&p, 1, ms);
    if (r > 0) return true;
    if (r < 0 && errno != EINTR) return true;  // let the read or write report the error
  }
}

void PolicyProcess::WriteAll(const void* data, size_t bytes, double deadline, const char* what) {
  const char* p = static_cast<const char*>(data);
  while (bytes > 0) {
    if (!WaitFor(fd_, POLLOUT, deadline)) TimedOut(what);
    const ssize_t k = send(fd_, p, bytes, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (k < 0 && (errno == EINTR || errno == EAGAIN || errno == EWOULDBLOCK)) continue;
    if (k <= 0) throw std::runtime_error("policy process " + label_ + ": it exited (write failed)");
    p += k;
    bytes -= static_cast<size_t>(k);
  }
}

void PolicyProcess::ReadAll(void* data, size_t bytes, double deadline, const char* what) {
  char* p = static_cast<char*>(data);
  while (bytes > 0) {
    if (!WaitFor(fd_, POLLIN, deadline)) TimedOut(what);
    const ssize_t k = recv(fd_, p, bytes, MSG_DONTWAIT);
    if (k < 0 && (errno == EINTR || errno == EAGAIN || errno == EWOULDBLOCK)) continue;
    if (k <= 0) {
      throw std::runtime_error("policy process " + label_ + ": it exited (see its stderr)");
    }
    p += k;
    bytes -= static_cast<size_t>(k);
  }
}

std::string PolicyProcess::ReadLine(double deadline) {
  std::string line;
  char c = 0;
  while (line.size() < kMaxLine) {
    ReadAll(&c, 1, deadline, "the handshake (its factory did not return)");
    if (c == '\n') return line;
    line += c;
  }
  throw std::runtime_error("policy process " + label_ + ": handshake line too long");
}

void PolicyProcess::CheckNothingPending() {
  uint8_t probe[64];
  const ssize_t k = recv(fd_, probe, sizeof(probe), MSG_DONTWAIT | MSG_PEEK);
  if (k > 0) {
    Malformed(std::to_string(k) + (k == static_cast<ssize_t>(sizeof(probe)) ? " or more" : "") +
              " bytes arrived after it ('" + Printable(probe, static_cast<size_t>(k)) + "')");
  }
  if (k == 0) throw std::runtime_error("policy process " + label_ + ": it exited (see its stderr)");
}

void PolicyProcess::Act(int n, const int* episodes, const int* steps, const double* observations,
                        double* actions) {
  if (n <= 0) return;
  // nothing may be waiting before a request: bytes the child sent unasked would shift the reply
  CheckNothingPending();
  // one request frame: header, episodes (int64), steps (int32), observations (float64), CRC
  const size_t payload = 8 * static_cast<size_t>(n) + 4 * static_cast<size_t>(n) +
                         8 * static_cast<size_t>(n) * obs_size_;
  const size_t bytes = kHeaderBytes + payload + kTrailerBytes;
  buffer_.resize(bytes);
  uint8_t* p = buffer_.data();
  ++sequence_;
  std::memcpy(p, kRequestMagic, 4);
  PutU32(p + 4, sequence_);
  PutU32(p + 8, static_cast<uint32_t>(n));
  PutU32(p + 12, static_cast<uint32_t>(payload));
  p += kHeaderBytes;
  for (int r = 0; r < n; ++r, p += 8) {
    const int64_t e = episodes[r];
    std::memcpy(p, &e, 8);
  }
  for (int r = 0; r < n; ++r, p += 4) {
    const int32_t s = steps[r];
    std::memcpy(p, &s, 4);
  }
  std::memcpy(p, observations, 8 * static_cast<size_t>(n) * obs_size_);
  p += 8 * static_cast<size_t>(n) * obs_size_;
  PutU32(p, Crc32(buffer_.data(), kHeaderBytes + payload));
  const double deadline = Now() + timeout_;
  const char* what = "a batch of observations (the policy call did not return)";
  WriteAll(buffer_.data(), bytes, deadline, what);

  // the reply: its header first, checked before its payload is read
  const size_t action_bytes = 8 * static_cast<size_t>(n) * nu_;
  reply_.resize(kHeaderBytes + std::max<size_t>(action_bytes, kMaxErrorBytes) + kTrailerBytes);
  uint8_t* h = reply_.data();
  ReadAll(h, kHeaderBytes, deadline, what);
  const bool is_error = std::memcmp(h, kErrorMagic, 4) == 0;
  if (!is_error && std::memcmp(h, kActionsMagic, 4) != 0) {
    Malformed("it starts '" + Printable(h, 4) + "', not a frame");
  }
  if (GetU32(h + 4) != sequence_) {
    Malformed("it answers request " + std::to_string(GetU32(h + 4)));
  }
  const uint32_t size = GetU32(h + 12);
  if (is_error ? size > kMaxErrorBytes
               : (GetU32(h + 8) != static_cast<uint32_t>(n) || size != action_bytes)) {
    Malformed("it holds " + std::to_string(static_cast<int32_t>(GetU32(h + 8))) + " rows in " +
              std::to_string(size) + " bytes, expected " + std::to_string(n) + " rows in " +
              std::to_string(action_bytes));
  }
  ReadAll(h + kHeaderBytes, size + kTrailerBytes, deadline, what);
  if (GetU32(h + kHeaderBytes + size) != Crc32(h, kHeaderBytes + size)) {
    Malformed("its CRC-32 does not match its bytes");
  }
  if (is_error) {
    std::string text(reinterpret_cast<const char*>(h + kHeaderBytes), size);
    for (char& c : text) {
      if (c == '\n' || c == '\r') c = ' ';
    }
    throw std::runtime_error("policy process " + label_ + ": the policy failed: " + text);
  }
  std::memcpy(actions, h + kHeaderBytes, action_bytes);
}

}  // namespace armenv::sim
