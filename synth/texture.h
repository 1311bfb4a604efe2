// Procedural surface textures of the synthetic scenes. A texture is a deterministic function of a
// point in the surface's own frame (object coordinates before deformation, or world coordinates
// for the ground and walls), so it moves and stretches with its object and a 2D feature tracker
// sees the same pattern from frame to frame. Colours are linear RGB in [0, 1].
//
// Every pattern is band-limited by the pixel footprint (metres per pixel at the surface): octaves
// and edges finer than about two pixels fade to their mean, so far and grazing surfaces do not
// alias into noise that flickers between frames.
#pragma once

#include <cstdint>

#include <Eigen/Core>

#include "synth/random.h"

namespace lt3d::synth {

enum class Pattern { kNoise, kChecker, kStripes };

struct Texture {
  Pattern pattern = Pattern::kNoise;
  Eigen::Vector3d colour_a = Eigen::Vector3d::Constant(0.2);
  Eigen::Vector3d colour_b = Eigen::Vector3d::Constant(0.8);
  double frequency = 4.0;        // checker cells / stripes per metre
  double noise_frequency = 6.0;  // base octave of the multi-scale value noise, per metre
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();             // pattern phase, metres
  Eigen::Vector3d stripe_direction = Eigen::Vector3d::UnitX();  // unit
  bool planar = false;  // checker over (x, y) only: for planes whose points have z = 0
  uint64_t noise_seed = 0;

  // A random texture with two contrasting colours (value differing by at least 0.35).
  static Texture Random(Rng& rng, bool planar);

  // Albedo at surface point `x_in_surface`, seen with a pixel footprint of `footprint_m`.
  Eigen::Vector3d Albedo(const Eigen::Vector3d& x_in_surface, double footprint_m) const;
};

// Multi-octave value noise in [0, 1] at `p` (lattice units), keeping octaves whose period is
// above about two footprints (`footprint` in the same lattice units).
double FractalNoise(const Eigen::Vector3d& p, double footprint, uint64_t seed);

}  // namespace lt3d::synth
