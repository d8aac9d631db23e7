#pragma once
// A counter-based generator: each number is a pure function of (seed, stream, counter), so a
// frame's noise is the same on any device and in any order of evaluation. SplitMix64's finalizer
// mixes the key; Box-Muller turns two uniforms into a normal.
#include <cmath>
#include <cstdint>

#include "collide/hd.hpp"

namespace collide {

COLLIDE_HD_INLINE uint64_t mix64(uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

COLLIDE_HD_INLINE uint64_t random_bits(uint64_t seed, uint64_t stream, uint64_t counter) {
  return mix64(seed ^ mix64(stream ^ mix64(counter)));
}

/// Uniform in (0, 1]: never 0, so that log() in normal() is finite.
COLLIDE_HD_INLINE double uniform(uint64_t seed, uint64_t stream, uint64_t counter) {
  return double((random_bits(seed, stream, counter) >> 11) + 1) * 0x1.0p-53;
}

/// Standard normal; `counter` and counter + 1 of the stream are consumed.
COLLIDE_HD_INLINE double normal(uint64_t seed, uint64_t stream, uint64_t counter) {
  const double u1 = uniform(seed, stream, counter), u2 = uniform(seed, stream, counter + 1);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

}  // namespace collide
