// Optional authentication of armenv's LCM messages with a shared key: HMAC-SHA256 (OpenSSL's
// libcrypto) over a message's LCM encoding, sent as a 32-byte trailer after it.
//
// A server given a key drops, and counts, every request whose trailer is missing or wrong, and
// signs its replies and heartbeats; a client given the key signs its requests and ignores
// replies that are not signed with it. Without a key nothing is signed or checked (and a
// signed message, with its trailer, is refused as malformed).
//
// Freshness: a signed message can be recorded and replayed. Every message carries its sender's
// wall clock (utime, us); under a key a receiver accepts a signed request or heartbeat only
// inside the acceptance window |now - utime| <= window_s (Fresh), so a recording is worthless
// once the window has passed; inside it the server's exactly-once rules and the announce rules
// (server.h, pool.h) refuse a replay. Clocks of keyed hosts must agree to well within the window.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace armenv::net {

// bytes of the HMAC-SHA256 trailer
inline constexpr int kAuthTagBytes = 32;
// shortest accepted key, bytes (128 bits)
inline constexpr int kMinAuthKeyBytes = 16;
// longest key file read, bytes
inline constexpr int kMaxAuthKeyFileBytes = 4096;
// default acceptance window of a signed message, seconds either side of the receiver's clock:
// longer than a client's retries (5 s by default) plus the clock difference of two hosts
inline constexpr double kDefaultAuthWindowS = 30;

class AuthKey {
 public:
  // no key: Sign does nothing, Verify accepts everything
  AuthKey() = default;
  // (key bytes) => a key. Throws std::invalid_argument when shorter than kMinAuthKeyBytes.
  explicit AuthKey(std::string key);
  // (path) => the key in the file, trailing whitespace (a final newline) removed. Throws
  // std::invalid_argument naming the file when it is not a readable regular file of at most
  // kMaxAuthKeyFileBytes or the key is too short. `warnings` (optional) gets one line when
  // the file is readable or writable by others (as ssh warns of an open private key).
  static AuthKey FromFile(const std::string& path, std::vector<std::string>* warnings = nullptr);

  bool enabled() const { return !key_.empty(); }
  // the key's bytes ("" without a key), for a caller that hands the key on (the Python module)
  const std::string& bytes() const { return key_; }
  // the acceptance window, seconds (> 0 and finite, else std::invalid_argument)
  void set_window_s(double window_s);
  double window_s() const { return window_s_; }
  // (sender's utime, receiver's now, both us since the epoch) => true without a key, or when
  // |now - utime| <= window_s
  [[nodiscard]] bool Fresh(int64_t utime_us, int64_t now_us) const;
  // (message) => the message with its HMAC trailer appended (unchanged without a key)
  void Sign(std::vector<uint8_t>* message) const;
  // (bytes with trailer) => true when the last kAuthTagBytes are the HMAC of the rest
  // (constant-time compare); true for any bytes without a key
  [[nodiscard]] bool Verify(const uint8_t* data, int size) const;
  // (bytes) => the bytes without their trailer: size - kAuthTagBytes with a key, else size
  int PayloadSize(int size) const { return enabled() ? size - kAuthTagBytes : size; }

 private:
  std::string key_;
  double window_s_ = kDefaultAuthWindowS;
};

}  // namespace armenv::net
