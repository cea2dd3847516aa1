#include "mjcf/convert/error.h"

namespace armenv::convert {

namespace {

// (file, line, element, message) => "file:line: element: message"
std::string FormatError(const std::string& file, int line, const std::string& element,
                        const std::string& message) {
  std::string text = file.empty() ? std::string("<input>") : file;
  if (line > 0) text += ":" + std::to_string(line);
  text += ": ";
  if (!element.empty()) text += element + ": ";
  text += message;
  // one line: newlines in quoted third-party text become spaces
  for (char& c : text) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  return text;
}

}  // namespace

ConvertError::ConvertError(const std::string& file, int line, const std::string& element,
                           const std::string& message)
    : std::runtime_error(FormatError(file, line, element, message)),
      file_(file),
      line_(line),
      element_(element),
      message_(message) {}

}  // namespace armenv::convert
