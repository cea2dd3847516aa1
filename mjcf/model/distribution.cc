#include "mjcf/model/distribution.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "base/io/text_io.h"

namespace armenv::model {

namespace {

// [a, b] of two finite numbers
void Pair(const std::string& source, const YAML::Node& node, const std::string& key, double* a,
          double* b) {
  if (!node.IsSequence() || node.size() != 2) YamlFail(source, node, key + " must be [a, b]");
  *a = YamlNumber(source, node[0], key);
  *b = YamlNumber(source, node[1], key);
}

}  // namespace

void YamlFail(const std::string& source, const YAML::Node& node, const std::string& message) {
  throw std::invalid_argument(source + ":" + std::to_string(node.Mark().line + 1) + ": " + message);
}

double YamlNumber(const std::string& source, const YAML::Node& node, const std::string& key) {
  double v = 0;
  if (!node.IsScalar() || !ParseDouble(node.Scalar(), &v) || !std::isfinite(v)) {
    YamlFail(source, node, key + " must be a finite number");
  }
  return v;
}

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
    YamlFail(source, node,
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
      if (kind) YamlFail(source, it->first, key + ": exactly one of uniform, log_uniform, normal");
      kind = true;
      d.kind = k == "uniform"  ? DistKind::kUniform
               : k == "normal" ? DistKind::kNormal
                               : DistKind::kLogUniform;
      Pair(source, it->second, where, &d.a, &d.b);
      if (d.kind == DistKind::kNormal) {
        if (!(d.b > 0))
          YamlFail(source, it->second, where + ": the standard deviation must be > 0");
      } else if (!(d.a <= d.b)) {
        YamlFail(source, it->second, where + ": low must be <= high");
      }
      if (d.kind == DistKind::kLogUniform && !(d.a > 0)) {
        YamlFail(source, it->second, where + ": low must be > 0");
      }
    } else if (k == "clip") {
      clip = true;
      Pair(source, it->second, where, &d.clip_low, &d.clip_high);
      if (!(d.clip_low <= d.clip_high))
        YamlFail(source, it->second, where + ": low must be <= high");
    } else {
      YamlFail(source, it->first, "unknown key '" + where + "'");
    }
  }
  if (!kind) YamlFail(source, node, key + ": needs one of uniform, log_uniform, normal");
  if (clip && d.kind != DistKind::kNormal) {
    YamlFail(source, node, key + ": clip is for the normal distribution");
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

const char* DrawOpName(DrawOp op) {
  return op == DrawOp::kScale ? "scale" : op == DrawOp::kOffset ? "offset" : "value";
}

double ApplyDraw(DrawOp op, double nominal, double draw) {
  switch (op) {
    case DrawOp::kScale:
      return nominal * draw;
    case DrawOp::kOffset:
      return nominal + draw;
    default:
      return draw;
  }
}

DrawEntryBody ReadDrawEntry(const std::string& source, const YAML::Node& node,
                            const std::string& where, const std::string& names_key,
                            DrawOpsAllowed allowed, const std::string& owner) {
  if (!node.IsMap()) YamlFail(source, node, where + " must be a map");
  DrawEntryBody e;
  int ops = 0;
  for (auto k = node.begin(); k != node.end(); ++k) {
    const std::string sub = k->first.Scalar();
    const std::string at = where + "." + sub;
    if (sub == "scale" || sub == "offset" || sub == "value") {
      ++ops;
      e.op = sub == "scale" ? DrawOp::kScale : sub == "offset" ? DrawOp::kOffset : DrawOp::kValue;
      const bool ok = (e.op == DrawOp::kScale && allowed.scale) ||
                      (e.op == DrawOp::kOffset && allowed.offset) ||
                      (e.op == DrawOp::kValue && allowed.value);
      if (!ok) {
        std::string takes;
        if (allowed.scale) takes += " scale";
        if (allowed.offset) takes += " offset";
        if (allowed.value) takes += " value";
        YamlFail(source, k->first,
                 at + ": not an operation of " + owner + " (it takes" + takes + ")");
      }
      e.dist = ReadDistribution(source, k->second, at);
    } else if (!names_key.empty() && sub == names_key) {
      const YAML::Node list = k->second;
      if (!list.IsSequence() || list.size() == 0) {
        YamlFail(source, list, at + " must be a non-empty list of names");
      }
      for (const auto& n : list) {
        if (!n.IsScalar()) YamlFail(source, n, at + " must be a list of names");
        if (std::find(e.names.begin(), e.names.end(), n.Scalar()) != e.names.end()) {
          YamlFail(source, n, at + ": '" + n.Scalar() + "' given twice");
        }
        e.names.push_back(n.Scalar());
      }
    } else if (sub == "shared") {
      const std::string s = k->second.IsScalar() ? k->second.Scalar() : "";
      if (s != "true" && s != "false") YamlFail(source, k->second, at + " must be true or false");
      e.shared = s == "true";
    } else {
      YamlFail(source, k->first, "unknown key '" + at + "'");
    }
  }
  if (ops != 1) YamlFail(source, node, where + ": exactly one of scale, offset, value");
  return e;
}

}  // namespace armenv::model
