// Arms drawn from a spec (`armenv model draw`): distributions on DH lengths, shape sizes and
// densities, applied to a RobotSpec, so that every drawn arm goes through the same spec ->
// inertia -> URDF -> MJCF pipeline as the spec itself and its mass, centre of mass and inertia
// are those of its shapes (LinkMassProperties).
//
//   dh_a: {scale: {uniform: [0.95, 1.05]}, joints: [link_01_link_02]}   # per joint, m
//   dh_d: {offset: {normal: [0, 0.01], clip: [-0.02, 0.02]}}            # per joint, m
//   shape_size: {scale: {uniform: [0.9, 1.1]}, links: [link_02]}         # per link: every
//                                     # dimension of each primitive (radius, height, box edges)
//   density: {scale: {log_uniform: [0.8, 1.25]}}                        # per link; a shape
//                                     # given by mass has its mass scaled instead
//
// Operations and distributions as in the env's randomize section (mjcf/model/distribution.h):
// `scale`, `offset` or `value`, one per entry; `joints` / `links` select elements (default all:
// every joint, every link with a primitive shape), `shared: true` draws one value for all. The
// draws come from a std::mt19937_64 seeded with the given seed, entries in the order above,
// elements in spec order. A drawn length, size or density must stay > 0 (a DH length may be 0
// only when its nominal value is), else the draw is refused with the element's name.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "mjcf/model/distribution.h"
#include "mjcf/model/spec.h"

namespace armenv::model {

enum class SpecDrawTarget { kDhA, kDhD, kShapeSize, kDensity };
using SpecDrawOp = DrawOp;  // scale, offset or value (distribution.h)

struct SpecDrawEntry {
  SpecDrawTarget target = SpecDrawTarget::kDhA;
  SpecDrawOp op = SpecDrawOp::kScale;
  Distribution dist;
  std::vector<std::string> names;  // joints or links; empty = all
  bool shared = false;
  int line = 0;
};

struct SpecDraws {
  std::string source;
  std::vector<SpecDrawEntry> entries;  // in target order
};

// (YAML text, source) => the entries; throws std::invalid_argument "source:line: key: message"
[[nodiscard]] SpecDraws ParseSpecDraws(const std::string& text, const std::string& source);
[[nodiscard]] SpecDraws LoadSpecDrawsFile(const std::string& path);

// one drawn number: what it is ("joints[1].dh.a", "links[2].shapes[0].size_scale",
// "links[2].shapes[0].density") and its value
using DrawnValue = std::pair<std::string, double>;

// (spec, draws, seed, drawn or null) => the drawn spec (same names and structure); throws
// std::invalid_argument naming the entry's line and the element for an unknown joint or link or
// a drawn value that is not > 0
[[nodiscard]] RobotSpec DrawSpec(const RobotSpec& spec, const SpecDraws& draws, uint64_t seed,
                                 std::vector<DrawnValue>* drawn = nullptr);

}  // namespace armenv::model
