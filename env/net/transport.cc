#include "env/net/transport.h"

#include <dirent.h>
#include <lcm/lcm.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace armenv::net {
namespace {

// the C trampoline: user data is the Subscription's handler
void DispatchRaw(const lcm_recv_buf_t* rbuf, const char* channel, void* user) {
  auto* handler = static_cast<Transport::Handler*>(user);
  (*handler)(channel, static_cast<const uint8_t*>(rbuf->data), static_cast<int>(rbuf->data_size));
}

}  // namespace

int64_t ParseUdpDrops(const std::string& proc_net_udp, const std::vector<uint64_t>& inodes,
                      int port) {
  std::istringstream lines(proc_net_udp);
  std::string line;
  std::getline(lines, line);  // the header
  int64_t total = -1;
  while (std::getline(lines, line)) {
    // sl local_address rem_address st tx:rx tr:when retrnsmt uid timeout inode ref pointer drops
    std::istringstream fields(line);
    std::vector<std::string> f;
    for (std::string x; fields >> x;) f.push_back(x);
    if (f.size() < 13) continue;
    const size_t colon = f[1].rfind(':');
    if (colon == std::string::npos) continue;
    char* end = nullptr;
    const long local_port = std::strtol(f[1].c_str() + colon + 1, &end, 16);
    const unsigned long long inode = std::strtoull(f[9].c_str(), nullptr, 10);
    if (local_port != port) continue;
    bool ours = false;
    for (uint64_t i : inodes) ours |= i == inode;
    if (!ours) continue;
    total = std::max<int64_t>(total, 0) + std::strtoll(f[12].c_str(), nullptr, 10);
  }
  return total;
}

int UdpmPort(const std::string& url) {
  std::string u = url;
  if (u.empty()) {
    const char* env = std::getenv("LCM_DEFAULT_URL");
    u = env != nullptr && *env != 0 ? env : "udpm://239.255.76.67:7667";
  }
  const std::string scheme = "udpm://";
  if (u.compare(0, scheme.size(), scheme) != 0) return -1;
  const std::string address = u.substr(scheme.size(), u.find('?') - scheme.size());
  const size_t colon = address.rfind(':');
  if (colon == std::string::npos) return 7667;  // LCM's default port
  return std::atoi(address.c_str() + colon + 1);
}

int64_t LcmTransport::SocketDrops() const {
  const int port = UdpmPort(url_);
  if (port <= 0) return -1;
  // this process's socket inodes, from the /proc/self/fd links "socket:[N]"
  std::vector<uint64_t> inodes;
  if (DIR* dir = opendir("/proc/self/fd")) {
    while (dirent* e = readdir(dir)) {
      char target[64];
      const std::string path = std::string("/proc/self/fd/") + e->d_name;
      const ssize_t n = readlink(path.c_str(), target, sizeof(target) - 1);
      if (n <= 0) continue;
      target[n] = 0;
      unsigned long long inode = 0;
      if (std::sscanf(target, "socket:[%llu]", &inode) == 1) inodes.push_back(inode);
    }
    closedir(dir);
  }
  int64_t total = -1;
  for (const char* table : {"/proc/self/net/udp", "/proc/self/net/udp6"}) {
    std::ifstream in(table);
    if (!in) continue;
    std::stringstream text;
    text << in.rdbuf();
    const int64_t drops = ParseUdpDrops(text.str(), inodes, port);
    if (drops >= 0) total = std::max<int64_t>(total, 0) + drops;
  }
  return total;
}

std::string EscapeChannelRegex(const std::string& channel) {
  std::string out;
  for (char c : channel) {
    if (std::string("\\^$.|?*+()[]{}").find(c) != std::string::npos) out += '\\';
    out += c;
  }
  return out;
}

LcmTransport::LcmTransport(const std::string& url) : url_(url) {
  lcm_ = lcm_create(url.empty() ? nullptr : url.c_str());
  if (lcm_ == nullptr) {
    throw std::runtime_error("cannot start LCM on '" + (url.empty() ? "LCM_DEFAULT_URL" : url) +
                             "'");
  }
}

LcmTransport::~LcmTransport() {
  for (auto& [token, sub] : subs_) lcm_unsubscribe(lcm_, sub->lcm_sub);
  subs_.clear();
  lcm_destroy(lcm_);
}

int LcmTransport::Publish(const std::string& channel, const uint8_t* data, int size) {
  return lcm_publish(lcm_, channel.c_str(), data, static_cast<unsigned int>(size));
}

int LcmTransport::Subscribe(const std::string& channel, Handler handler) {
  auto sub = std::make_unique<Subscription>();
  sub->handler = std::move(handler);
  sub->lcm_sub =
      lcm_subscribe(lcm_, EscapeChannelRegex(channel).c_str(), &DispatchRaw, &sub->handler);
  if (sub->lcm_sub == nullptr) throw std::runtime_error("cannot subscribe to '" + channel + "'");
  // keep every queued message: a burst of requests must not be dropped by LCM before we
  // count it (the kernel's socket buffer still bounds udpm)
  lcm_subscription_set_queue_capacity(sub->lcm_sub, 100000);
  const int token = next_token_++;
  subs_[token] = std::move(sub);
  return token;
}

void LcmTransport::Unsubscribe(int token) {
  auto it = subs_.find(token);
  if (it == subs_.end()) return;
  lcm_unsubscribe(lcm_, it->second->lcm_sub);
  subs_.erase(it);
}

int LcmTransport::Handle(int timeout_ms) { return lcm_handle_timeout(lcm_, timeout_ms); }

FaultyTransport::FaultyTransport(Transport* inner, double drop, double duplicate, uint64_t seed,
                                 std::string filter)
    : inner_(inner), drop_(drop), duplicate_(duplicate), filter_(std::move(filter)), rng_(seed) {}

int FaultyTransport::Publish(const std::string& channel, const uint8_t* data, int size) {
  ++published_;
  if (!filter_.empty() && channel.find(filter_) == std::string::npos) {
    return inner_->Publish(channel, data, size);
  }
  std::uniform_real_distribution<double> u(0.0, 1.0);
  if (u(rng_) < drop_) {
    ++dropped_;
    return 0;
  }
  int rc = inner_->Publish(channel, data, size);
  if (u(rng_) < duplicate_) {
    ++duplicated_;
    inner_->Publish(channel, data, size);
  }
  return rc;
}

}  // namespace armenv::net
