#include "metrics/tapvid3d.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <type_traits>
#include <utility>

#include "core/error.h"
#include "metrics/tapvid3d_simd.h"
#include "metrics/tapvid_kernels.h"

namespace lt3d::metrics {

namespace {

struct ScalingName {
  Tapvid3dScaling scaling;
  const char* name;
};
constexpr ScalingName kScalingNames[] = {
    {Tapvid3dScaling::kNone, "none"},
    {Tapvid3dScaling::kMedian, "median"},
    {Tapvid3dScaling::kMean, "mean"},
    {Tapvid3dScaling::kPerTrajectory, "per_trajectory"},
    {Tapvid3dScaling::kMedianOnQueries, "median_on_queries"},
    {Tapvid3dScaling::kReproduce2d, "reproduce_2d"},
    {Tapvid3dScaling::kLocalNeighborhood, "local_neighborhood"},
};

double FlooredDepth(double z) { return std::isnan(z) ? NaN() : std::max(z, 1e-12); }

// max(1e-12, ||x||^2): the reference floors squared norms before the square root. NaN stays NaN.
template <typename Real>
Real FlooredSquaredNorm(const Real* x) {
  const Real s = x[0] * x[0] + x[1] * x[1] + x[2] * x[2];
  return s < Real(1e-12) ? Real(1e-12) : s;
}

using kernels::kChunk;
using kernels::kInvalidBin;
using kernels::kLevels;

// out[k] = FlooredSquaredNorm(xyz + 3 * k), k < n; not_nan[k] = whether it is not NaN.
template <typename Real>
void FlooredSquaredNorms(const Real* xyz, int n, Real* out, uint8_t* not_nan) {
  int k = 0;
#if defined(__SSE2__)
  using S = kernels::Simd<Real>;
  using V = typename S::V;
  const V floor = S::Set1(Real(1e-12));
  for (; k + S::kLanes <= n; k += S::kLanes) {
    V x, y, z;
    S::LoadXyz(xyz + 3 * k, x, y, z);
    const V floored = S::Max(floor, x * x + y * y + z * z);
    S::Store(out + k, floored);
    S::StoreBytes(-(floored == floored), not_nan + k);  // NaN != NaN
  }
#endif
  for (; k < n; ++k) {
    out[k] = FlooredSquaredNorm(xyz + 3 * k);
    not_nan[k] = out[k] == out[k];
  }
}

template <typename Real>
struct UintOf;
template <>
struct UintOf<float> {
  using Type = uint32_t;
};
template <>
struct UintOf<double> {
  using Type = uint64_t;
};

// Per-thread buffers reused across calls, so that a video's median costs no fresh pages.
template <typename Real>
std::vector<Real>& ScratchBuffer(int which) {
  thread_local std::vector<Real> buffers[3];
  return buffers[which];
}

// Median selection by radix histograms: for positive IEEE numbers the bit pattern orders like the
// value, so a histogram of the 11 bits below the sign locates the bins of the two middle ranks,
// and only the values in those bins are kept. When both ranks fall in one bin, that bin's values
// share those bits and are histogrammed again on the next 11 bits, and so on, so that the final
// selection runs over few values: for doubles the first 11 bits are the exponent alone, and every
// squared norm of an octave would otherwise reach std::nth_element. The histogram has 4 lanes
// (see kHistogramLanes) of 2048 bins, 32 KiB, so that it stays in L1. The selection is exact at
// every level, so the median is the same number whatever the levels do.
constexpr int kRadixBits = 11;
constexpr int kRadixLanes = 4;
// Below this many candidates a further histogram costs more than it saves.
constexpr size_t kRadixMinRefine = 4096;

template <typename Real>
uint32_t RadixBin(Real x, int shift) {
  using U = typename UintOf<Real>::Type;
  U bits;
  std::memcpy(&bits, &x, sizeof(U));
  return static_cast<uint32_t>(bits >> shift) & ((1u << kRadixBits) - 1);
}

// The first radix level's shift for values that all lie in [lo, hi] (positive, not NaN): the bits
// above the highest one where lo and hi differ are the same in every value, so the first histogram
// takes the 11 bits from that one down (a window of a few percent around a median then spreads
// over most of the bins at once, where the top 11 bits would put every value in one bin).
template <typename Real>
int FirstRadixShift(Real lo, Real hi) {
  using U = typename UintOf<Real>::Type;
  constexpr int kTop = static_cast<int>(sizeof(U)) * 8 - 1 - kRadixBits;
  U lo_bits, hi_bits;
  std::memcpy(&lo_bits, &lo, sizeof(U));
  std::memcpy(&hi_bits, &hi, sizeof(U));
  const U differ = lo_bits ^ hi_bits;
  if (differ == 0) return 0;
  int top_bit = static_cast<int>(sizeof(U)) * 8 - 1;
  while (!((differ >> top_bit) & 1)) --top_bit;
  return std::min(kTop, std::max(0, top_bit + 1 - kRadixBits));
}

// (sqrt(a) + sqrt(b)) / 2 for the values a and b of ranks rank_lo <= rank_hi (0-based, in
// increasing order) among values[0..n), which are positive and not NaN, and (when the caller
// knows it) all within [bound_lo, bound_hi].
template <typename Real>
double MeanRootOfRanks(const Real* values,
                       size_t n,
                       size_t rank_lo,
                       size_t rank_hi,
                       Real bound_lo = 0,
                       Real bound_hi = std::numeric_limits<Real>::infinity()) {
  constexpr size_t kBins = size_t{1} << kRadixBits;
  std::vector<Real>& middle = ScratchBuffer<Real>(2);
  if (middle.size() < n) middle.resize(n);
  std::vector<uint32_t> lanes(kRadixLanes * kBins);
  const Real* candidates = values;
  size_t count = n;
  for (int shift = FirstRadixShift(bound_lo, bound_hi); shift >= 0; shift -= kRadixBits) {
    std::fill(lanes.begin(), lanes.end(), 0);
    for (size_t k = 0; k < count; ++k)
      ++lanes[(k % kRadixLanes) * kBins + RadixBin(candidates[k], shift)];
    size_t before = 0, before_lo = 0;
    uint32_t bin_lo = 0, bin_hi = 0;
    bool found_lo = false;
    for (uint32_t b = 0; b < kBins; ++b) {
      size_t in_bin = 0;
      for (int lane = 0; lane < kRadixLanes; ++lane) in_bin += lanes[lane * kBins + b];
      if (!found_lo && before + in_bin > rank_lo) {
        bin_lo = b;
        before_lo = before;
        found_lo = true;
      }
      if (before + in_bin > rank_hi) {
        bin_hi = b;
        break;
      }
      before += in_bin;
    }
    // Branch-free compaction of the middle bins' values (membership is random per value); in
    // place from the second level on, as the write index never passes the read index.
    size_t m = 0;
    const uint32_t width = bin_hi - bin_lo;
    for (size_t k = 0; k < count; ++k) {
      const Real v = candidates[k];
      middle[m] = v;
      m += RadixBin(v, shift) - bin_lo <= width;
    }
    candidates = middle.data();
    count = m;
    rank_lo -= before_lo;
    rank_hi -= before_lo;
    if (bin_lo != bin_hi || count < kRadixMinRefine) break;
  }
  const auto hi_it = middle.begin() + static_cast<std::ptrdiff_t>(rank_hi);
  std::nth_element(middle.begin(), hi_it, middle.begin() + static_cast<std::ptrdiff_t>(count));
  const double hi = std::sqrt(static_cast<double>(*hi_it));
  // For an even count the lower middle value is the largest of those nth_element put before.
  const double lo = rank_lo == rank_hi
                        ? hi
                        : std::sqrt(static_cast<double>(*std::max_element(middle.begin(), hi_it)));
  return (lo + hi) / 2;
}

// The two middle ranks of n values: numpy's median is the mean of those two values.
inline size_t MiddleRankHi(size_t n) { return n / 2; }
inline size_t MiddleRankLo(size_t n) { return n % 2 ? n / 2 : n / 2 - 1; }

// numpy's median of sqrt(values[0..n)), n > 0, values positive and not NaN.
template <typename Real>
double MedianOfRoots(const Real* values, size_t n) {
  return MeanRootOfRanks(values, n, MiddleRankLo(n), MiddleRankHi(n));
}

template <typename Real>
bool IsValid(const Tapvid3dInput<Real>& in, size_t index) {
  return !in.valid || in.valid[index];
}

// Per-trajectory scale: floored GT depth over floored predicted depth at the query frame.
template <typename Real>
double QueryDepthScale(const Tapvid3dInput<Real>& in, int i) {
  const int q = in.query_frame[i];
  if (q < 0 || q >= in.num_frames) return NaN();
  const size_t index = static_cast<size_t>(i) * in.num_frames + q;
  return FlooredDepth(in.gt_xyz[3 * index + 2]) / FlooredDepth(in.pred_xyz[3 * index + 2]);
}

// The squared norms of a run of consecutive points that the video-wide scalings look at, with
// keep_* false where the point is not visible in both or its floored squared norm is NaN
// (nanmedian and nanmean skip those).
template <typename Real>
struct ScalingPoints {
  int size = 0;
  Real gt_norm2[kChunk];
  Real pred_norm2[kChunk];
  uint8_t keep_gt[kChunk];
  uint8_t keep_pred[kChunk];
};

// Calls fn(const ScalingPoints&) on the points the video-wide scalings look at (every point, or
// each track's query frame), in index order. Written without branches on the flags, which are
// random per point.
template <typename Real, typename Fn>
void ForEachScalingChunk(const Tapvid3dInput<Real>& in, bool queries_only, const Fn& fn) {
  const int N = in.num_tracks, T = in.num_frames;
  ScalingPoints<Real> chunk;
  if (queries_only) {
    for (int i = 0; i < N; ++i) {
      const int q = in.query_frame[i];
      if (q < 0 || q >= T) continue;
      const size_t index = static_cast<size_t>(i) * T + q;
      const bool both =
          (!in.valid || in.valid[index]) & !in.gt_occluded[index] & !in.pred_occluded[index];
      const int k = chunk.size++;
      chunk.gt_norm2[k] = FlooredSquaredNorm(in.gt_xyz + 3 * index);
      chunk.pred_norm2[k] = FlooredSquaredNorm(in.pred_xyz + 3 * index);
      chunk.keep_gt[k] = both & (chunk.gt_norm2[k] == chunk.gt_norm2[k]);
      chunk.keep_pred[k] = both & (chunk.pred_norm2[k] == chunk.pred_norm2[k]);
      if (chunk.size == kChunk) {
        fn(chunk);
        chunk.size = 0;
      }
    }
    if (chunk.size > 0) fn(chunk);
    return;
  }
  uint8_t all_valid[kChunk];
  std::memset(all_valid, 1, sizeof(all_valid));
  const size_t NT = static_cast<size_t>(N) * T;
  for (size_t begin = 0; begin < NT; begin += kChunk) {
    const int len = static_cast<int>(std::min<size_t>(kChunk, NT - begin));
    const Real* gc = in.gt_xyz + 3 * begin;
    const Real* pc = in.pred_xyz + 3 * begin;
    FlooredSquaredNorms(gc, len, chunk.gt_norm2, chunk.keep_gt);
    FlooredSquaredNorms(pc, len, chunk.pred_norm2, chunk.keep_pred);
    const uint8_t* vc = in.valid ? in.valid + begin : all_valid;
    const uint8_t* goc = in.gt_occluded + begin;
    const uint8_t* poc = in.pred_occluded + begin;
    for (int k = 0; k < len; ++k) {
      const uint8_t both = (vc[k] != 0) & (goc[k] == 0) & (poc[k] == 0);
      chunk.keep_gt[k] &= both;
      chunk.keep_pred[k] &= both;
    }
    chunk.size = len;
    fn(chunk);
  }
}

// The median selection over every point (kMedian) from a sample first: the squared norms that
// the sample puts within 4 standard deviations of its median rank (sqrt(m) / 2 ranks for m kept
// samples) bound a window that holds the two middle values of all kept points with high
// probability. The pass over the points then only counts the values below each window and keeps
// those inside, and the selection runs over a tenth of the values. Whether the window does hold
// both middle ranks is checked from the counts, so the median is exact either way; when it does
// not (or the video is too small to sample), this returns false and the caller selects over all.
constexpr size_t kWindowSamples = 2048;
constexpr size_t kMinSampledKept = 256;

template <typename Real>
bool SampleWindow(std::vector<Real>& kept, Real* lo, Real* hi) {
  const size_t m = kept.size();
  if (m < kMinSampledKept) return false;
  const size_t half_width = static_cast<size_t>(2 * std::sqrt(static_cast<double>(m))) + 1;
  const size_t rank_lo = m / 2 > half_width ? m / 2 - half_width : 0;
  const size_t rank_hi = std::min(m - 1, m / 2 + half_width);
  std::nth_element(kept.begin(), kept.begin() + rank_lo, kept.end());
  *lo = kept[rank_lo];
  std::nth_element(kept.begin() + rank_lo, kept.begin() + rank_hi, kept.end());
  *hi = kept[rank_hi];
  return true;
}

// One point of the window pass: its floored squared norm f, and whether it is kept (valid,
// visible in GT and prediction), not NaN, below the window (f < lo) or inside it (lo <= f <= hi).
struct WindowCounts {
  size_t kept = 0, below = 0;
};

#if defined(__SSE2__)
// Comparison masks of 16 consecutive points as 16 bytes (0xff where true), from 16 / lanes
// masks of Real lanes: a float mask is 4 int32, packed twice; a double mask is 2 int64, whose
// first signed pack gives 4 int32 that are each -1 or 0 again.
inline __m128i PackMasks16(const __m128* m) {
  const auto i = [m](int k) { return _mm_castps_si128(m[k]); };
  return _mm_packs_epi16(_mm_packs_epi32(i(0), i(1)), _mm_packs_epi32(i(2), i(3)));
}
inline __m128i PackMasks16(const __m128d* m) {
  __m128i quads[4];
  for (int q = 0; q < 4; ++q) {
    quads[q] = _mm_packs_epi32(_mm_castpd_si128(m[2 * q]), _mm_castpd_si128(m[2 * q + 1]));
  }
  return _mm_packs_epi16(_mm_packs_epi32(quads[0], quads[1]), _mm_packs_epi32(quads[2], quads[3]));
}

// Per 16 points from xyz: out[k] = f, and the byte masks of not NaN, below and inside.
template <typename Real>
void WindowBlock16(const Real* xyz,
                   typename kernels::Simd<Real>::V lo,
                   typename kernels::Simd<Real>::V hi,
                   Real* out,
                   __m128i* not_nan,
                   __m128i* below,
                   __m128i* inside) {
  using S = kernels::Simd<Real>;
  using V = typename S::V;
  constexpr int kGroups = 16 / S::kLanes;
  const V floor = S::Set1(Real(1e-12));
  V m_not_nan[kGroups], m_below[kGroups], m_inside[kGroups];
  for (int g = 0; g < kGroups; ++g) {
    V x, y, z;
    S::LoadXyz(xyz + 3 * S::kLanes * g, x, y, z);
    const V f = S::Max(floor, x * x + y * y + z * z);
    S::Store(out + S::kLanes * g, f);
    m_not_nan[g] = V(f == f);
    m_below[g] = V(f < lo);
    m_inside[g] = V((f >= lo) & (f <= hi));
  }
  *not_nan = PackMasks16(m_not_nan);
  *below = PackMasks16(m_below);
  *inside = PackMasks16(m_inside);
}
#endif

using simd::AppendInside;

// The window pass over a run of n <= kChunk points: counts the kept points that are not NaN
// and those below the window into `counts`, and appends the floored squared norms inside it to
// window[*in..). Without branches on the flags, 64 points at a time with AVX2 where
// simd::ActiveLevel() says so, else 16 at a time with SSE2 (at the AVX-512 level the caller has
// run WindowRunPairAvx512 over all but the last few points, which this takes).
template <typename Real>
void WindowRun(const Real* xyz,
               const uint8_t* valid,
               const uint8_t* gt_occluded,
               const uint8_t* pred_occluded,
               int n,
               Real lo,
               Real hi,
               Real* norm2,  // kChunk scratch values
               WindowCounts* counts,
               Real* window,
               size_t* in) {
  int k = 0;
#if defined(LT3D_HAVE_AVX2_KERNELS)
  if (simd::ActiveLevel() == simd::Level::kAvx2) {
    k = simd::WindowRunAvx2(xyz,
                            valid,
                            gt_occluded,
                            pred_occluded,
                            n,
                            lo,
                            hi,
                            norm2,
                            &counts->kept,
                            &counts->below,
                            window,
                            in);
  }
#endif
#if defined(__SSE2__)
  // After the AVX2 pass (k > 0, or n < 8) fewer than 8 points are left: no SSE2 block of 16.
  if (k == 0) {
    using S = kernels::Simd<Real>;
    const auto vlo = S::Set1(lo), vhi = S::Set1(hi);
    const __m128i zero = _mm_setzero_si128();
    const auto load = [](const uint8_t* p) {
      return _mm_loadu_si128(reinterpret_cast<const __m128i*>(p));
    };
    // Byte counters of at most kChunk / 16 increments (-1 per kept point subtracted), summed once.
    static_assert(kChunk / 16 < 256, "byte counters overflow");
    __m128i kept_bytes = zero, below_bytes = zero;
    for (int base = 0; base + 16 <= n; base += 64) {
      uint64_t inside_bits = 0;
      const int end = std::min(n - n % 16, base + 64);
      for (k = base; k < end; k += 16) {
        __m128i kept = _mm_and_si128(_mm_cmpeq_epi8(load(gt_occluded + k), zero),
                                     _mm_cmpeq_epi8(load(pred_occluded + k), zero));
        if (valid) kept = _mm_andnot_si128(_mm_cmpeq_epi8(load(valid + k), zero), kept);
        __m128i not_nan, below, inside;
        WindowBlock16(xyz + 3 * k, vlo, vhi, norm2 + k, &not_nan, &below, &inside);
        kept_bytes = _mm_sub_epi8(kept_bytes, _mm_and_si128(kept, not_nan));
        below_bytes = _mm_sub_epi8(below_bytes, _mm_and_si128(kept, below));
        const auto bits = static_cast<uint32_t>(_mm_movemask_epi8(_mm_and_si128(kept, inside)));
        inside_bits |= static_cast<uint64_t>(bits) << (k - base);
      }
      *in = AppendInside(norm2 + base, inside_bits, end - base, window, *in);
    }
    const auto sum_bytes = [zero](__m128i bytes) {
      const __m128i sums = _mm_sad_epu8(bytes, zero);
      return static_cast<size_t>(_mm_cvtsi128_si32(sums) +
                                 _mm_cvtsi128_si32(_mm_unpackhi_epi64(sums, sums)));
    };
    counts->kept += sum_bytes(kept_bytes);
    counts->below += sum_bytes(below_bytes);
    k = n - n % 16;
  }
#endif
  for (; k < n; ++k) {
    const bool kept = (!valid || valid[k] != 0) && gt_occluded[k] == 0 && pred_occluded[k] == 0;
    const Real f = FlooredSquaredNorm(xyz + 3 * k);
    if (!kept || f != f) continue;
    ++counts->kept;
    counts->below += f < lo;
    if (f >= lo && f <= hi) window[(*in)++] = f;
  }
}

template <typename Real>
bool WindowedNormRatio(const Tapvid3dInput<Real>& in, double* ratio) {
  const int T = in.num_frames;
  const size_t NT = static_cast<size_t>(in.num_tracks) * T;
  if (NT < 64 * kWindowSamples) return false;
  // Every stride-th point, the stride prime to T so that the samples visit every frame.
  size_t stride = NT / kWindowSamples;
  while (std::gcd(stride, static_cast<size_t>(T)) != 1) ++stride;
  std::vector<Real> gt_sample, pred_sample;
  gt_sample.reserve(kWindowSamples);
  pred_sample.reserve(kWindowSamples);
  for (size_t index = 0; index < NT; index += stride) {
    if (!IsValid(in, index) || in.gt_occluded[index] || in.pred_occluded[index]) continue;
    const Real g = FlooredSquaredNorm(in.gt_xyz + 3 * index);
    const Real p = FlooredSquaredNorm(in.pred_xyz + 3 * index);
    if (g == g) gt_sample.push_back(g);
    if (p == p) pred_sample.push_back(p);
  }
  Real gt_lo, gt_hi, pred_lo, pred_hi;
  if (!SampleWindow(gt_sample, &gt_lo, &gt_hi) || !SampleWindow(pred_sample, &pred_lo, &pred_hi)) {
    return false;
  }
  std::vector<Real>& gt_buffer = ScratchBuffer<Real>(0);
  std::vector<Real>& pred_buffer = ScratchBuffer<Real>(1);
  // More than the points: AppendInside may write one value past those it keeps, the AVX-512
  // pass a register of them.
  if (gt_buffer.size() < NT + simd::kWindowSlack) gt_buffer.resize(NT + simd::kWindowSlack);
  if (pred_buffer.size() < NT + simd::kWindowSlack) pred_buffer.resize(NT + simd::kWindowSlack);
  Real* gt_window = gt_buffer.data();
  Real* pred_window = pred_buffer.data();
  WindowCounts gt_counts, pred_counts;
  size_t gt_in = 0, pred_in = 0;
  Real norm2[kChunk];
  size_t first = 0;
#if defined(LT3D_HAVE_AVX512_KERNELS)
  // AVX-512: both sides in one pass over all points (no scratch); the loop below takes the rest.
  if (simd::ActiveLevel() == simd::Level::kAvx512) {
    const Real lo[2] = {gt_lo, pred_lo}, hi[2] = {gt_hi, pred_hi};
    size_t kept[2] = {0, 0}, below[2] = {0, 0}, in_window[2] = {0, 0};
    Real* const windows[2] = {gt_window, pred_window};
    first = static_cast<size_t>(simd::WindowRunPairAvx512(in.gt_xyz,
                                                          in.pred_xyz,
                                                          in.valid,
                                                          in.gt_occluded,
                                                          in.pred_occluded,
                                                          static_cast<int64_t>(NT),
                                                          lo,
                                                          hi,
                                                          kept,
                                                          below,
                                                          windows,
                                                          in_window));
    gt_counts.kept = kept[0];
    pred_counts.kept = kept[1];
    gt_counts.below = below[0];
    pred_counts.below = below[1];
    gt_in = in_window[0];
    pred_in = in_window[1];
  }
#endif
  for (size_t begin = first; begin < NT; begin += kChunk) {
    const int len = static_cast<int>(std::min<size_t>(kChunk, NT - begin));
    const uint8_t* vc = in.valid ? in.valid + begin : nullptr;
    const uint8_t* goc = in.gt_occluded + begin;
    const uint8_t* poc = in.pred_occluded + begin;
    WindowRun(in.gt_xyz + 3 * begin,
              vc,
              goc,
              poc,
              len,
              gt_lo,
              gt_hi,
              norm2,
              &gt_counts,
              gt_window,
              &gt_in);
    WindowRun(in.pred_xyz + 3 * begin,
              vc,
              goc,
              poc,
              len,
              pred_lo,
              pred_hi,
              norm2,
              &pred_counts,
              pred_window,
              &pred_in);
  }
  const size_t gt_n = gt_counts.kept, pred_n = pred_counts.kept;
  const size_t gt_below = gt_counts.below, pred_below = pred_counts.below;
  if (gt_n == 0 || pred_n == 0) {
    *ratio = NaN();
    return true;
  }
  const auto holds = [](size_t n, size_t below, size_t inside) {
    return below <= MiddleRankLo(n) && MiddleRankHi(n) < below + inside;
  };
  if (!holds(gt_n, gt_below, gt_in) || !holds(pred_n, pred_below, pred_in)) return false;
  *ratio = MeanRootOfRanks(gt_window,
                           gt_in,
                           MiddleRankLo(gt_n) - gt_below,
                           MiddleRankHi(gt_n) - gt_below,
                           gt_lo,
                           gt_hi) /
           MeanRootOfRanks(pred_window,
                           pred_in,
                           MiddleRankLo(pred_n) - pred_below,
                           MiddleRankHi(pred_n) - pred_below,
                           pred_lo,
                           pred_hi);
  return true;
}

// Video-wide scale: nanmedian (or nanmean) of GT norms over that of predicted norms.
template <typename Real>
double NormRatio(const Tapvid3dInput<Real>& in, Tapvid3dScaling scaling) {
  const bool queries_only = scaling == Tapvid3dScaling::kMedianOnQueries;
  if (scaling == Tapvid3dScaling::kMean) {
    double gt_sum = 0, pred_sum = 0;
    size_t gt_n = 0, pred_n = 0;
    ForEachScalingChunk(in, queries_only, [&](const ScalingPoints<Real>& c) {
      for (int k = 0; k < c.size; ++k) {
        gt_sum += c.keep_gt[k] ? std::sqrt(static_cast<double>(c.gt_norm2[k])) : 0.0;
        pred_sum += c.keep_pred[k] ? std::sqrt(static_cast<double>(c.pred_norm2[k])) : 0.0;
        gt_n += c.keep_gt[k];
        pred_n += c.keep_pred[k];
      }
    });
    return Ratio(gt_sum, static_cast<double>(gt_n)) / Ratio(pred_sum, static_cast<double>(pred_n));
  }
  if (!queries_only) {
    double ratio = 0;
    if (WindowedNormRatio(in, &ratio)) return ratio;
  }
  // Gather the kept squared norms, compacted without branches.
  const size_t capacity = queries_only ? static_cast<size_t>(in.num_tracks)
                                       : static_cast<size_t>(in.num_tracks) * in.num_frames;
  std::vector<Real>& gt_buffer = ScratchBuffer<Real>(0);
  std::vector<Real>& pred_buffer = ScratchBuffer<Real>(1);
  if (gt_buffer.size() < capacity) gt_buffer.resize(capacity);
  if (pred_buffer.size() < capacity) pred_buffer.resize(capacity);
  Real* gt_kept = gt_buffer.data();
  Real* pred_kept = pred_buffer.data();
  size_t gt_n = 0, pred_n = 0;
  ForEachScalingChunk(in, queries_only, [&](const ScalingPoints<Real>& c) {
    size_t g = gt_n, p = pred_n;
    for (int k = 0; k < c.size; ++k) {
      gt_kept[g] = c.gt_norm2[k];
      pred_kept[p] = c.pred_norm2[k];
      g += c.keep_gt[k];
      p += c.keep_pred[k];
    }
    gt_n = g;
    pred_n = p;
  });
  if (gt_n == 0 || pred_n == 0) return NaN();
  return MedianOfRoots(gt_kept, gt_n) / MedianOfRoots(pred_kept, pred_n);
}

}  // namespace

Tapvid3dScaling ParseTapvid3dScaling(const std::string& name) {
  for (const auto& entry : kScalingNames) {
    if (name == entry.name) return entry.scaling;
  }
  throw InvalidArgument(fmt::format(
      "tapvid3d scaling '{}': expected none, median, mean, per_trajectory, median_on_queries, "
      "reproduce_2d or local_neighborhood",
      name));
}

std::string Tapvid3dScalingName(Tapvid3dScaling scaling) {
  for (const auto& entry : kScalingNames) {
    if (scaling == entry.scaling) return entry.name;
  }
  return "unknown";
}

void Tapvid3dOptions::Validate() const {
  LT3D_CHECK_INPUT(local_neighborhood_thresh_m > 0,
                   InvalidArgument,
                   "tapvid3d: local_neighborhood_thresh_m must be positive, got {}",
                   local_neighborhood_thresh_m);
}

template <typename Real>
std::vector<double> Tapvid3dTrackScales(const Tapvid3dInput<Real>& in, Tapvid3dScaling scaling) {
  const int N = in.num_tracks;
  switch (scaling) {
    case Tapvid3dScaling::kReproduce2d:
      return {};
    case Tapvid3dScaling::kNone:
      return std::vector<double>(N, 1.0);
    case Tapvid3dScaling::kPerTrajectory:
    case Tapvid3dScaling::kLocalNeighborhood: {
      std::vector<double> scales(N);
      for (int i = 0; i < N; ++i) scales[i] = QueryDepthScale(in, i);
      return scales;
    }
    case Tapvid3dScaling::kMedian:
    case Tapvid3dScaling::kMean:
    case Tapvid3dScaling::kMedianOnQueries:
      return std::vector<double>(N, NormRatio(in, scaling));
  }
  return {};
}

namespace {

// The squared thresholds: fixed, or x^2 * (z_gt / sqrt(fx*fy))^2 per point.
struct Thresholds {
  bool fixed = false;
  std::array<double, kNumThresholds> fixed2{};
  double mean_focal = 0;

  Thresholds(const Tapvid3dOptions& options, double fx, double fy)
      : fixed(options.use_fixed_metric_threshold), mean_focal(std::sqrt(fx * fy)) {
    for (int k = 0; k < kNumThresholds; ++k) {
      fixed2[k] = kTapvid3dFixedThresholdsM[k] * kTapvid3dFixedThresholdsM[k];
    }
  }
};

// What a kernel compares squared distances with: the fixed squared thresholds, or the factors
// x^2 of m^2 = (z_gt / mean_focal)^2.
template <typename Real>
struct ThresholdBounds {
  Real bound[kNumThresholds];
  Real mean_focal;

  template <bool kFixed>
  static ThresholdBounds Make(const Thresholds& thr) {
    ThresholdBounds b;
    for (int k = 0; k < kNumThresholds; ++k) {
      b.bound[k] = static_cast<Real>(kFixed ? thr.fixed2[k] : kThresholds[k] * kThresholds[k]);
    }
    b.mean_focal = static_cast<Real>(thr.mean_focal);
    return b;
  }
};

// The number of thresholds that GT g and prediction p scaled by `scale` pass.
template <bool kFixed, typename Real>
int PassedThresholds(const Real* g, const Real* p, Real scale, const ThresholdBounds<Real>& b) {
  const Real dx = p[0] * scale - g[0];
  const Real dy = p[1] * scale - g[1];
  const Real dz = p[2] * scale - g[2];
  const Real d2 = dx * dx + dy * dy + dz * dz;
  // (x * m)^2 == x^2 * m^2 exactly for the power-of-two x, so one product per point suffices.
  const Real m = g[2] / b.mean_focal;
  const Real m2 = m * m;
  int passed = 0;
  for (int k = 0; k < kNumThresholds; ++k) passed += d2 < (kFixed ? b.bound[k] : b.bound[k] * m2);
  return passed;
}

// Histograms points by (GT visible, predicted visible, thresholds passed), unweighted.
template <typename Real, bool kFixed>
struct PointCounter {
  ThresholdBounds<Real> bounds;
  TapvidLevels lanes[kHistogramLanes];
  int lane = 0;

  explicit PointCounter(const Thresholds& thr)
      : bounds(ThresholdBounds<Real>::template Make<kFixed>(thr)) {}

  void Add(const Real* g, const Real* p, Real scale, bool gt_vis, bool pred_vis) {
    lanes[lane].Add(gt_vis, pred_vis, PassedThresholds<kFixed>(g, p, scale, bounds));
    lane = (lane + 1) % kHistogramLanes;
  }

  TapvidCounts Counts(double weight) {
    for (int other = 1; other < kHistogramLanes; ++other) lanes[0] += lanes[other];
    return lanes[0].Counts(weight);
  }
};

#if defined(__SSE2__)
// Whether every lane of a comparison is true.
inline bool AllLanes(decltype(__m128{} < __m128{}) mask) {
  return _mm_movemask_ps(__m128(mask)) == 0xf;
}

// Float lanes: the depth-adaptive thresholds passed, d2 < x^2 * m2 for x = 1, 2, 4, 8, 16, from
// the bit patterns. Where m2 is a normal number and 256 * m2 is finite, x^2 * m2 = 4^j * m2 is
// m2 with 2j added to its exponent, exactly, and non-negative IEEE numbers (+0, subnormals,
// infinity) order like their bit patterns. So d2 < 4^j * m2 <=> bits(d2) - bits(m2) < j << 24
// (23 mantissa bits + 1) <=> q < j with q = floor((bits(d2) - bits(m2)) / 2^24), and the count
// of j in 0..4 above q is clamp(4 - q, 0, 5). d2 is a sum of squares, so >= 0 or NaN; with its
// sign bit cleared a NaN lies above the infinity, at least 4 steps above any allowed m2, and
// passes nothing, as the comparisons say. The caller checks the range of m2.
static_assert(kNumThresholds == 5 && kThresholds[0] == 1 && kThresholds[1] == 2 &&
                  kThresholds[2] == 4 && kThresholds[3] == 8 && kThresholds[4] == 16,
              "the exponent form assumes the squared thresholds 4^j, j = 0..4");

// q (int16, any 4 lanes) to clamp(4 - q, 0, 5), stored as bytes.
inline __m128i ClampedPassCounts(__m128i q16) {
  return _mm_min_epi16(_mm_max_epi16(_mm_sub_epi16(_mm_set1_epi16(4), q16), _mm_setzero_si128()),
                       _mm_set1_epi16(5));
}

inline void StorePassedByExponent(__m128 d2, __m128 m2, uint8_t* out) {
  const __m128i d2_bits = _mm_and_si128(_mm_castps_si128(d2), _mm_set1_epi32(0x7fffffff));
  const __m128i q = _mm_srai_epi32(_mm_sub_epi32(d2_bits, _mm_castps_si128(m2)), 24);
  const __m128i counts = ClampedPassCounts(_mm_packs_epi32(q, q));
  const int32_t bytes = _mm_cvtsi128_si32(_mm_packus_epi16(counts, counts));
  std::memcpy(out, &bytes, sizeof(bytes));
}

#endif

// passed[k] = PassedThresholds of point k of a run of n, with the prediction scaled by `scale`
// or, kPerPointScale, by z_gt / z_pred.
template <bool kFixed, bool kPerPointScale, typename Real>
void ThresholdsPassed(const Real* g,
                      const Real* p,
                      int n,
                      Real scale,
                      const ThresholdBounds<Real>& b,
                      uint8_t* passed) {
  int k = 0;
#if defined(LT3D_HAVE_AVX512_KERNELS)
  // With one scale, AddRunImpl gives AVX-512 only the last points of a run, fewer than a register:
  // the SSE2 loop below takes them.
  if constexpr (kPerPointScale) {
    if (simd::ActiveLevel() == simd::Level::kAvx512) {
      k = simd::ThresholdsPassedPerPointAvx512<kFixed>(g, p, n, b.bound, b.mean_focal, passed);
    }
  }
#endif
#if defined(LT3D_HAVE_AVX2_KERNELS)
  if (simd::ActiveLevel() == simd::Level::kAvx2) {
    k = simd::ThresholdsPassedAvx2<kFixed, kPerPointScale>(
        g, p, n, scale, b.bound, b.mean_focal, passed);
  }
#endif
#if defined(__SSE2__)
  using S = kernels::Simd<Real>;
  using V = typename S::V;
  const V s = S::Set1(scale), focal = S::Set1(b.mean_focal);
  V bounds[kNumThresholds];
  for (int j = 0; j < kNumThresholds; ++j) bounds[j] = S::Set1(b.bound[j]);
  for (; k + S::kLanes <= n; k += S::kLanes) {
    V gx, gy, gz, px, py, pz;
    S::LoadXyz(g + 3 * k, gx, gy, gz);
    S::LoadXyz(p + 3 * k, px, py, pz);
    const V point_scale = kPerPointScale ? gz / pz : s;
    const V dx = px * point_scale - gx;
    const V dy = py * point_scale - gy;
    const V dz = pz * point_scale - gz;
    const V d2 = dx * dx + dy * dy + dz * dz;
    const V m = gz / focal;
    const V m2 = m * m;
    // Float only: for doubles (2 lanes) the 64-bit form measured no faster than the comparisons.
    if constexpr (!kFixed && std::is_same_v<Real, float>) {
      if (AllLanes((m2 >= S::Set1(std::numeric_limits<Real>::min())) &
                   (m2 <= S::Set1(std::numeric_limits<Real>::max() / 256)))) {
        StorePassedByExponent(d2, m2, passed + k);
        continue;
      }
    }
    typename S::Mask count = {};
    for (int j = 0; j < kNumThresholds; ++j) count -= d2 < (kFixed ? bounds[j] : bounds[j] * m2);
    S::StoreBytes(count, passed + k);
  }
#endif
  for (; k < n; ++k) {
    const Real point_scale = kPerPointScale ? g[3 * k + 2] / p[3 * k + 2] : scale;
    passed[k] =
        static_cast<uint8_t>(PassedThresholds<kFixed>(g + 3 * k, p + 3 * k, point_scale, b));
  }
}

// Adds the n points of a run from point index `first` (track-major, so a track's row or several
// whole rows) to `hist` in three steps per chunk: thresholds passed, the bin of each point (a byte
// loop the compiler vectorises), then a histogram of the bins; with AVX-512 and one scale, the
// counts of all but the last few points come from the comparisons at once.
template <bool kFixed, bool kPerPointScale, typename Real>
void AddRunImpl(const Tapvid3dInput<Real>& in,
                const Thresholds& thr,
                double scale,
                size_t first,
                size_t n,
                kernels::BinHistogram& hist) {
  const Real* g = in.gt_xyz + 3 * first;
  const Real* p = in.pred_xyz + 3 * first;
  const uint8_t* go = in.gt_occluded + first;
  const uint8_t* po = in.pred_occluded + first;
  const uint8_t* v = in.valid ? in.valid + first : nullptr;
  const auto bounds = ThresholdBounds<Real>::template Make<kFixed>(thr);
  uint8_t passed[kChunk], bins[kChunk];
  size_t t0 = 0;
#if defined(LT3D_HAVE_AVX512_KERNELS)
  // AVX-512 with one scale: the counts straight from the comparison masks, no bytes between, in
  // pieces of at most 2^30 points (its lane counters hold 2^32).
  if constexpr (!kPerPointScale) {
    if (simd::ActiveLevel() == simd::Level::kAvx512) {
      constexpr size_t kPiece = size_t{1} << 30;
      while (t0 < n) {
        const int len = static_cast<int>(std::min(kPiece, n - t0));
        const int done = simd::CountBinsAvx512<kFixed>(g + 3 * t0,
                                                       p + 3 * t0,
                                                       v ? v + t0 : nullptr,
                                                       go + t0,
                                                       po + t0,
                                                       len,
                                                       static_cast<Real>(scale),
                                                       bounds.bound,
                                                       bounds.mean_focal,
                                                       hist.lanes[0]);
        t0 += static_cast<size_t>(done);
        if (done < len) break;
      }
    }
  }
#endif
  for (; t0 < n; t0 += kChunk) {
    const int len = static_cast<int>(std::min<size_t>(kChunk, n - t0));
    ThresholdsPassed<kFixed, kPerPointScale>(
        g + 3 * t0, p + 3 * t0, len, static_cast<Real>(scale), bounds, passed);
    kernels::MakeBins(passed, go + t0, po + t0, v ? v + t0 : nullptr, len, bins);
    hist.Add(bins, len);
  }
}

// A run of n points from index `first`, on the thresholds' kind and the scale's.
template <typename Real>
void AddRun(const Tapvid3dInput<Real>& in,
            const Thresholds& thr,
            bool per_point_scale,
            double scale,
            size_t first,
            size_t n,
            kernels::BinHistogram& hist) {
  if (thr.fixed) {
    return per_point_scale ? AddRunImpl<true, true>(in, thr, scale, first, n, hist)
                           : AddRunImpl<true, false>(in, thr, scale, first, n, hist);
  }
  return per_point_scale ? AddRunImpl<false, true>(in, thr, scale, first, n, hist)
                         : AddRunImpl<false, false>(in, thr, scale, first, n, hist);
}

// Whole rows [begin, end) of one scale at once (no per-track start or tail).
template <typename Real>
void AddRows(const Tapvid3dInput<Real>& in,
             const Thresholds& thr,
             double scale,
             int begin,
             int end,
             kernels::BinHistogram& hist) {
  const size_t T = static_cast<size_t>(in.num_frames);
  AddRun(in,
         thr,
         false,
         scale,
         static_cast<size_t>(begin) * T,
         static_cast<size_t>(end - begin) * T,
         hist);
}

template <typename Real>
void AddTrack(const Tapvid3dInput<Real>& in,
              const Thresholds& thr,
              bool per_point_scale,
              double scale,
              int i,
              kernels::BinHistogram& hist) {
  const size_t T = static_cast<size_t>(in.num_frames);
  AddRun(in, thr, per_point_scale, scale, static_cast<size_t>(i) * T, T, hist);
}

// The reference's local neighbourhood: track i is scored on every (j, t) whose GT lies within the
// radius of its own GT at t, predictions scaled by track i's scale, weighted by
// #visible(i) / max(1, #visible neighbours).
template <bool kFixed, typename Real>
TapvidCounts AccumulateNeighborhood(
    const Tapvid3dInput<Real>& in, const Thresholds& thr, double radius, double scale, int i) {
  const int N = in.num_tracks, T = in.num_frames;
  const double radius2 = radius * radius;
  const Real s = static_cast<Real>(scale);
  PointCounter<Real, kFixed> counter(thr);
  int64_t own_visible = 0, neighbours_visible = 0;
  for (int t = 0; t < T; ++t) {
    const size_t centre = static_cast<size_t>(i) * T + t;
    if (!IsValid(in, centre)) continue;
    own_visible += !in.gt_occluded[centre];
    const Real* gc = in.gt_xyz + 3 * centre;
    for (int j = 0; j < N; ++j) {
      const size_t index = static_cast<size_t>(j) * T + t;
      if (!IsValid(in, index)) continue;
      const Real* g = in.gt_xyz + 3 * index;
      const double dx = g[0] - gc[0], dy = g[1] - gc[1], dz = g[2] - gc[2];
      if (!(dx * dx + dy * dy + dz * dz < radius2)) continue;
      const bool gt_vis = !in.gt_occluded[index];
      neighbours_visible += gt_vis;
      counter.Add(g, in.pred_xyz + 3 * index, s, gt_vis, !in.pred_occluded[index]);
    }
  }
  const double weight = static_cast<double>(own_visible) /
                        std::max<double>(1.0, static_cast<double>(neighbours_visible));
  return counter.Counts(weight);
}

}  // namespace

template <typename Real>
TapvidCounts AccumulateTapvid3dTrack(const Tapvid3dInput<Real>& in,
                                     const Tapvid3dOptions& options,
                                     double scale,
                                     int track) {
  const Thresholds thr(options, in.fx, in.fy);
  if (options.scaling == Tapvid3dScaling::kLocalNeighborhood) {
    const double radius = options.local_neighborhood_thresh_m;
    return thr.fixed ? AccumulateNeighborhood<true>(in, thr, radius, scale, track)
                     : AccumulateNeighborhood<false>(in, thr, radius, scale, track);
  }
  kernels::BinHistogram hist;
  AddTrack(in, thr, options.scaling == Tapvid3dScaling::kReproduce2d, scale, track, hist);
  return hist.Levels().Counts(1.0);
}

namespace {

template <typename Real>
void CheckInput(const Tapvid3dInput<Real>& in, const Tapvid3dOptions& options) {
  options.Validate();
  LT3D_CHECK_INPUT(options.use_fixed_metric_threshold || (in.fx > 0 && in.fy > 0),
                   InvalidArgument,
                   "tapvid3d: focal lengths must be positive, got fx={} fy={}",
                   in.fx,
                   in.fy);
  const bool needs_queries = options.scaling == Tapvid3dScaling::kPerTrajectory ||
                             options.scaling == Tapvid3dScaling::kMedianOnQueries ||
                             options.scaling == Tapvid3dScaling::kLocalNeighborhood;
  LT3D_CHECK_INPUT(!needs_queries || in.num_tracks == 0 || in.query_frame,
                   InvalidArgument,
                   "tapvid3d: scaling '{}' needs query frames",
                   Tapvid3dScalingName(options.scaling));
}

}  // namespace

template <typename Real>
TapvidResult ComputeTapvid3d(const Tapvid3dInput<Real>& in, const Tapvid3dOptions& options) {
  CheckInput(in, options);
  LT3D_CHECK_INPUT(
      options.scaling != Tapvid3dScaling::kLocalNeighborhood,
      InvalidArgument,
      "tapvid3d: local_neighborhood scaling is defined per track only (use the trackwise "
      "metrics)");
  const std::vector<double> scales = Tapvid3dTrackScales(in, options.scaling);
  const Thresholds thr(options, in.fx, in.fy);
  const bool per_point = options.scaling == Tapvid3dScaling::kReproduce2d;
  return TapvidResult::FromCounts(
      SumOverTrackBlocks<TapvidCounts>(in.num_tracks, [&](int begin, int end) {
        // Unweighted counts are integers, so adding the levels before converting them gives
        // the same doubles as adding each track's counts.
        kernels::BinHistogram hist;
        // Tracks of one video-wide scale (median, mean): their rows in one run.
        const bool one_scale =
            !per_point && end > begin &&
            std::all_of(scales.begin() + begin, scales.begin() + end, [&](double x) {
              return std::memcmp(&x, &scales[begin], sizeof(double)) == 0;
            });
        if (one_scale) {
          AddRows(in, thr, scales[begin], begin, end, hist);
          return hist.Levels().Counts(1.0);
        }
        for (int i = begin; i < end; ++i) {
          AddTrack(in, thr, per_point, per_point ? 1.0 : scales[i], i, hist);
        }
        return hist.Levels().Counts(1.0);
      }));
}

template <typename Real>
std::vector<TapvidResult> ComputeTapvid3dTrackwise(const Tapvid3dInput<Real>& in,
                                                   const Tapvid3dOptions& options) {
  CheckInput(in, options);
  const std::vector<double> scales = Tapvid3dTrackScales(in, options.scaling);
  const bool per_point = options.scaling == Tapvid3dScaling::kReproduce2d;
  std::vector<TapvidResult> out(in.num_tracks);
  ParallelFor(0, in.num_tracks, [&](std::ptrdiff_t i) {
    const int track = static_cast<int>(i);
    out[i] = TapvidResult::FromCounts(
        AccumulateTapvid3dTrack(in, options, per_point ? 1.0 : scales[i], track));
  });
  return out;
}

namespace {

Tapvid3dInput<float> MakeInput(const TrackSet& gt,
                               const TrackSet& pred,
                               const Intrinsics& intrinsics) {
  CheckSameShape(gt, pred, "tapvid3d");
  Tapvid3dInput<float> in;
  in.num_tracks = gt.num_tracks;
  in.num_frames = gt.num_frames;
  in.gt_xyz = gt.xyz.data();
  in.pred_xyz = pred.xyz.data();
  in.gt_occluded = gt.occluded.data();
  in.pred_occluded = pred.occluded.data();
  in.valid = gt.valid.data();
  in.query_frame = gt.query_frame.data();
  in.fx = intrinsics.fx;
  in.fy = intrinsics.fy;
  return in;
}

}  // namespace

TapvidResult ComputeTapvid3d(const TrackSet& gt,
                             const TrackSet& pred,
                             const Intrinsics& intrinsics,
                             const Tapvid3dOptions& options) {
  return ComputeTapvid3d(MakeInput(gt, pred, intrinsics), options);
}

std::vector<TapvidResult> ComputeTapvid3dTrackwise(const TrackSet& gt,
                                                   const TrackSet& pred,
                                                   const Intrinsics& intrinsics,
                                                   const Tapvid3dOptions& options) {
  return ComputeTapvid3dTrackwise(MakeInput(gt, pred, intrinsics), options);
}

TrackSet TracksInCameraFrames(const TrackSet& tracks, const std::vector<Rigid3>& cams_from_world) {
  const std::string error = tracks.Validate();
  LT3D_CHECK_INPUT(error.empty(), InvalidArgument, "tracks: {}", error);
  LT3D_CHECK_INPUT(cams_from_world.size() == 1 ||
                       cams_from_world.size() == static_cast<size_t>(tracks.num_frames),
                   InvalidArgument,
                   "{} camera poses for {} frames: give one per frame or one for all",
                   cams_from_world.size(),
                   tracks.num_frames);
  auto pose = [&](int t) -> const Rigid3& {
    return cams_from_world.size() == 1 ? cams_from_world[0] : cams_from_world[t];
  };
  TrackSet out = tracks;
  for (int i = 0; i < tracks.num_tracks; ++i) {
    for (int t = 0; t < tracks.num_frames; ++t) {
      out.Xyz(i, t) = (pose(t) * tracks.Xyz(i, t).cast<double>()).cast<float>();
    }
    const int q = tracks.query_frame[i];
    if (q >= 0) {
      Eigen::Map<Eigen::Vector3f> query(&out.query_xyz[3 * i]);
      query = (pose(q) * query.cast<double>()).cast<float>();
    }
  }
  return out;
}

template std::vector<double> Tapvid3dTrackScales(const Tapvid3dInput<float>&, Tapvid3dScaling);
template std::vector<double> Tapvid3dTrackScales(const Tapvid3dInput<double>&, Tapvid3dScaling);
template TapvidCounts AccumulateTapvid3dTrack(const Tapvid3dInput<float>&,
                                              const Tapvid3dOptions&,
                                              double,
                                              int);
template TapvidCounts AccumulateTapvid3dTrack(const Tapvid3dInput<double>&,
                                              const Tapvid3dOptions&,
                                              double,
                                              int);
template TapvidResult ComputeTapvid3d(const Tapvid3dInput<float>&, const Tapvid3dOptions&);
template TapvidResult ComputeTapvid3d(const Tapvid3dInput<double>&, const Tapvid3dOptions&);
template std::vector<TapvidResult> ComputeTapvid3dTrackwise(const Tapvid3dInput<float>&,
                                                            const Tapvid3dOptions&);
template std::vector<TapvidResult> ComputeTapvid3dTrackwise(const Tapvid3dInput<double>&,
                                                            const Tapvid3dOptions&);

}  // namespace lt3d::metrics
