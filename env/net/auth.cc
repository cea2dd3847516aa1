#include "env/net/auth.h"

#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <openssl/hmac.h>
#include <sys/stat.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <stdexcept>

namespace armenv::net {
namespace {

// (key, bytes) => HMAC-SHA256 of the bytes into tag (kAuthTagBytes)
void Tag(const std::string& key, const uint8_t* data, int size, uint8_t* tag) {
  unsigned int length = 0;
  if (HMAC(EVP_sha256(), key.data(), static_cast<int>(key.size()), data, static_cast<size_t>(size),
           tag, &length) == nullptr ||
      length != kAuthTagBytes) {
    throw std::runtime_error("HMAC-SHA256 failed (libcrypto)");
  }
}

}  // namespace

AuthKey::AuthKey(std::string key) : key_(std::move(key)) {
  if (static_cast<int>(key_.size()) < kMinAuthKeyBytes) {
    throw std::invalid_argument("the auth key has " + std::to_string(key_.size()) +
                                " bytes; at least " + std::to_string(kMinAuthKeyBytes) +
                                " are needed (e.g. head -c 32 /dev/urandom | base64 > key)");
  }
}

AuthKey AuthKey::FromFile(const std::string& path, std::vector<std::string>* warnings) {
  struct stat st {};
  if (stat(path.c_str(), &st) != 0) {
    throw std::invalid_argument("auth key file '" + path + "' cannot be read");
  }
  if (!S_ISREG(st.st_mode)) {
    throw std::invalid_argument("auth key file '" + path + "' is not a regular file");
  }
  if (st.st_size > kMaxAuthKeyFileBytes) {
    throw std::invalid_argument("auth key file '" + path + "' is larger than " +
                                std::to_string(kMaxAuthKeyFileBytes) + " bytes");
  }
  if ((st.st_mode & (S_IROTH | S_IWOTH)) != 0 && warnings != nullptr) {
    char mode[8];
    std::snprintf(mode, sizeof(mode), "%04o", static_cast<unsigned>(st.st_mode & 07777));
    warnings->push_back("auth key file '" + path + "' is accessible by others (mode " + mode +
                        "): anyone who reads it can act on the server; chmod 600 it");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::invalid_argument("auth key file '" + path + "' cannot be opened");
  std::string key((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // a final newline (echo, an editor) is not part of the key
  while (!key.empty() &&
         (key.back() == '\n' || key.back() == '\r' || key.back() == ' ' || key.back() == '\t')) {
    key.pop_back();
  }
  try {
    return AuthKey(std::move(key));
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("auth key file '" + path + "': " + e.what());
  }
}

void AuthKey::set_window_s(double window_s) {
  if (!(window_s > 0) || !std::isfinite(window_s)) {
    throw std::invalid_argument(
        "the auth acceptance window must be a finite number of seconds > 0");
  }
  window_s_ = window_s;
}

bool AuthKey::Fresh(int64_t utime_us, int64_t now_us) const {
  if (!enabled()) return true;
  // in double: no overflow whatever a sender puts in utime
  const double age_s = (static_cast<double>(now_us) - static_cast<double>(utime_us)) * 1e-6;
  return std::fabs(age_s) <= window_s_;
}

void AuthKey::Sign(std::vector<uint8_t>* message) const {
  if (!enabled()) return;
  const size_t n = message->size();
  message->resize(n + kAuthTagBytes);
  Tag(key_, message->data(), static_cast<int>(n), message->data() + n);
}

bool AuthKey::Verify(const uint8_t* data, int size) const {
  if (!enabled()) return true;
  if (size < kAuthTagBytes) return false;
  uint8_t tag[kAuthTagBytes];
  Tag(key_, data, size - kAuthTagBytes, tag);
  return CRYPTO_memcmp(tag, data + size - kAuthTagBytes, kAuthTagBytes) == 0;
}

}  // namespace armenv::net
