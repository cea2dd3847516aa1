// Optional authentication of armenv's LCM messages with a shared key: HMAC-SHA256 (OpenSSL's
// libcrypto) over a message's LCM encoding, sent as a 32-byte trailer after it.
//
// A server given a key drops, and counts, every request whose trailer is missing or wrong, and
// signs its replies and heartbeats; a client given the key signs its requests and ignores
// replies that are not signed with it. Without a key nothing is signed or checked (and a
// signed message, with its trailer, is refused as malformed).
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

class AuthKey {
 public:
  // no key: Sign does nothing, Verify accepts everything
  AuthKey() = default;
  // (key bytes) => a key. Throws std::invalid_argument when shorter than kMinAuthKeyBytes.
  explicit AuthKey(std::string key);
  // (path) => the key in the file, trailing whitespace (a final newline) removed. Throws
  // std::invalid_argument naming the file when it is not a readable regular file of at most
  // kMaxAuthKeyFileBytes or the key is too short.
  static AuthKey FromFile(const std::string& path);

  bool enabled() const { return !key_.empty(); }
  // (message) => the message with its HMAC trailer appended (unchanged without a key)
  void Sign(std::vector<uint8_t>* message) const;
  // (bytes with trailer) => true when the last kAuthTagBytes are the HMAC of the rest
  // (constant-time compare); true for any bytes without a key
  [[nodiscard]] bool Verify(const uint8_t* data, int size) const;
  // (bytes) => the bytes without their trailer: size - kAuthTagBytes with a key, else size
  int PayloadSize(int size) const { return enabled() ? size - kAuthTagBytes : size; }

 private:
  std::string key_;
};

}  // namespace armenv::net
