#include "synth/texture.h"

#include <algorithm>
#include <cmath>

namespace lt3d::synth {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kOctaves = 5;
constexpr double kLacunarity = 2.13;  // not 2, so octave lattices never line up
constexpr double kGain = 0.55;

// Weight of a pattern component with `cycles_per_pixel` cycles per pixel: 1 up to a quarter,
// 0 from a half (the Nyquist limit) on.
double LodWeight(double cycles_per_pixel) {
  return std::clamp((0.5 - cycles_per_pixel) / 0.25, 0.0, 1.0);
}

double LatticeValue(int64_t ix, int64_t iy, int64_t iz, uint64_t seed) {
  const uint64_t h = Mix64(seed ^ (static_cast<uint64_t>(ix) * 0x9e3779b97f4a7c15ULL) ^
                           (static_cast<uint64_t>(iy) * 0xc2b2ae3d27d4eb4fULL) ^
                           (static_cast<uint64_t>(iz) * 0x165667b19e3779f9ULL));
  return static_cast<double>(h >> 11) * 0x1.0p-53;
}

double SmoothStep(double x) { return x * x * (3.0 - 2.0 * x); }

// Trilinearly interpolated lattice noise in [0, 1] with smoothstep weights.
double ValueNoise(const Eigen::Vector3d& p, uint64_t seed) {
  const double fx = std::floor(p.x()), fy = std::floor(p.y()), fz = std::floor(p.z());
  const auto ix = static_cast<int64_t>(fx), iy = static_cast<int64_t>(fy),
             iz = static_cast<int64_t>(fz);
  const double wx = SmoothStep(p.x() - fx), wy = SmoothStep(p.y() - fy),
               wz = SmoothStep(p.z() - fz);
  double c[2][2];
  for (int dz = 0; dz < 2; ++dz) {
    for (int dy = 0; dy < 2; ++dy) {
      const double v0 = LatticeValue(ix, iy + dy, iz + dz, seed);
      const double v1 = LatticeValue(ix + 1, iy + dy, iz + dz, seed);
      c[dz][dy] = v0 + wx * (v1 - v0);
    }
  }
  const double c0 = c[0][0] + wy * (c[0][1] - c[0][0]);
  const double c1 = c[1][0] + wy * (c[1][1] - c[1][0]);
  return c0 + wz * (c1 - c0);
}

Eigen::Vector3d HsvToRgb(double h, double s, double v) {
  h = (h - std::floor(h)) * 6.0;
  const int sector = std::min(static_cast<int>(h), 5);
  const double f = h - sector;
  const double p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
  switch (sector) {
    case 0:
      return {v, t, p};
    case 1:
      return {q, v, p};
    case 2:
      return {p, v, t};
    case 3:
      return {p, q, v};
    case 4:
      return {t, p, v};
    default:
      return {v, p, q};
  }
}

}  // namespace

double FractalNoise(const Eigen::Vector3d& p, double footprint, uint64_t seed) {
  double sum = 0, norm = 0, frequency = 1, amplitude = 1;
  for (int k = 0; k < kOctaves; ++k) {
    const double w = LodWeight(footprint * frequency);
    double value = 0.5;
    if (w > 0) {
      const Eigen::Vector3d shift(17.31 * k, 9.13 * k, 3.77 * k);
      const double n = ValueNoise(p * frequency + shift, seed + 0x632be59bd9b4e019ULL * k);
      value = 0.5 + w * (n - 0.5);
    }
    sum += amplitude * value;
    norm += amplitude;
    frequency *= kLacunarity;
    amplitude *= kGain;
  }
  return sum / norm;
}

Texture Texture::Random(Rng& rng, bool planar) {
  Texture tex;
  tex.pattern = static_cast<Pattern>(rng.UniformInt(0, 2));
  const double hue = rng.Uniform();
  const double value_a = rng.Uniform(0.1, 0.4);
  const double value_b = rng.Uniform(value_a + 0.35, std::min(1.0, value_a + 0.75));
  tex.colour_a = HsvToRgb(hue, rng.Uniform(0.45, 0.95), value_a);
  tex.colour_b = HsvToRgb(hue + rng.Uniform(0.08, 0.5), rng.Uniform(0.3, 0.9), value_b);
  if (rng.Uniform() < 0.5) std::swap(tex.colour_a, tex.colour_b);
  tex.frequency = rng.Uniform(2.0, 6.0);
  tex.noise_frequency = rng.Uniform(4.0, 10.0);
  tex.offset = Eigen::Vector3d(rng.Uniform(0, 10), rng.Uniform(0, 10), rng.Uniform(0, 10));
  Eigen::Vector3d dir;
  do {
    dir = Eigen::Vector3d(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1));
  } while (dir.squaredNorm() > 1 || dir.squaredNorm() < 1e-4);
  tex.stripe_direction = dir.normalized();
  tex.planar = planar;
  tex.noise_seed = rng.Next();
  return tex;
}

Eigen::Vector3d Texture::Albedo(const Eigen::Vector3d& x_in_surface, double footprint_m) const {
  const Eigen::Vector3d x = x_in_surface + offset;
  double n = FractalNoise(x * noise_frequency, footprint_m * noise_frequency, noise_seed);
  // Averaging octaves pulls the noise toward 0.5; stretch it back to a usable contrast.
  n = std::clamp(0.5 + 1.8 * (n - 0.5), 0.0, 1.0);
  double mix = n;
  if (pattern == Pattern::kChecker) {
    const Eigen::Vector3d q = x * frequency;  // one cell per unit of q
    double s = std::sin(kPi * q.x()) * std::sin(kPi * q.y());
    if (!planar) s *= std::sin(kPi * q.z());
    // s has slope ~pi per cell at an edge: scaling by 1 / (pi * cells per pixel) makes each edge
    // about one pixel wide.
    const double sharpness = 1.0 / std::max(kPi * footprint_m * frequency, 1e-9);
    const double c =
        std::clamp(s * sharpness, -1.0, 1.0) * LodWeight(0.5 * footprint_m * frequency);
    mix = 0.5 + 0.35 * c + 0.3 * (n - 0.5);
  } else if (pattern == Pattern::kStripes) {
    // Noise bends the stripes so no two places along a stripe look alike.
    const double phase = 2 * kPi * (frequency * x.dot(stripe_direction) + 0.8 * (n - 0.5));
    const double c =
        std::clamp(1.5 * std::sin(phase), -1.0, 1.0) * LodWeight(footprint_m * frequency);
    mix = 0.5 + 0.35 * c + 0.3 * (n - 0.5);
  }
  mix = std::clamp(mix, 0.0, 1.0);
  return colour_a + mix * (colour_b - colour_a);
}

}  // namespace lt3d::synth
