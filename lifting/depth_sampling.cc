#include "lifting/depth_sampling.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>

#include <fmt/format.h>

#include "core/error.h"
#include "core/simd.h"

#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace lt3d {

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// floor(x) for x >= -1 without a libm call: the truncation of x + 1 is floor(x) + 1, or one more
// when x + 1 rounds up to the next integer, which the comparison undoes.
inline int FloorFromMinusOne(float x) {
  int f = static_cast<int>(x + 1.0f) - 1;
  return f - (static_cast<float>(f) > x);
}

inline bool InMap(const DepthView& d, float u, float v) {
  // Written so that NaN coordinates fail.
  return u >= -0.5f && v >= -0.5f && u < d.width - 0.5f && v < d.height - 0.5f;
}

// NaN fails both comparisons and a finite max_depth_m excludes +inf.
inline bool ValidDepth(float z, float max_depth_m) { return z > 0.0f && z <= max_depth_m; }

// The 4 pixels around (u, v), with bilinear weights; pixels outside the map get weight 0 and
// clamped (in-bounds) indices so the loads are safe.
struct Corners {
  float z[4];
  float w[4];
  bool in_map[4];
};

inline Corners GatherCorners(const DepthView& d, float u, float v) {
  const int x0 = FloorFromMinusOne(u);
  const int y0 = FloorFromMinusOne(v);
  const float ax = u - static_cast<float>(x0);
  const float ay = v - static_cast<float>(y0);
  const bool x0_in = x0 >= 0, x1_in = x0 + 1 < d.width;
  const bool y0_in = y0 >= 0, y1_in = y0 + 1 < d.height;
  const int xa = x0_in ? x0 : 0, xb = x1_in ? x0 + 1 : d.width - 1;
  const float* row0 = d.data + static_cast<size_t>(y0_in ? y0 : 0) * d.stride;
  const float* row1 = d.data + static_cast<size_t>(y1_in ? y0 + 1 : d.height - 1) * d.stride;
  Corners c;
  c.z[0] = row0[xa];
  c.z[1] = row0[xb];
  c.z[2] = row1[xa];
  c.z[3] = row1[xb];
  c.in_map[0] = x0_in && y0_in;
  c.in_map[1] = x1_in && y0_in;
  c.in_map[2] = x0_in && y1_in;
  c.in_map[3] = x1_in && y1_in;
  c.w[0] = (1.0f - ax) * (1.0f - ay);
  c.w[1] = ax * (1.0f - ay);
  c.w[2] = (1.0f - ax) * ay;
  c.w[3] = ax * ay;
  return c;
}

// Bilinear blend over the valid, in-map corners of positive weight; NaN when there is none.
inline float BlendValid(const Corners& c, float max_depth_m) {
  float num = 0.0f, den = 0.0f;
  for (int k = 0; k < 4; ++k) {
    const bool use = c.in_map[k] && ValidDepth(c.z[k], max_depth_m);
    const float w = use ? c.w[k] : 0.0f;
    num += w * (use ? c.z[k] : 0.0f);
    den += w;
  }
  return den > 0.0f ? num / den : kNaN;
}

// Positions near the border or with invalid pixels around them: the full rules.
[[gnu::noinline]] float BilinearGeneral(const DepthView& d, float u, float v, float max_depth_m) {
  if (!InMap(d, u, v)) return kNaN;
  return BlendValid(GatherCorners(d, u, v), max_depth_m);
}

inline float Bilinear(const DepthView& d, float u, float v, float max_depth_m) {
  // Fast path for the common case, a cell inside the map (u, v >= 0, so truncation is floor)
  // with 4 valid pixels: the weights sum to 1, so there is nothing to renormalise. Written
  // without branches on the pixel values so that a rare invalid pixel costs one taken branch.
  if (u >= 0.0f && v >= 0.0f && u < d.width - 1.0f && v < d.height - 1.0f) {
    const int x0 = static_cast<int>(u), y0 = static_cast<int>(v);
    const float* row0 = d.data + static_cast<size_t>(y0) * d.stride + x0;
    const float* row1 = row0 + d.stride;
    const float z00 = row0[0], z10 = row0[1], z01 = row1[0], z11 = row1[1];
    const bool all_valid = ValidDepth(z00, max_depth_m) & ValidDepth(z10, max_depth_m) &
                           ValidDepth(z01, max_depth_m) & ValidDepth(z11, max_depth_m);
    if (all_valid) {
      const float ax = u - static_cast<float>(x0), ay = v - static_cast<float>(y0);
      const float top = z00 + ax * (z10 - z00), bottom = z01 + ax * (z11 - z01);
      return top + ay * (bottom - top);
    }
  }
  return BilinearGeneral(d, u, v, max_depth_m);
}

#if defined(__x86_64__)
// ValidDepth lane by lane.
__attribute__((target("avx2"))) inline __m256 ValidDepths(__m256 z, __m256 max_z) {
  return _mm256_and_ps(_mm256_cmp_ps(z, _mm256_setzero_ps(), _CMP_GT_OQ),
                       _mm256_cmp_ps(z, max_z, _CMP_LE_OQ));
}

// One corner of BlendValid lane by lane: num += w * z and den += w where the pixel is valid,
// + 0 elsewhere (as the scalar loop adds).
__attribute__((target("avx2"))) inline void BlendCorner(
    __m256 w, __m256 z, __m256 valid, __m256* num, __m256* den) {
  const __m256 w_used = _mm256_and_ps(w, valid);
  *num = _mm256_add_ps(*num, _mm256_mul_ps(w_used, _mm256_and_ps(z, valid)));
  *den = _mm256_add_ps(*den, w_used);
}

// (a[0], a[1], b[0], b[1]) from two unaligned pixel pairs.
__attribute__((target("avx2"))) inline __m128 LoadPairs(const float* a, const float* b) {
  int64_t lo, hi;
  std::memcpy(&lo, a, sizeof(lo));
  std::memcpy(&hi, b, sizeof(hi));
  return _mm_castsi128_ps(_mm_set_epi64x(hi, lo));
}

// Bilinear 8 positions at a time, without branches inside the fast region (u, v >= 0 and a cell
// inside the map): Bilinear's fast path and, for positions next to an invalid pixel,
// BlendValid, lane by lane with the same IEEE operations in the same order (no FMA), so the bits
// are the scalar loop's; positions outside the map have no depth, and those near its border
// take BilinearGeneral as there.
__attribute__((target("avx2"))) void BilinearAvx2(
    const DepthView& d, const float* uv, size_t n, float max_depth_m, float* z_out) {
  const __m256i deinterleave = _mm256_setr_epi32(0, 2, 4, 6, 1, 3, 5, 7);
  const __m256 zero = _mm256_setzero_ps(), max_z = _mm256_set1_ps(max_depth_m);
  const __m256 x_end = _mm256_set1_ps(d.width - 1.0f), y_end = _mm256_set1_ps(d.height - 1.0f);
  const __m256 minus_half = _mm256_set1_ps(-0.5f);
  const __m256 x_map_end = _mm256_set1_ps(d.width - 0.5f);
  const __m256 y_map_end = _mm256_set1_ps(d.height - 0.5f);
  const __m256i stride = _mm256_set1_epi32(static_cast<int>(d.stride));
  const float* row0 = d.data;
  const float* row1 = d.data + d.stride;
  size_t k = 0;
  for (; k + 8 <= n; k += 8) {
    // (u0 u1 u2 u3 v0 v1 v2 v3) and (u4 .. u7 v4 .. v7), then their halves.
    const __m256 a = _mm256_permutevar8x32_ps(_mm256_loadu_ps(uv + 2 * k), deinterleave);
    const __m256 b = _mm256_permutevar8x32_ps(_mm256_loadu_ps(uv + 2 * k + 8), deinterleave);
    const __m256 u = _mm256_permute2f128_ps(a, b, 0x20), v = _mm256_permute2f128_ps(a, b, 0x31);
    const __m256 in = _mm256_and_ps(
        _mm256_and_ps(_mm256_cmp_ps(u, zero, _CMP_GE_OQ), _mm256_cmp_ps(v, zero, _CMP_GE_OQ)),
        _mm256_and_ps(_mm256_cmp_ps(u, x_end, _CMP_LT_OQ), _mm256_cmp_ps(v, y_end, _CMP_LT_OQ)));
    const __m256i x0 = _mm256_cvttps_epi32(u), y0 = _mm256_cvttps_epi32(v);
    const __m256i index = _mm256_add_epi32(_mm256_mullo_epi32(y0, stride), x0);
    // Each position's two pixel pairs, (z00 z10) and (z01 z11), as 8-byte loads (AVX2's gathers
    // measured slower here); lanes outside the fast region read pixels (0, 0) to (1, 1).
    alignas(32) int32_t offset[8];
    _mm256_store_si256(reinterpret_cast<__m256i*>(offset),
                       _mm256_and_si256(index, _mm256_castps_si256(in)));
    __m128 pairs[2][4];
    for (int r = 0; r < 2; ++r) {
      const float* row = r == 0 ? row0 : row1;
      for (int q = 0; q < 4; ++q) {
        pairs[r][q] = LoadPairs(row + offset[2 * q], row + offset[2 * q + 1]);
      }
    }
    // pairs[r][q] = (left, right of position 2q, left, right of position 2q + 1).
    const __m256 top_a = _mm256_set_m128(pairs[0][2], pairs[0][0]);
    const __m256 top_b = _mm256_set_m128(pairs[0][3], pairs[0][1]);
    const __m256 bottom_a = _mm256_set_m128(pairs[1][2], pairs[1][0]);
    const __m256 bottom_b = _mm256_set_m128(pairs[1][3], pairs[1][1]);
    const __m256 z00 = _mm256_shuffle_ps(top_a, top_b, _MM_SHUFFLE(2, 0, 2, 0));
    const __m256 z10 = _mm256_shuffle_ps(top_a, top_b, _MM_SHUFFLE(3, 1, 3, 1));
    const __m256 z01 = _mm256_shuffle_ps(bottom_a, bottom_b, _MM_SHUFFLE(2, 0, 2, 0));
    const __m256 z11 = _mm256_shuffle_ps(bottom_a, bottom_b, _MM_SHUFFLE(3, 1, 3, 1));
    const __m256 valid00 = ValidDepths(z00, max_z), valid10 = ValidDepths(z10, max_z);
    const __m256 valid01 = ValidDepths(z01, max_z), valid11 = ValidDepths(z11, max_z);
    const __m256 all_valid =
        _mm256_and_ps(_mm256_and_ps(valid00, valid10), _mm256_and_ps(valid01, valid11));
    const __m256 ax = _mm256_sub_ps(u, _mm256_cvtepi32_ps(x0));
    const __m256 ay = _mm256_sub_ps(v, _mm256_cvtepi32_ps(y0));
    const __m256 top = _mm256_add_ps(z00, _mm256_mul_ps(ax, _mm256_sub_ps(z10, z00)));
    const __m256 bottom = _mm256_add_ps(z01, _mm256_mul_ps(ax, _mm256_sub_ps(z11, z01)));
    const __m256 interpolated = _mm256_add_ps(top, _mm256_mul_ps(ay, _mm256_sub_ps(bottom, top)));
    // Inside the fast region with an invalid pixel: BlendValid with every corner in the map
    // (there FloorFromMinusOne is the truncation, so the weights are GatherCorners').
    const __m256 one = _mm256_set1_ps(1.0f);
    const __m256 bx = _mm256_sub_ps(one, ax), by = _mm256_sub_ps(one, ay);
    __m256 num = zero, den = zero;
    BlendCorner(_mm256_mul_ps(bx, by), z00, valid00, &num, &den);
    BlendCorner(_mm256_mul_ps(ax, by), z10, valid10, &num, &den);
    BlendCorner(_mm256_mul_ps(bx, ay), z01, valid01, &num, &den);
    BlendCorner(_mm256_mul_ps(ax, ay), z11, valid11, &num, &den);
    const __m256 blended = _mm256_blendv_ps(_mm256_set1_ps(kNaN),
                                            _mm256_div_ps(num, den),
                                            _mm256_cmp_ps(den, zero, _CMP_GT_OQ));
    // Outside the map (or NaN, e.g. an occluded point's position in LiftTracks): no depth, as
    // InMap says; near the border inside the map: the scalar rules.
    const __m256 value = _mm256_blendv_ps(blended, interpolated, all_valid);
    _mm256_storeu_ps(z_out + k, _mm256_blendv_ps(_mm256_set1_ps(kNaN), value, in));
    const __m256 in_map = _mm256_and_ps(
        _mm256_and_ps(_mm256_cmp_ps(u, minus_half, _CMP_GE_OQ),
                      _mm256_cmp_ps(v, minus_half, _CMP_GE_OQ)),
        _mm256_and_ps(_mm256_cmp_ps(u, x_map_end, _CMP_LT_OQ),
                      _mm256_cmp_ps(v, y_map_end, _CMP_LT_OQ)));
    const unsigned border = _mm256_movemask_ps(_mm256_andnot_ps(in, in_map));
    for (unsigned slow = border; slow != 0; slow &= slow - 1) {
      const size_t j = k + __builtin_ctz(slow);
      z_out[j] = BilinearGeneral(d, uv[2 * j], uv[2 * j + 1], max_depth_m);
    }
  }
  for (; k < n; ++k) z_out[k] = Bilinear(d, uv[2 * k], uv[2 * k + 1], max_depth_m);
}
#endif

inline float Nearest(const DepthView& d, float u, float v, float max_depth_m) {
  if (!InMap(d, u, v)) return kNaN;
  // u + 0.5 >= 0 inside the map; the clamp guards u + 0.5 rounding up to the width.
  const int xr = std::min(static_cast<int>(u + 0.5f), d.width - 1);
  const int yr = std::min(static_cast<int>(v + 0.5f), d.height - 1);
  const float centre = d.At(xr, yr);
  if (ValidDepth(centre, max_depth_m)) return centre;
  // Every pixel centre within 1 px of (u, v) lies in the 3x3 block around the rounded pixel.
  float best = kNaN;
  float best_d2 = 2.0f;
  for (int dy = -1; dy <= 1; ++dy) {
    const int y = yr + dy;
    if (y < 0 || y >= d.height) continue;
    for (int dx = -1; dx <= 1; ++dx) {
      const int x = xr + dx;
      if (x < 0 || x >= d.width || (dx == 0 && dy == 0)) continue;
      const float z = d.At(x, y);
      if (!ValidDepth(z, max_depth_m)) continue;
      const float ex = static_cast<float>(x) - u, ey = static_cast<float>(y) - v;
      const float d2 = ex * ex + ey * ey;
      if (d2 <= 1.0f && d2 < best_d2) {
        best_d2 = d2;
        best = z;
      }
    }
  }
  return best;
}

inline float EdgeAware(const DepthView& d,
                       float u,
                       float v,
                       const DepthSampleOptions& o,
                       float previous_z,
                       bool* at_discontinuity) {
  *at_discontinuity = false;
  if (!InMap(d, u, v)) return kNaN;
  const Corners c = GatherCorners(d, u, v);
  float lo = std::numeric_limits<float>::max(), hi = 0.0f;
  int num_valid = 0;
  for (int k = 0; k < 4; ++k) {
    if (!c.in_map[k] || !ValidDepth(c.z[k], o.max_depth_m)) continue;
    lo = std::min(lo, c.z[k]);
    hi = std::max(hi, c.z[k]);
    ++num_valid;
  }
  if (num_valid < 2 || (hi <= lo * o.edge_ratio && hi - lo <= o.edge_range_m)) {
    // The same arithmetic as the bilinear mode, so both agree exactly away from edges.
    return Bilinear(d, u, v, o.max_depth_m);
  }
  *at_discontinuity = true;
  if (std::isnan(previous_z)) return Nearest(d, u, v, o.max_depth_m);
  float best = kNaN, best_gap = std::numeric_limits<float>::infinity();
  for (int k = 0; k < 4; ++k) {
    if (!c.in_map[k] || !ValidDepth(c.z[k], o.max_depth_m)) continue;
    const float gap = std::abs(c.z[k] - previous_z);
    if (gap < best_gap) {
      best_gap = gap;
      best = c.z[k];
    }
  }
  return best;
}

}  // namespace

Interp ParseInterp(const std::string& name) {
  if (name == "bilinear") return Interp::kBilinear;
  if (name == "nearest") return Interp::kNearest;
  if (name == "edge-aware") return Interp::kEdgeAware;
  throw InvalidArgument(fmt::format(
      "unknown depth interpolation '{}' (expected bilinear, nearest or edge-aware)", name));
}

std::string InterpName(Interp interp) {
  switch (interp) {
    case Interp::kBilinear:
      return "bilinear";
    case Interp::kNearest:
      return "nearest";
    case Interp::kEdgeAware:
      return "edge-aware";
  }
  LT3D_ASSERT_MSG(false, "unhandled Interp value {}", static_cast<int>(interp));
}

std::string DepthSampleOptions::Validate() const {
  if (!(max_depth_m > 0.0f && std::isfinite(max_depth_m))) {
    return fmt::format("max_depth_m must be finite and positive (got {})", max_depth_m);
  }
  if (!(edge_ratio >= 1.0f && std::isfinite(edge_ratio))) {
    return fmt::format("edge_ratio must be finite and at least 1 (got {})", edge_ratio);
  }
  if (!(edge_range_m >= 0.0f && std::isfinite(edge_range_m))) {
    return fmt::format("edge_range_m must be finite and non-negative (got {})", edge_range_m);
  }
  return "";
}

DepthView DepthView::FromMat(const cv::Mat& depth) {
  LT3D_CHECK_INPUT(!depth.empty() && depth.type() == CV_32FC1,
                   InvalidArgument,
                   "depth map must be a non-empty CV_32FC1 matrix (got {}x{}, type {})",
                   depth.cols,
                   depth.rows,
                   depth.type());
  DepthView view;
  view.data = depth.ptr<float>(0);
  view.width = depth.cols;
  view.height = depth.rows;
  view.stride = depth.step1();
  return view;
}

DepthSample SampleDepth(const DepthView& depth,
                        float u,
                        float v,
                        const DepthSampleOptions& options,
                        std::optional<float> previous_z) {
  float z = kNaN;
  bool at_discontinuity = false;
  switch (options.interp) {
    case Interp::kBilinear:
      z = Bilinear(depth, u, v, options.max_depth_m);
      break;
    case Interp::kNearest:
      z = Nearest(depth, u, v, options.max_depth_m);
      break;
    case Interp::kEdgeAware:
      z = EdgeAware(depth, u, v, options, previous_z.value_or(kNaN), &at_discontinuity);
      break;
  }
  DepthSample sample;
  if (!std::isnan(z)) sample.z = z;
  sample.at_discontinuity = at_discontinuity;
  return sample;
}

bool KernelPathAvailable(KernelPath path) {
  return path != KernelPath::kAvx2 || simd::Avx2Available();
}

bool RunsAvx2(KernelPath path) {
  return path == KernelPath::kAvx2 ||
         (path == KernelPath::kAuto && simd::ActiveLevel() >= simd::Level::kAvx2);
}

void SampleBilinear(const DepthView& depth,
                    const float* uv,
                    size_t n,
                    float max_depth_m,
                    float* z_out,
                    KernelPath path) {
  LT3D_ASSERT_MSG(KernelPathAvailable(path), "the AVX2 sampling kernel needs an AVX2 CPU");
#if defined(__x86_64__)
  // 32-bit pixel offsets (maps of up to 2^31 elements), and pixels (0, 0) to (1, 1) to read.
  const bool fits = static_cast<size_t>(depth.height) * depth.stride <
                        static_cast<size_t>(std::numeric_limits<int32_t>::max()) &&
                    depth.width >= 2 && depth.height >= 2;
  if (fits && RunsAvx2(path)) {
    BilinearAvx2(depth, uv, n, max_depth_m, z_out);
    return;
  }
#endif
  for (size_t k = 0; k < n; ++k) z_out[k] = Bilinear(depth, uv[2 * k], uv[2 * k + 1], max_depth_m);
}

void SampleDepths(const DepthView& depth,
                  const float* uv,
                  size_t n,
                  const DepthSampleOptions& options,
                  const float* previous_z,
                  float* z_out,
                  uint8_t* has_depth_out,
                  uint8_t* at_discontinuity_out) {
  // One loop per mode so the bilinear kernel runs without per-point dispatch.
  switch (options.interp) {
    case Interp::kBilinear:
      SampleBilinear(depth, uv, n, options.max_depth_m, z_out);
      break;
    case Interp::kNearest:
      for (size_t k = 0; k < n; ++k) {
        z_out[k] = Nearest(depth, uv[2 * k], uv[2 * k + 1], options.max_depth_m);
      }
      break;
    case Interp::kEdgeAware:
      for (size_t k = 0; k < n; ++k) {
        bool at_discontinuity = false;
        z_out[k] = EdgeAware(depth,
                             uv[2 * k],
                             uv[2 * k + 1],
                             options,
                             previous_z ? previous_z[k] : kNaN,
                             &at_discontinuity);
        if (at_discontinuity_out) at_discontinuity_out[k] = at_discontinuity;
      }
      break;
  }
  for (size_t k = 0; k < n; ++k) has_depth_out[k] = !std::isnan(z_out[k]);
  if (at_discontinuity_out && options.interp != Interp::kEdgeAware) {
    std::fill(at_discontinuity_out, at_discontinuity_out + n, uint8_t{0});
  }
}

}  // namespace lt3d
