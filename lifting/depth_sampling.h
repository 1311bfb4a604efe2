// Depth at sub-pixel positions of a planar z-depth map (protocols.md, "Lifting 2D tracks to 3D").
//
// Conventions: pixel coordinates follow OpenCV (the centre of the top-left pixel is (0, 0)), so
// pixel (x, y) covers [x - 0.5, x + 0.5) x [y - 0.5, y + 0.5) and a position is inside the map
// when -0.5 <= u < W - 0.5 and -0.5 <= v < H - 0.5. Depth is metres along the optical axis.
//
// Invalid depth: a pixel whose depth is 0, negative, NaN, infinite or beyond
// DepthSampleOptions::max_depth_m never contributes, and neither does a pixel outside the map.
// A position outside the map, or one where no valid pixel is usable, has no depth: the result
// says so (DepthSample::z is empty), it is never reported as z = 0.
//
// Modes:
// - bilinear: the 4 pixels around the position weighted by the usual bilinear weights,
//   renormalised over the valid ones; pixels of weight 0 do not count, so a position exactly on
//   the centre of an invalid pixel has no depth.
// - nearest: the pixel containing the position (halves round up); when it is invalid, the valid
//   pixel whose centre is nearest the position among those within 1 px of it (ties: the first in
//   row-major order).
// - edge-aware: bilinear unless the valid pixels of the 4 around the position straddle a depth
//   discontinuity (max / min > edge_ratio or max - min > edge_range_m); then the depth of the one
//   closest to the depth the track had before (`previous_z`), or the nearest-mode depth when the
//   track has no previous depth. Blending across a boundary yields a depth that belongs to neither
//   surface (the seed paper's supplementary shows lifting errors concentrate there). On the real
//   LSFOdyssey sample (lifting/lsfodyssey_lift_test.cc) the share of visible points lifted more
//   than 50 cm off is 9.1% bilinear, 3.0% nearest, 0.3% edge-aware (any edge_ratio in 1.02-1.2).
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>

#include <opencv2/core.hpp>

namespace lt3d {

enum class Interp { kBilinear, kNearest, kEdgeAware };

// "bilinear", "nearest" or "edge-aware"; InvalidArgument naming the accepted values otherwise.
Interp ParseInterp(const std::string& name);
// The name ParseInterp accepts for `interp`.
std::string InterpName(Interp interp);

struct DepthSampleOptions {
  Interp interp = Interp::kBilinear;
  // Pixels deeper than this are invalid (the largest float by default: no range limit, but
  // infinities are still invalid).
  float max_depth_m = std::numeric_limits<float>::max();
  // Edge-aware discontinuity test over the valid pixels around the position. The ratio catches
  // boundaries at any distance; the range (off by default) adds an absolute bound for near scenes.
  float edge_ratio = 1.1f;
  float edge_range_m = std::numeric_limits<float>::max();

  // Empty when valid, else what is wrong.
  std::string Validate() const;
};

// A non-owning view of a CV_32FC1 depth map.
struct DepthView {
  const float* data = nullptr;
  int width = 0, height = 0;
  size_t stride = 0;  // elements between the starts of consecutive rows

  // InvalidArgument unless `depth` is a non-empty CV_32FC1 matrix; `depth` must outlive the view.
  static DepthView FromMat(const cv::Mat& depth);
  float At(int x, int y) const { return data[static_cast<size_t>(y) * stride + x]; }
};

struct DepthSample {
  std::optional<float> z;         // empty: no valid depth at this position
  bool at_discontinuity = false;  // edge-aware only: the 4 pixels straddle a depth boundary
};

// Depth at (u, v). `previous_z` is used by the edge-aware mode only.
DepthSample SampleDepth(const DepthView& depth,
                        float u,
                        float v,
                        const DepthSampleOptions& options,
                        std::optional<float> previous_z = std::nullopt);

// SampleDepth over n positions uv[2k], uv[2k+1]. previous_z: n values (NaN = none) or null.
// Writes z_out[k] (NaN where there is no depth) and has_depth_out[k] (1 where there is).
// at_discontinuity_out may be null. Single-threaded: callers parallelise over blocks.
void SampleDepths(const DepthView& depth,
                  const float* uv,
                  size_t n,
                  const DepthSampleOptions& options,
                  const float* previous_z,
                  float* z_out,
                  uint8_t* has_depth_out,
                  uint8_t* at_discontinuity_out);

// Which implementation a kernel with a SIMD path runs: kAuto picks AVX2 where core/simd.h's
// ActiveLevel() says so (the CPU has it, checked at run time, and LT3D_SIMD is not sse2; the
// shipped build targets baseline x86-64); kScalar and kAvx2 force one, for tests that compare them.
enum class KernelPath { kAuto, kScalar, kAvx2 };

// Whether `path` can run on this CPU (kAuto and kScalar always can).
bool KernelPathAvailable(KernelPath path);

// Whether `path` runs the AVX2 kernel (kAvx2, or kAuto at the AVX2 level).
bool RunsAvx2(KernelPath path);

// The bilinear mode of SampleDepths: z_out[k] for uv[2k], uv[2k+1], NaN where there is no
// depth. The AVX2 path samples 8 positions at a time and gives the scalar path's bits.
void SampleBilinear(const DepthView& depth,
                    const float* uv,
                    size_t n,
                    float max_depth_m,
                    float* z_out,
                    KernelPath path = KernelPath::kAuto);

}  // namespace lt3d
