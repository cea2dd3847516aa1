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

}  // namespace armenv::model
