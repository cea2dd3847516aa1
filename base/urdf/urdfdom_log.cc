#include "base/urdf/urdfdom_log.h"

#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include <exception>
#include <mutex>

namespace armenv::urdf_io {
namespace {

// console_bridge sink that keeps urdfdom's messages instead of printing them
class CapturingHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char* filename,
           int line) override {
    (void)filename;
    (void)line;
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR) {
      errors.push_back(text);
    } else if (level == console_bridge::CONSOLE_BRIDGE_LOG_WARN) {
      warnings.push_back(text);
    }
  }
  std::vector<std::string> errors;
  std::vector<std::string> warnings;
};

// console_bridge's handler and level are process-wide: one capture at a time
std::mutex& CaptureMutex() {
  static std::mutex mutex;
  return mutex;
}

}  // namespace

urdf::ModelInterfaceSharedPtr ParseUrdfCapturingLog(const std::string& robot_xml,
                                                    std::vector<std::string>* errors,
                                                    std::vector<std::string>* warnings) {
  CapturingHandler handler;
  urdf::ModelInterfaceSharedPtr model;
  {
    std::lock_guard<std::mutex> lock(CaptureMutex());
    const console_bridge::LogLevel old_level = console_bridge::getLogLevel();
    console_bridge::useOutputHandler(&handler);
    console_bridge::setLogLevel(console_bridge::CONSOLE_BRIDGE_LOG_WARN);
    // urdfdom throws from a few places (the version attribute); that is an error like any other
    try {
      model = urdf::parseURDF(robot_xml);
    } catch (const std::exception& e) {
      handler.errors.push_back(e.what());
      model.reset();
    }
    console_bridge::restorePreviousOutputHandler();
    console_bridge::setLogLevel(old_level);
  }
  if (errors) errors->insert(errors->end(), handler.errors.begin(), handler.errors.end());
  if (warnings) warnings->insert(warnings->end(), handler.warnings.begin(), handler.warnings.end());
  return model;
}

}  // namespace armenv::urdf_io
