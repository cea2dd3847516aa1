// Locale-independent number text: every number armenv writes (URDF, MJCF, YAML, JSON, CSV) or
// reads from a command line goes through here, so output is byte-identical under any locale.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace armenv {

// (value) => shortest decimal text that parses back to exactly `value` ("0.1", "1e-07", "-2").
// Non-finite values are written as "nan", "inf", "-inf".
std::string FormatDouble(double value);

// fixed-point text above this magnitude would be hundreds of digits long
constexpr double kMaxFixedMagnitude = 1e15;

// (value, decimals) => fixed-point text with `decimals` places ("12.679"), "-0.000" printed as
// "0.000"; values beyond kMaxFixedMagnitude (and non-finite ones) as FormatDouble writes them
// ("1e+62"), so a huge value is printed correctly, never truncated. decimals is clamped to
// [0, 17].
std::string FormatFixed(double value, int decimals);

// (values, separator) => values formatted with FormatDouble, joined by `separator`.
std::string FormatDoubles(const double* values, int n, std::string_view separator = " ");
std::string FormatDoubles(const std::vector<double>& values, std::string_view separator = " ");

// (text) => the number in `text`, whole text consumed, surrounding blanks allowed.
// Returns false for anything else (empty, trailing junk, out of range). Accepts "nan"/"inf".
[[nodiscard]] bool ParseDouble(std::string_view text, double* value);

// (text) => numbers separated by commas and/or whitespace ("1,2,3" or "1 2 3").
// Returns false and leaves `error` naming the offending token when one does not parse.
[[nodiscard]] bool ParseDoubleList(std::string_view text, std::vector<double>* values,
                                   std::string* error);

}  // namespace armenv
