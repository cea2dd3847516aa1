// The one exception type of the URDF -> MJCF converter: bad input of every kind ends here,
// with a single-line message naming the file, the line when known, and the element.
#pragma once

#include <stdexcept>
#include <string>

namespace armenv::convert {

// thrown for every input the converter cannot turn into a valid MJCF. what() is one line:
// "FILE:LINE: ELEMENT: message" (":LINE" omitted when unknown, "ELEMENT: " when not specific).
class ConvertError : public std::runtime_error {
 public:
  ConvertError(const std::string& file, int line, const std::string& element,
               const std::string& message);

  const std::string& file() const { return file_; }
  int line() const { return line_; }  // 1-based, 0 when unknown
  const std::string& element() const { return element_; }
  const std::string& message() const { return message_; }

 private:
  std::string file_;
  int line_;
  std::string element_;
  std::string message_;
};

}  // namespace armenv::convert
