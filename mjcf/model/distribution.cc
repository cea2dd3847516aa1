#include "mjcf/model/distribution.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "base/io/text_io.h"

namespace armenv::model {

namespace {

[[noreturn]] void Fail(const std::string& source, const YAML::Node& node,
                       const std::string& message) {
  throw std::invalid_argument(source + ":" + std::to_string(node.Mark().line + 1) + ": " + message);
}

double Number(const std::string& source, const YAML::Node& node, const std::string& key) {
  double v = 0;
  if (!node.IsScalar() || !ParseDouble(node.Scalar(), &v) || !std::isfinite(v)) {
    Fail(source, node, key + " must be a finite number");
  }
  return v;
}

// [a, b] of two finite numbers
void Pair(const std::string& source, const YAML::Node& node, const std::string& key, double* a,
          double* b) {
  if (!node.IsSequence() || node.size() != 2) Fail(source, node, key + " must be [a, b]");
  *a = Number(source, node[0], key);
  *b = Number(source, node[1], key);
}

}  // namespace

double StandardNormal(std::mt19937_64* rng) {
  const double u1 = 1.0 - DrawUniform01(rng);  // (0, 1]
  const double u2 = DrawUniform01(rng);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

double Draw(const Distribution& d, std::mt19937_64* rng) {
  switch (d.kind) {
    case DistKind::kUniform:
      return d.a + (d.b - d.a) * DrawUniform01(rng);
    case DistKind::kLogUniform: {
      const double lo = std::log(d.a), hi = std::log(d.b);
      return std::exp(lo + (hi - lo) * DrawUniform01(rng));
    }
    default:
      return std::clamp(d.a + d.b * StandardNormal(rng), d.clip_low, d.clip_high);
  }
}

double DistributionCdf(const Distribution& d, double x) {
  switch (d.kind) {
    case DistKind::kUniform:
      if (d.b == d.a) return x < d.a ? 0 : 1;
      return std::clamp((x - d.a) / (d.b - d.a), 0.0, 1.0);
    case DistKind::kLogUniform:
      if (x <= 0) return 0;
      if (d.b == d.a) return x < d.a ? 0 : 1;
      return std::clamp((std::log(x) - std::log(d.a)) / (std::log(d.b) - std::log(d.a)), 0.0, 1.0);
    default:
      if (x < d.clip_low) return 0;
      if (x >= d.clip_high) return 1;
      return 0.5 * std::erfc(-(x - d.a) / (d.b * M_SQRT2));
  }
}

double DistributionLow(const Distribution& d) {
  return d.kind == DistKind::kNormal ? d.clip_low : d.a;
}
double DistributionHigh(const Distribution& d) {
  return d.kind == DistKind::kNormal ? d.clip_high : d.b;
}

Distribution ReadDistribution(const std::string& source, const YAML::Node& node,
                              const std::string& key) {
  if (!node.IsMap()) {
    Fail(source, node,
         key +
             " must be a distribution: {uniform: [low, high]}, {log_uniform: [low, high]} or "
             "{normal: [mean, std], clip: [low, high]}");
  }
  Distribution d;
  bool kind = false, clip = false;
  for (auto it = node.begin(); it != node.end(); ++it) {
    const std::string k = it->first.Scalar();
    const std::string where = key + "." + k;
    if (k == "uniform" || k == "log_uniform" || k == "normal") {
      if (kind) Fail(source, it->first, key + ": exactly one of uniform, log_uniform, normal");
      kind = true;
      d.kind = k == "uniform"  ? DistKind::kUniform
               : k == "normal" ? DistKind::kNormal
                               : DistKind::kLogUniform;
      Pair(source, it->second, where, &d.a, &d.b);
      if (d.kind == DistKind::kNormal) {
        if (!(d.b > 0)) Fail(source, it->second, where + ": the standard deviation must be > 0");
      } else if (!(d.a <= d.b)) {
        Fail(source, it->second, where + ": low must be <= high");
      }
      if (d.kind == DistKind::kLogUniform && !(d.a > 0)) {
        Fail(source, it->second, where + ": low must be > 0");
      }
    } else if (k == "clip") {
      clip = true;
      Pair(source, it->second, where, &d.clip_low, &d.clip_high);
      if (!(d.clip_low <= d.clip_high)) Fail(source, it->second, where + ": low must be <= high");
    } else {
      Fail(source, it->first, "unknown key '" + where + "'");
    }
  }
  if (!kind) Fail(source, node, key + ": needs one of uniform, log_uniform, normal");
  if (clip && d.kind != DistKind::kNormal) {
    Fail(source, node, key + ": clip is for the normal distribution");
  }
  return d;
}

std::string WriteDistribution(const Distribution& d) {
  const char* kind = d.kind == DistKind::kUniform  ? "uniform"
                     : d.kind == DistKind::kNormal ? "normal"
                                                   : "log_uniform";
  std::string out =
      std::string("{") + kind + ": [" + FormatDouble(d.a) + ", " + FormatDouble(d.b) + "]";
  if (d.kind == DistKind::kNormal && (std::isfinite(d.clip_low) || std::isfinite(d.clip_high))) {
    out += ", clip: [" + FormatDouble(d.clip_low) + ", " + FormatDouble(d.clip_high) + "]";
  }
  return out + "}";
}

}  // namespace armenv::model
