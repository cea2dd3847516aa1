// The distributions of randomisation, shared by the env's per-episode draws (env/sim randomize.h)
// and the spec-level draws of `armenv model draw` (spec_draw.h): uniform, log-uniform and a
// normal with optional clipping, drawn from a std::mt19937_64 the same way on every platform.
//
// YAML form: {uniform: [low, high]} | {log_uniform: [low, high]} (0 < low) |
// {normal: [mean, std], clip: [low, high]} (std > 0; clip optional, the draw is clamped into it).
#pragma once

#include <limits>
#include <random>
#include <string>
#include <vector>

namespace YAML {
class Node;
}

namespace armenv::model {

enum class DistKind { kUniform, kLogUniform, kNormal };

struct Distribution {
  DistKind kind = DistKind::kUniform;
  double a = 0, b = 0;  // uniform, log-uniform: [low, high]; normal: mean, standard deviation
  double clip_low = -std::numeric_limits<double>::infinity();  // normal: clamp the draw into
  double clip_high = std::numeric_limits<double>::infinity();  // [clip_low, clip_high]
};

// (rng) => uniform in [0, 1): the top 53 bits of one draw (as env/sim's random.h)
inline double DrawUniform01(std::mt19937_64* rng) {
  return static_cast<double>((*rng)() >> 11) * 0x1.0p-53;
}
// (rng) => a standard normal draw (Box-Muller, the cosine branch; two uniforms)
double StandardNormal(std::mt19937_64* rng);
// (distribution, rng) => one draw (uniform: low + (high - low) u; log-uniform: exp of a uniform
// in [ln low, ln high); normal: mean + std z, then clamped)
double Draw(const Distribution& dist, std::mt19937_64* rng);
// (distribution, x) => P(draw <= x) (the clipped normal has atoms at its clip bounds)
double DistributionCdf(const Distribution& dist, double x);
// (distribution) => the support's bounds (+-inf for an unclipped normal)
double DistributionLow(const Distribution& dist);
double DistributionHigh(const Distribution& dist);

// (source, node, key for messages) => the distribution; throws std::invalid_argument
// "source:line: key...: message"
Distribution ReadDistribution(const std::string& source, const YAML::Node& node,
                              const std::string& key);
// (distribution) => its YAML flow form, read back to the same numbers
std::string WriteDistribution(const Distribution& dist);

// How a draw changes a nominal value: scale (nominal * draw), offset (nominal + draw) or value
// (the draw itself). The env's randomize entries and the spec draws both use it.
enum class DrawOp { kScale, kOffset, kValue };
// (op) => "scale", "offset" or "value"
const char* DrawOpName(DrawOp op);
// (op, nominal, draw) => the drawn quantity
double ApplyDraw(DrawOp op, double nominal, double draw);

// One draw entry's body, as both files write it:
//   {scale|offset|value: DISTRIBUTION, NAMES_KEY: [name, ...], shared: true|false}
struct DrawEntryBody {
  DrawOp op = DrawOp::kScale;
  Distribution dist;
  std::vector<std::string> names;  // empty = all elements
  bool shared = false;             // one draw for every element
};
// (source, the entry's node, its key path for messages ("randomize.mass"), the key of its name
// list ("bodies", "joints", "links"; "" = none), which ops it takes, the entry's own key for the
// op message) => the body; throws std::invalid_argument "source:line: where...: message" on a
// key that is unknown, an op it does not take, no op or two, a bad distribution, an empty list,
// a name given twice, or a shared flag that is not true or false
struct DrawOpsAllowed {
  bool scale = true, offset = true, value = true;
};
DrawEntryBody ReadDrawEntry(const std::string& source, const YAML::Node& node,
                            const std::string& where, const std::string& names_key,
                            DrawOpsAllowed allowed, const std::string& owner);

// YAML field readers with the one error form "source:line: message" (std::invalid_argument)
[[noreturn]] void YamlFail(const std::string& source, const YAML::Node& node,
                           const std::string& message);
// (source, node, key) => a finite number, else "KEY must be a finite number"
double YamlNumber(const std::string& source, const YAML::Node& node, const std::string& key);

}  // namespace armenv::model
