#include "base/io/text_io.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <system_error>

namespace armenv {

std::string FormatDouble(double value) {
  // non-finite values have fixed spellings
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  // normalise negative zero so output does not depend on rounding noise
  if (value == 0.0) return "0";
  // shortest round-trip representation, independent of the C locale
  char buf[64];
  auto result = std::to_chars(buf, buf + sizeof(buf), value);
  return std::string(buf, result.ptr);
}

std::string FormatFixed(double value, int decimals) {
  if (!std::isfinite(value) || std::abs(value) > kMaxFixedMagnitude) return FormatDouble(value);
  decimals = std::clamp(decimals, 0, 17);
  // at most 16 integer digits, a sign, a point and 17 decimals: the buffer always suffices, and
  // the result is checked all the same
  char buf[64];
  auto result = std::to_chars(buf, buf + sizeof(buf), value, std::chars_format::fixed, decimals);
  if (result.ec != std::errc()) return FormatDouble(value);
  std::string out(buf, result.ptr);
  if (out[0] == '-' && out.find_first_not_of("-0.") == std::string::npos) out.erase(0, 1);
  return out;
}

std::string FormatDoubles(const double* values, int n, std::string_view separator) {
  std::string out;
  for (int i = 0; i < n; ++i) {
    if (i > 0) out.append(separator);
    out += FormatDouble(values[i]);
  }
  return out;
}

std::string FormatDoubles(const std::vector<double>& values, std::string_view separator) {
  return FormatDoubles(values.data(), static_cast<int>(values.size()), separator);
}

namespace {
bool IsBlank(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }
}  // namespace

bool ParseDouble(std::string_view text, double* value) {
  // trim blanks on both ends
  while (!text.empty() && IsBlank(text.front())) text.remove_prefix(1);
  while (!text.empty() && IsBlank(text.back())) text.remove_suffix(1);
  if (text.empty()) return false;
  // from_chars rejects a leading '+', which people write on command lines
  if (text.front() == '+') text.remove_prefix(1);
  double parsed = 0;
  auto result = std::from_chars(text.data(), text.data() + text.size(), parsed);
  if (result.ec != std::errc() || result.ptr != text.data() + text.size()) return false;
  *value = parsed;
  return true;
}

bool ParseDoubleList(std::string_view text, std::vector<double>* values, std::string* error) {
  values->clear();
  size_t pos = 0;
  while (pos < text.size()) {
    // skip separators
    while (pos < text.size() && (IsBlank(text[pos]) || text[pos] == ',')) ++pos;
    if (pos >= text.size()) break;
    // take one token
    size_t end = pos;
    while (end < text.size() && !IsBlank(text[end]) && text[end] != ',') ++end;
    std::string_view token = text.substr(pos, end - pos);
    double v = 0;
    if (!ParseDouble(token, &v)) {
      if (error) *error = "'" + std::string(token) + "' is not a number";
      return false;
    }
    values->push_back(v);
    pos = end;
  }
  return true;
}

}  // namespace armenv
