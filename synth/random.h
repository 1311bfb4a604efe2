// Seeded random numbers for the synthetic scenes. SplitMix64 is used instead of <random>'s
// distributions because those are implementation-defined: the same seed must give the same scene
// with any standard library. Streams for independent work items (one per track, per frame pair)
// are derived from (seed, salt, index) so results never depend on thread scheduling.
#pragma once

#include <cstdint>

namespace lt3d::synth {

// One SplitMix64 step: a strong 64-bit mix of `x` (also used as a stateless hash).
inline uint64_t Mix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// A hash of a seed and two integers, for deriving independent streams.
inline uint64_t DeriveSeed(uint64_t seed, uint64_t salt, uint64_t index = 0) {
  return Mix64(Mix64(Mix64(seed) ^ salt) ^ index);
}

class Rng {
 public:
  explicit Rng(uint64_t seed) : state_(seed) {}

  uint64_t Next() {
    state_ += 0x9e3779b97f4a7c15ULL;
    uint64_t z = state_;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  // Uniform in [0, 1) with 53 random bits.
  double Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // Uniform integer in [lo, hi] (inclusive); the modulo bias is below 2^-40 for the ranges used.
  int UniformInt(int lo, int hi) {
    const uint64_t span = static_cast<uint64_t>(hi - lo) + 1;
    return lo + static_cast<int>(Next() % span);
  }
  // -1 or +1 with equal probability.
  double Sign() { return (Next() >> 63) ? 1.0 : -1.0; }

 private:
  uint64_t state_;
};

}  // namespace lt3d::synth
