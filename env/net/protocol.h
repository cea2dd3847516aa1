// Channel names and status codes of armenv's LCM protocol (docs/protocol.md).
#pragma once

#include <armenv_msgs/batch_reply_t.hpp>
#include <armenv_msgs/spec_reply_t.hpp>
#include <armenv_msgs/step_request_t.hpp>

#include <cstdint>
#include <string>

#include "base/vocab/action_mode.h"
#include "base/vocab/status.h"

namespace armenv::net {

// the shared heartbeat channel every server announces itself on (announce_t)
inline constexpr const char* kAnnounceChannel = "ARMENV_ANNOUNCE";

// status codes: base/vocab's StatusCode as the int8_t a message carries (the wire's
// batch_reply_t::STATUS_*, numbered as gRPC's canonical codes; checked below)
inline constexpr int8_t kStatusOk = static_cast<int8_t>(StatusCode::kOk);
inline constexpr int8_t kStatusInvalidArgument = static_cast<int8_t>(StatusCode::kInvalidArgument);
inline constexpr int8_t kStatusNotFound = static_cast<int8_t>(StatusCode::kNotFound);
inline constexpr int8_t kStatusResourceExhausted =
    static_cast<int8_t>(StatusCode::kResourceExhausted);
inline constexpr int8_t kStatusFailedPrecondition =
    static_cast<int8_t>(StatusCode::kFailedPrecondition);
// a stale or reused request_id (a sequencing conflict of the client's session): nothing done
inline constexpr int8_t kStatusAborted = static_cast<int8_t>(StatusCode::kAborted);
inline constexpr int8_t kStatusInternal = static_cast<int8_t>(StatusCode::kInternal);
static_assert(kStatusOk == armenv_msgs::batch_reply_t::STATUS_OK &&
                  kStatusInvalidArgument == armenv_msgs::batch_reply_t::STATUS_INVALID_ARGUMENT &&
                  kStatusNotFound == armenv_msgs::batch_reply_t::STATUS_NOT_FOUND &&
                  kStatusResourceExhausted ==
                      armenv_msgs::batch_reply_t::STATUS_RESOURCE_EXHAUSTED &&
                  kStatusFailedPrecondition ==
                      armenv_msgs::batch_reply_t::STATUS_FAILED_PRECONDITION &&
                  kStatusAborted == armenv_msgs::batch_reply_t::STATUS_ABORTED &&
                  kStatusInternal == armenv_msgs::batch_reply_t::STATUS_INTERNAL,
              "base/vocab/status.h and batch_reply_t.lcm disagree");

// lcm-gen's constants are `static const` members without out-of-class definitions, so they
// cannot be bound to a reference (vector::assign, EXPECT_EQ): use these copies instead
inline constexpr int8_t kKindReset = armenv_msgs::batch_reply_t::KIND_RESET;
inline constexpr int8_t kKindStep = armenv_msgs::batch_reply_t::KIND_STEP;
inline constexpr int8_t kKindObserve = armenv_msgs::batch_reply_t::KIND_OBSERVE;
inline constexpr int8_t kStepFirst = armenv_msgs::batch_reply_t::STEP_FIRST;
inline constexpr int8_t kStepMid = armenv_msgs::batch_reply_t::STEP_MID;
inline constexpr int8_t kStepLast = armenv_msgs::batch_reply_t::STEP_LAST;
// action modes: base/vocab's ActionMode as the int8_t a step_request_t carries (MODE_*)
inline constexpr int8_t kModePosition = static_cast<int8_t>(ActionMode::kPosition);
inline constexpr int8_t kModeTorque = static_cast<int8_t>(ActionMode::kTorque);
inline constexpr int8_t kModeNormalizedPosition =
    static_cast<int8_t>(ActionMode::kNormalizedPosition);
inline constexpr int8_t kModeNormalizedTorque = static_cast<int8_t>(ActionMode::kNormalizedTorque);
inline constexpr int8_t kModeEeDeltaPos = static_cast<int8_t>(ActionMode::kEeDeltaPos);
inline constexpr int8_t kModeEePos = static_cast<int8_t>(ActionMode::kEePos);
inline constexpr int8_t kModeEeDeltaPose = static_cast<int8_t>(ActionMode::kEeDeltaPose);
inline constexpr int8_t kModeEeDeltaCyl = static_cast<int8_t>(ActionMode::kEeDeltaCyl);
inline constexpr int8_t kModeOscPos = static_cast<int8_t>(ActionMode::kOscPos);
inline constexpr int8_t kModeOscPose = static_cast<int8_t>(ActionMode::kOscPose);
static_assert(kModePosition == armenv_msgs::step_request_t::MODE_POSITION &&
                  kModeTorque == armenv_msgs::step_request_t::MODE_TORQUE &&
                  kModeNormalizedPosition ==
                      armenv_msgs::step_request_t::MODE_NORMALIZED_POSITION &&
                  kModeNormalizedTorque == armenv_msgs::step_request_t::MODE_NORMALIZED_TORQUE &&
                  kModeEeDeltaPos == armenv_msgs::step_request_t::MODE_EE_DELTA_POS &&
                  kModeEePos == armenv_msgs::step_request_t::MODE_EE_POS &&
                  kModeEeDeltaPose == armenv_msgs::step_request_t::MODE_EE_DELTA_POSE &&
                  kModeEeDeltaCyl == armenv_msgs::step_request_t::MODE_EE_DELTA_CYL &&
                  kModeOscPos == armenv_msgs::step_request_t::MODE_OSC_POS &&
                  kModeOscPose == armenv_msgs::step_request_t::MODE_OSC_POSE &&
                  armenv_msgs::step_request_t::MODE_OSC_POSE == kMaxActionMode,
              "base/vocab/action_mode.h and step_request_t.lcm disagree");

// (status code) => StatusCodeName's "OK", "INVALID_ARGUMENT", ... ("UNKNOWN(n)" otherwise)
std::string StatusName(int8_t status);

// the channels of one server, all under "ARMENV/<server name>/"
struct Channels {
  explicit Channels(const std::string& server_name);
  std::string prefix;          // "ARMENV/<name>/"
  std::string spec_request;    // spec_request_t
  std::string spec_reply;      // spec_reply_t
  std::string reset;           // reset_request_t
  std::string step;            // step_request_t
  std::string observe;         // observe_request_t
  std::string reply;           // batch_reply_t
  std::string status_request;  // status_request_t
  std::string status_reply;    // status_reply_t
  std::string image_request;   // image_request_t
  std::string image_reply;     // image_reply_t
  std::string joint_state;     // joint_state_t
};

// (name) => true when it is 1..32 characters of [A-Za-z0-9_-] (safe in channel names)
bool ValidServerName(const std::string& name);
// () => a fresh random name "armenv_XXXXXXXX" (8 hex digits)
std::string RandomServerName();
// () => a random non-zero 64-bit client id
int64_t RandomClientId();
// () => microseconds since the Unix epoch
int64_t NowMicros();

}  // namespace armenv::net
