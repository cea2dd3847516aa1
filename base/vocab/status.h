// armenv's one status vocabulary: the codes a failed request carries, numbered as on the wire
// (batch_reply_t.lcm's STATUS_*, gRPC's canonical numbering; env/net/protocol.h checks the two
// agree at compile time, tests/scripts/status_table_test.py checks the Python client's table),
// and StatusError, the one exception that carries a code. env/sim throws it for bad input, the
// server turns it into an error reply as it is, the C++ client's RequestError reports it.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

namespace armenv {

enum class StatusCode : int8_t {
  kOk = 0,
  kInvalidArgument = 3,     // NaN/inf, wrong length, out-of-range value under reject, repeated id
  kNotFound = 5,            // unknown env id
  kResourceExhausted = 8,   // too many envs for one message, every reply-cache session busy
  kFailedPrecondition = 9,  // step before reset, a mode the model cannot serve, old incarnation
  kAborted = 10,            // a stale or reused request_id (the client's session moved on)
  kInternal = 13,           // the server's own failure (rendering, out of memory)
};

// (code) => "OK", "INVALID_ARGUMENT", ... as batch_reply_t.lcm spells them after STATUS_;
// nullptr for a number that is no StatusCode
inline const char* StatusCodeName(StatusCode code) {
  switch (code) {
    case StatusCode::kOk:
      return "OK";
    case StatusCode::kInvalidArgument:
      return "INVALID_ARGUMENT";
    case StatusCode::kNotFound:
      return "NOT_FOUND";
    case StatusCode::kResourceExhausted:
      return "RESOURCE_EXHAUSTED";
    case StatusCode::kFailedPrecondition:
      return "FAILED_PRECONDITION";
    case StatusCode::kAborted:
      return "ABORTED";
    case StatusCode::kInternal:
      return "INTERNAL";
  }
  return nullptr;
}

// a failure with its status code; what() names what was wrong
class StatusError : public std::runtime_error {
 public:
  StatusError(StatusCode code, const std::string& message)
      : std::runtime_error(message), code_(code) {}
  StatusCode code() const { return code_; }

 private:
  StatusCode code_;
};

}  // namespace armenv
