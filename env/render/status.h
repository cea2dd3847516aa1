// The result of a rendering operation. Rendering never throws out of this library and never
// takes its caller down: every failure (no EGL, a GL error, a bad camera name, ffmpeg gone) comes
// back as a Status whose message says what failed and, where it helps, what to install.
#pragma once

#include <string>
#include <utility>

namespace armenv::render {

class [[nodiscard]] Status {
 public:
  // success
  static Status Ok() { return Status(); }
  // failure with a one-line, human-readable message
  static Status Error(std::string message) { return Status(std::move(message)); }

  bool ok() const { return !failed_; }
  const std::string& message() const { return message_; }

 private:
  Status() = default;
  explicit Status(std::string message) : failed_(true), message_(std::move(message)) {}

  bool failed_ = false;
  std::string message_;
};

}  // namespace armenv::render
