// The Ziegler–Nichols tuning rules of the paper's Tables 3 and 4, and the conversion from the
// standard form Kp (1 + 1/(Ti s) + Td s) of Eq. 37 to the parallel gains p, i, d that
// control_toolbox / ros_control use (p = Kp, i = Kp / Ti, d = Kp · Td).
#pragma once

#include <string>

namespace armenv::tune {

// which gains a tuning may use. PD has no row in Tables 3 and 4 (the Ziegler-Nichols functions
// reject it); the empirical refinement supports every type.
enum class ControllerType { kP, kPI, kPD, kPID };

// whether the type uses the integral / the derivative gain
[[nodiscard]] constexpr bool HasIntegral(ControllerType t) {
  return t == ControllerType::kPI || t == ControllerType::kPID;
}
[[nodiscard]] constexpr bool HasDerivative(ControllerType t) {
  return t == ControllerType::kPD || t == ControllerType::kPID;
}

// "P" | "PI" | "PD" | "PID" (case-insensitive) => type; throws std::invalid_argument otherwise
[[nodiscard]] ControllerType ParseControllerType(const std::string& text);
[[nodiscard]] const char* ControllerTypeName(ControllerType type);

// standard (ISA) form of Eq. 37; ti = +inf means no integral action
struct StandardPid {
  double kp = 0;
  double ti = 0;  // s
  double td = 0;  // s
};

// parallel gains as control_toolbox uses them (units for a hinge: N·m/rad, N·m/(rad·s), N·m·s/rad)
struct ParallelPid {
  double p = 0;
  double i = 0;
  double d = 0;
};

// Table 3, the S-curve (reaction-curve) rules, with the process gain K the paper's table leaves
// implicit (it assumes K = 1): P: Kp = T/(K L); PI: 0.9 T/(K L), Ti = L/0.3; PID: 1.2 T/(K L),
// Ti = 2 L, Td = 0.5 L.
// (type, process gain K (output per unit input), time constant T s, apparent delay L s) =>
// standard PID. Throws std::invalid_argument unless K != 0, T > 0, L > 0, all finite, and for PD.
[[nodiscard]] StandardPid ZieglerNicholsStep(ControllerType type, double gain, double time_constant,
                                             double delay);

// Table 3 in Ziegler and Nichols' original reaction-rate form, which also covers integrating
// processes (no final value): R is the tangent's slope per unit input step (R = K / T for a
// self-regulating process), and Kp = 1.2 / (R L) etc.
// (type, normalised slope R (output per unit input per second), L s) => standard PID.
// Throws std::invalid_argument unless R != 0, L > 0, finite, and for PD.
[[nodiscard]] StandardPid ZieglerNicholsSlope(ControllerType type, double slope, double delay);

// Table 4, the ultimate-gain rules: P: 0.5 Ku; PI: 0.45 Ku, Ti = Tu/1.2; PID: 0.6 Ku, Ti = 0.5 Tu,
// Td = 0.125 Tu. (type, Ku, Tu s) => standard PID. Throws unless Ku > 0, Tu > 0, finite, and for
// PD.
[[nodiscard]] StandardPid ZieglerNicholsUltimate(ControllerType type, double ku, double tu);

// (standard form) => parallel gains (i = 0 when ti is infinite)
[[nodiscard]] ParallelPid ToParallel(const StandardPid& pid);

}  // namespace armenv::tune
