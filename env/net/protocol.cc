#include "env/net/protocol.h"

#include <chrono>
#include <cstdio>
#include <random>

namespace armenv::net {

std::string StatusName(int8_t status) {
  if (const char* name = StatusCodeName(static_cast<StatusCode>(status))) return name;
  return "UNKNOWN(" + std::to_string(status) + ")";
}

Channels::Channels(const std::string& server_name)
    : prefix("ARMENV/" + server_name + "/"),
      spec_request(prefix + "SPEC_REQUEST"),
      spec_reply(prefix + "SPEC_REPLY"),
      reset(prefix + "RESET"),
      step(prefix + "STEP"),
      observe(prefix + "OBSERVE"),
      reply(prefix + "REPLY"),
      status_request(prefix + "STATUS_REQUEST"),
      status_reply(prefix + "STATUS_REPLY"),
      image_request(prefix + "IMAGE"),
      image_reply(prefix + "IMAGE_REPLY"),
      joint_state(prefix + "JOINT_STATE") {}

bool ValidServerName(const std::string& name) {
  if (name.empty() || name.size() > 32) return false;
  for (char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '-';
    if (!ok) return false;
  }
  return true;
}

namespace {
uint64_t RandomBits() {
  // random_device seeds a per-thread engine; ids need uniqueness, not secrecy
  thread_local std::mt19937_64 rng(
      (static_cast<uint64_t>(std::random_device{}()) << 32) ^ std::random_device{}() ^
      static_cast<uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count()));
  return rng();
}
}  // namespace

std::string RandomServerName() {
  char text[32];
  std::snprintf(text, sizeof(text), "armenv_%08x", static_cast<unsigned>(RandomBits()));
  return text;
}

int64_t RandomClientId() {
  int64_t id = 0;
  while (id == 0) id = static_cast<int64_t>(RandomBits());
  return id;
}

int64_t NowMicros() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace armenv::net
