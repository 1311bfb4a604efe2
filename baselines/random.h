// A small seeded random generator for the baselines' noise models. SplitMix64 (Steele et al.
// 2014) with Box-Muller normals: its output is fixed by the arithmetic below, unlike the
// std:: distributions, which differ between standard libraries, so a seed gives the same noise
// everywhere. Each noise stream is keyed by what it belongs to (seed, track, frame...), never by
// the thread that draws it.
#pragma once

#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <utility>

namespace lt3d {

class SplitMix64 {
 public:
  explicit SplitMix64(uint64_t seed) : state_(seed) {}
  // A generator keyed by several values (e.g. seed, frame, point): each key is hashed into the
  // state, so keys differing in a few bits still give unrelated streams.
  static SplitMix64 Keyed(std::initializer_list<uint64_t> keys) {
    uint64_t state = 0x6A09E667F3BCC908ull;
    for (const uint64_t key : keys) state = Mix(state ^ Mix(key + 0x9E3779B97F4A7C15ull));
    return SplitMix64(state);
  }

  uint64_t Next() { return Mix(state_ += 0x9E3779B97F4A7C15ull); }
  // Uniform in (0, 1).
  double Uniform() {
    return (static_cast<double>(Next() >> 11) + 0.5) * (1.0 / 9007199254740992.0);
  }
  // Two independent standard normals.
  std::pair<double, double> Normal2() {
    constexpr double kTwoPi = 6.283185307179586476925;
    const double r = std::sqrt(-2.0 * std::log(Uniform()));
    const double a = kTwoPi * Uniform();
    return {r * std::cos(a), r * std::sin(a)};
  }

 private:
  // SplitMix64's finaliser: a bijective 64-bit hash.
  static uint64_t Mix(uint64_t z) {
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }

  uint64_t state_;
};

}  // namespace lt3d
