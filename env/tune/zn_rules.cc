#include "env/tune/zn_rules.h"

#include <cctype>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "base/io/text_io.h"

namespace armenv::tune {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

void Require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("Ziegler-Nichols: " + what);
}

void RequireTableType(ControllerType type) {
  Require(type != ControllerType::kPD, "Tables 3 and 4 have no PD rule (P, PI or PID)");
}

}  // namespace

ControllerType ParseControllerType(const std::string& text) {
  std::string upper;
  for (char c : text) upper += static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  if (upper == "P") return ControllerType::kP;
  if (upper == "PI") return ControllerType::kPI;
  if (upper == "PD") return ControllerType::kPD;
  if (upper == "PID") return ControllerType::kPID;
  throw std::invalid_argument("controller type must be P, PI, PD or PID, got '" + text + "'");
}

const char* ControllerTypeName(ControllerType type) {
  switch (type) {
    case ControllerType::kP:
      return "P";
    case ControllerType::kPI:
      return "PI";
    case ControllerType::kPD:
      return "PD";
    case ControllerType::kPID:
      return "PID";
  }
  return "?";
}

StandardPid ZieglerNicholsSlope(ControllerType type, double slope, double delay) {
  Require(std::isfinite(slope) && slope != 0,
          "slope R must be finite and non-zero, got " + FormatDouble(slope));
  Require(std::isfinite(delay) && delay > 0,
          "delay L must be finite and > 0, got " + FormatDouble(delay));
  RequireTableType(type);
  // T / (K L) = 1 / (R L)
  const double base = 1.0 / (slope * delay);
  switch (type) {
    case ControllerType::kP:
      return {base, kInf, 0};
    case ControllerType::kPI:
      return {0.9 * base, delay / 0.3, 0};
    case ControllerType::kPID:
      return {1.2 * base, 2 * delay, 0.5 * delay};
    case ControllerType::kPD:
      break;
  }
  return {};
}

StandardPid ZieglerNicholsStep(ControllerType type, double gain, double time_constant,
                               double delay) {
  Require(std::isfinite(gain) && gain != 0,
          "process gain K must be finite and non-zero, got " + FormatDouble(gain));
  Require(std::isfinite(time_constant) && time_constant > 0,
          "time constant T must be finite and > 0, got " + FormatDouble(time_constant));
  return ZieglerNicholsSlope(type, gain / time_constant, delay);
}

StandardPid ZieglerNicholsUltimate(ControllerType type, double ku, double tu) {
  RequireTableType(type);
  Require(std::isfinite(ku) && ku > 0, "Ku must be finite and > 0, got " + FormatDouble(ku));
  Require(std::isfinite(tu) && tu > 0, "Tu must be finite and > 0, got " + FormatDouble(tu));
  switch (type) {
    case ControllerType::kP:
      return {0.5 * ku, kInf, 0};
    case ControllerType::kPI:
      return {0.45 * ku, tu / 1.2, 0};
    case ControllerType::kPID:
      return {0.6 * ku, 0.5 * tu, 0.125 * tu};
    case ControllerType::kPD:
      break;
  }
  return {};
}

ParallelPid ToParallel(const StandardPid& pid) {
  ParallelPid out;
  out.p = pid.kp;
  out.i = std::isfinite(pid.ti) && pid.ti > 0 ? pid.kp / pid.ti : 0;
  out.d = pid.kp * pid.td;
  return out;
}

}  // namespace armenv::tune
