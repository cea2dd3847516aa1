// Uniform draws from an env's RNG stream, the same on every platform (Env, the reach task).
#pragma once

#include <cstdint>
#include <random>

namespace armenv::sim {

// (rng) => uniform double in [0, 1): the top 53 bits of one draw
inline double Uniform01(std::mt19937_64* rng) {
  return static_cast<double>((*rng)() >> 11) * 0x1.0p-53;
}

// (rng, lo, hi) => uniform double in [lo, hi)
inline double Uniform(std::mt19937_64* rng, double lo, double hi) {
  return lo + (hi - lo) * Uniform01(rng);
}

}  // namespace armenv::sim
