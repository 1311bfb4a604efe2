// The TAPVid-3D kernels' instruction-set dispatch (internal to lt3d_metrics): AVX2 versions of the
// window pass and the threshold counts live in tapvid3d_avx2.cc, a translation unit of their own
// compiled with -mavx2 -mno-fma -ffp-contract=off, and run only where the CPU has AVX2 (and
// popcnt); AVX-512 versions live in tapvid3d_avx512.cc, compiled the same way with AVX-512 F, BW,
// VL and DQ, and run only where the CPU has those. Each lane does the SSE2 and scalar code's
// operations in their order, without FMA, so every result is the same bit for bit on every path;
// metrics_test.cc compares them.
//
// The level is core/simd.h's: the best the CPU has, unless LT3D_SIMD=avx2 or sse2 caps it (for
// comparing the paths, or for a CPU whose wide vectors are slow).
#pragma once

#include <cstddef>
#include <cstdint>

#include "core/simd.h"

namespace lt3d::metrics::simd {

using lt3d::simd::ActiveLevel;
using lt3d::simd::Avx2Available;
using lt3d::simd::Avx512Available;
using lt3d::simd::Level;
using lt3d::simd::SetLevel;

// AVX2 window pass over xyz[0..n): per point f = max(1e-12, |x|^2) into norm2[k]; adds the kept
// (valid where valid is not null, visible in GT and prediction) points whose f is not NaN to
// *kept, those with f < lo to *below, and appends f for lo <= f <= hi to window[*in..) in index
// order (window has one slot more than it keeps). Handles the first n - n % 8 points and returns
// that count; the caller does the rest.
template <typename Real>
int WindowRunAvx2(const Real* xyz,
                  const uint8_t* valid,
                  const uint8_t* gt_occluded,
                  const uint8_t* pred_occluded,
                  int n,
                  Real lo,
                  Real hi,
                  Real* norm2,
                  size_t* kept,
                  size_t* below,
                  Real* window,
                  size_t* in);

// AVX2 thresholds passed: passed[k] = #{j : d2 < bound[j] (kFixed) or bound[j] * m^2}, with
// d2 = |p * s - g|^2, s = scale or (kPerPointScale) g_z / p_z, m = g_z / mean_focal. Handles the
// first n - n % 8 (float) or n - n % 4 (double) points and returns that count.
template <bool kFixed, bool kPerPointScale, typename Real>
int ThresholdsPassedAvx2(const Real* g,
                         const Real* p,
                         int n,
                         Real scale,
                         const Real* bound,
                         Real mean_focal,
                         uint8_t* passed);

// The AVX-512 versions: the window pass of GT and prediction at once (side 0 GT, 1 prediction:
// lo[side], hi[side], kept[side], below[side], window[side], in[side]), each side as
// WindowRunAvx2 does it but with no norm2 scratch, sharing the kept flags, over the first
// n - n % 16 (float) or n - n % 8 (double) points; it writes window[side][in..in + 16) at each
// step, so a window has kWindowSlack slots more than it keeps.
constexpr size_t kWindowSlack = 16;

template <typename Real>
int64_t WindowRunPairAvx512(const Real* gt_xyz,
                            const Real* pred_xyz,
                            const uint8_t* valid,
                            const uint8_t* gt_occluded,
                            const uint8_t* pred_occluded,
                            int64_t n,
                            const Real* lo,
                            const Real* hi,
                            size_t* kept,
                            size_t* below,
                            Real* const* window,
                            size_t* in);

// The thresholds passed with the per-point scale (ThresholdsPassedAvx2<kFixed, true>'s) over the
// first n - n % 16 (float) or n - n % 8 (double) points. A run of one scale needs no such bytes:
// CountBinsAvx512 counts it.
template <bool kFixed, typename Real>
int ThresholdsPassedPerPointAvx512(
    const Real* g, const Real* p, int n, const Real* bound, Real mean_focal, uint8_t* passed);

// AVX-512 threshold counts of the first n - n % 16 (float) or n - n % 8 (double) points of a run
// whose predictions have one scale, added to a histogram in kernels::BinHistogram's bin layout,
// bins[(2 gt_visible + pred_visible) * 6 + passed], passed as ThresholdsPassedAvx2's; points
// outside `valid` (where it is not null) count in no bin, and GT-occluded points all count at
// passed = 0 (TapvidLevels::Counts does not look at their level). Returns the count handled.
template <bool kFixed, typename Real>
int CountBinsAvx512(const Real* g,
                    const Real* p,
                    const uint8_t* valid,
                    const uint8_t* gt_occluded,
                    const uint8_t* pred_occluded,
                    int n,
                    Real scale,
                    const Real* bound,
                    Real mean_focal,
                    uint32_t* bins);

// Appends v[k] for the set bits k of `inside` (points of a run of len <= 64) to out[count..), in
// order, and returns the new count. About a tenth of the points are inside, at random: 8 steps
// take the next one without a branch (a step past the last one writes a value that the next
// append overwrites, so out has one slot more than it keeps), and a loop only the rare rest.
// Internal linkage: each translation unit compiles its own copy for its instruction set.
template <typename Real>
static inline size_t AppendInside(
    const Real* v, uint64_t inside, int len, Real* out, size_t count) {
  for (int step = 0; step < 8; ++step) {
    // With no bit left, ctz of the top bit: a point of the run, written but not counted.
    const int bit = __builtin_ctzll(inside | (uint64_t{1} << 63));
    const int at = bit < len - 1 ? bit : len - 1;
    out[count] = v[at];
    count += inside != 0;
    inside &= inside - 1;
  }
  for (; inside != 0; inside &= inside - 1) out[count++] = v[__builtin_ctzll(inside)];
  return count;
}

}  // namespace lt3d::metrics::simd
