// AVX-512 kernels of the TAPVid-3D metrics (see tapvid3d_simd.h). This file alone is compiled with
// -mavx512f -mavx512bw -mavx512vl -mavx512dq -mpopcnt -mno-fma -ffp-contract=off and includes no
// header with inline functions of external linkage other than the intrinsics, as
// tapvid3d_avx2.cc; its functions run only after the run-time check (simd::Avx512Available).
//
// Every lane does the SSE2 kernels' operations in their order (products, then left-to-right
// sums; max(floor, s); ordered comparisons), so the results are theirs bit for bit. What is new
// is the layout: 8 doubles or 16 floats a register, and the points' xyz triples read as three
// whole registers. Where the prediction has one scale, p * s - g and its squares are taken on the
// interleaved triples as they lie in memory (the same operations on the same numbers), and only
// the squares are sorted into x, y and z lanes (two two-source permutes each); a window pass
// sorts the squares of the coordinates the same way. Comparisons give mask registers, so a
// point's count of thresholds passed is five masked adds, and the window's values are kept with
// one compress.
#include <immintrin.h>

#include <cfloat>
#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <utility>

#include "metrics/tapvid3d_simd.h"

namespace lt3d::metrics::simd {

namespace {

// The lane indices that sort three registers of interleaved triples (lanes kLanes each: the
// registers hold elements 0..3 kLanes - 1, element 3 k + c being coordinate c of point k) into
// one register of coordinate c: a permute of the first two registers takes the elements below
// 2 kLanes (index e into their concatenation), then a permute with the third takes the rest
// (index kLanes + e - 2 kLanes, its second source) and keeps the first's lanes (index k).
template <int kLanes, typename Index>
struct SortIndices {
  Index first[3][kLanes];
  Index second[3][kLanes];
  constexpr SortIndices() : first(), second() {
    for (int c = 0; c < 3; ++c) {
      for (int k = 0; k < kLanes; ++k) {
        const int e = 3 * k + c;
        first[c][k] = static_cast<Index>(e < 2 * kLanes ? e : 0);
        second[c][k] = static_cast<Index>(e < 2 * kLanes ? k : kLanes + e - 2 * kLanes);
      }
    }
  }
};

template <typename Real>
struct Avx512;

template <>
struct Avx512<double> {
  using V = __m512d;
  using Mask = __mmask8;
  static constexpr int kLanes = 8;
  static V Load(const double* p) { return _mm512_loadu_pd(p); }
  static void Store(double* p, V x) { _mm512_storeu_pd(p, x); }
  static V Set1(double x) { return _mm512_set1_pd(x); }
  static V Add(V a, V b) { return _mm512_add_pd(a, b); }
  static V Sub(V a, V b) { return _mm512_sub_pd(a, b); }
  static V Mul(V a, V b) { return _mm512_mul_pd(a, b); }
  static V Div(V a, V b) { return _mm512_div_pd(a, b); }
  static V Max(V a, V b) { return _mm512_max_pd(a, b); }
  template <int kPredicate>
  static Mask Cmp(Mask k, V a, V b) {
    return _mm512_mask_cmp_pd_mask(k, a, b, kPredicate);
  }
  static V Compress(Mask k, V x) { return _mm512_maskz_compress_pd(k, x); }
  static V Permute2(V a, __m512i index, V b) { return _mm512_permutex2var_pd(a, index, b); }
  static __m512i Index(const int64_t* lanes) { return _mm512_loadu_si512(lanes); }
  // Lane counts: int64 lanes, one added where k is set; stored as kLanes bytes.
  static __m512i CountIf(__m512i count, Mask k) {
    return _mm512_mask_add_epi64(count, k, count, _mm512_set1_epi64(1));
  }
  static void StoreBytes(__m512i count, uint8_t* out) {
    _mm_storel_epi64(reinterpret_cast<__m128i*>(out), _mm512_cvtepi64_epi8(count));
  }
  // Bit k set where byte k of the kLanes bytes at p is zero.
  static Mask ZeroBytes(const uint8_t* p) {
    const __m128i bytes = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(p));
    return static_cast<Mask>(_mm_testn_epi8_mask(bytes, bytes));
  }
  static int PopCount(Mask k) { return __builtin_popcount(static_cast<unsigned>(k)); }
};

template <>
struct Avx512<float> {
  using V = __m512;
  using Mask = __mmask16;
  static constexpr int kLanes = 16;
  static V Load(const float* p) { return _mm512_loadu_ps(p); }
  static void Store(float* p, V x) { _mm512_storeu_ps(p, x); }
  static V Set1(float x) { return _mm512_set1_ps(x); }
  static V Add(V a, V b) { return _mm512_add_ps(a, b); }
  static V Sub(V a, V b) { return _mm512_sub_ps(a, b); }
  static V Mul(V a, V b) { return _mm512_mul_ps(a, b); }
  static V Div(V a, V b) { return _mm512_div_ps(a, b); }
  static V Max(V a, V b) { return _mm512_max_ps(a, b); }
  template <int kPredicate>
  static Mask Cmp(Mask k, V a, V b) {
    return _mm512_mask_cmp_ps_mask(k, a, b, kPredicate);
  }
  static V Compress(Mask k, V x) { return _mm512_maskz_compress_ps(k, x); }
  static V Permute2(V a, __m512i index, V b) { return _mm512_permutex2var_ps(a, index, b); }
  static __m512i Index(const int32_t* lanes) { return _mm512_loadu_si512(lanes); }
  static __m512i CountIf(__m512i count, Mask k) {
    return _mm512_mask_add_epi32(count, k, count, _mm512_set1_epi32(1));
  }
  static void StoreBytes(__m512i count, uint8_t* out) {
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out), _mm512_cvtepi32_epi8(count));
  }
  static Mask ZeroBytes(const uint8_t* p) {
    const __m128i bytes = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p));
    return _mm_testn_epi8_mask(bytes, bytes);
  }
  static int PopCount(Mask k) { return __builtin_popcount(static_cast<unsigned>(k)); }
};

template <typename Real>
using IndexOf = std::conditional_t<sizeof(Real) == 8, int64_t, int32_t>;

template <typename Real>
constexpr SortIndices<Avx512<Real>::kLanes, IndexOf<Real>> kSort{};

// The permute indices of coordinate c, loaded once per kernel call.
template <typename Real>
struct Sorter {
  __m512i first[3], second[3];
  Sorter() {
    for (int c = 0; c < 3; ++c) {
      first[c] = Avx512<Real>::Index(kSort<Real>.first[c]);
      second[c] = Avx512<Real>::Index(kSort<Real>.second[c]);
    }
  }
  // Coordinate c of the kLanes points whose interleaved triples are a, b, e.
  typename Avx512<Real>::V Coordinate(int c,
                                      typename Avx512<Real>::V a,
                                      typename Avx512<Real>::V b,
                                      typename Avx512<Real>::V e) const {
    using A = Avx512<Real>;
    return A::Permute2(A::Permute2(a, first[c], b), second[c], e);
  }
};

// Bit k set where point k of kLanes is kept: visible in GT and prediction, valid where valid is
// not null.
template <typename Real>
typename Avx512<Real>::Mask KeptMask(const uint8_t* valid,
                                     const uint8_t* gt_occluded,
                                     const uint8_t* pred_occluded) {
  using A = Avx512<Real>;
  typename A::Mask kept = A::ZeroBytes(gt_occluded) & A::ZeroBytes(pred_occluded);
  if (valid) kept &= static_cast<typename A::Mask>(~A::ZeroBytes(valid));
  return kept;
}

// Software prefetch of the xyz triples kPrefetchIterations loop steps ahead (6 KiB: both widths
// read 192 bytes of a side's triples a step), into L1, in CountBinsAvx512 where the triples do not
// start a cache line (numpy's arrays start 16 bytes into theirs), so that every register load
// spans two lines. Over 1,024 x 300 double points resident in L3, 16, 32 or 48 bytes off a line
// it took 0.190-0.198 ms with it against 0.300-0.311 ms without (8 to 32 steps ahead alike, 64
// slower); on aligned triples 0.177 ms without the prefetch and 0.185-0.204 ms with it,
// so those go without. The window pass ran the same with or without it from L3 (0.289 ms), and
// in the Python bench's rounds, where numpy's side has pushed the inputs out to memory, 10 runs
// with it in both loops (0.92-1.00 ms a call) were no faster than 10 without (0.90-0.99 ms); the
// loop of ThresholdsPassedPerPointAvx512, which stores a byte per point, ran slower with it
// (0.627 against 0.578 ms). So those two go without.
constexpr int kPrefetchIterations = 32;

// Whether x starts a cache line (64 bytes).
inline bool CacheLineAligned(const void* x) { return reinterpret_cast<uintptr_t>(x) % 64 == 0; }

// Prefetches the three cache lines of the triples that the loop reads kPrefetchIterations steps
// after the one at x, where those lie before end (the loop's last step start). Always inlined:
// GCC 12 at -O2 takes a function of prefetches alone for a const one and drops its calls.
template <typename Real>
__attribute__((always_inline)) inline void PrefetchTriples(const Real* x, int k, int end) {
  constexpr int kAhead = kPrefetchIterations * Avx512<Real>::kLanes;
  if (k + kAhead < end) {
    const char* ahead = reinterpret_cast<const char*>(x + 3 * kAhead);
    _mm_prefetch(ahead, _MM_HINT_T0);
    _mm_prefetch(ahead + 64, _MM_HINT_T0);
    _mm_prefetch(ahead + 128, _MM_HINT_T0);
  }
}

}  // namespace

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
                            size_t* in) {
  using A = Avx512<Real>;
  using V = typename A::V;
  using Mask = typename A::Mask;
  constexpr int L = A::kLanes;
  const Sorter<Real> sort;
  const Real* xyz[2] = {gt_xyz, pred_xyz};
  const V floor = A::Set1(Real(1e-12));
  const V vlo[2] = {A::Set1(lo[0]), A::Set1(lo[1])}, vhi[2] = {A::Set1(hi[0]), A::Set1(hi[1])};
  // Kept and below counts per lane (int64 lanes: 8 of them also for float, from the two halves
  // of a 16-bit mask), summed at the end.
  __m512i kept_lanes[2] = {_mm512_setzero_si512(), _mm512_setzero_si512()};
  __m512i below_lanes[2] = {_mm512_setzero_si512(), _mm512_setzero_si512()};
  const __m512i one = _mm512_set1_epi64(1);
  const auto count = [&one](__m512i lanes, Mask k) {
    lanes = _mm512_mask_add_epi64(lanes, static_cast<__mmask8>(k), lanes, one);
    if constexpr (L == 16) {
      lanes = _mm512_mask_add_epi64(lanes, static_cast<__mmask8>(k >> 8), lanes, one);
    }
    return lanes;
  };
  size_t inside_count[2] = {in[0], in[1]};
  const int64_t end = n - n % L;
  for (int64_t k = 0; k < end; k += L) {
    const Mask keep =
        KeptMask<Real>(valid ? valid + k : nullptr, gt_occluded + k, pred_occluded + k);
    for (int side = 0; side < 2; ++side) {
      const Real* x = xyz[side] + 3 * k;
      const V a = A::Load(x), b = A::Load(x + L), e = A::Load(x + 2 * L);
      const V a2 = A::Mul(a, a), b2 = A::Mul(b, b), e2 = A::Mul(e, e);
      const V s = A::Add(A::Add(sort.Coordinate(0, a2, b2, e2), sort.Coordinate(1, a2, b2, e2)),
                         sort.Coordinate(2, a2, b2, e2));
      const V f = A::Max(floor, s);
      kept_lanes[side] = count(kept_lanes[side], A::template Cmp<_CMP_EQ_OQ>(keep, f, f));
      below_lanes[side] = count(below_lanes[side], A::template Cmp<_CMP_LT_OQ>(keep, f, vlo[side]));
      const Mask inside = A::template Cmp<_CMP_LE_OQ>(
          A::template Cmp<_CMP_GE_OQ>(keep, f, vlo[side]), f, vhi[side]);
      A::Store(window[side] + inside_count[side], A::Compress(inside, f));
      inside_count[side] += static_cast<size_t>(A::PopCount(inside));
    }
  }
  for (int side = 0; side < 2; ++side) {
    kept[side] += static_cast<size_t>(_mm512_reduce_add_epi64(kept_lanes[side]));
    below[side] += static_cast<size_t>(_mm512_reduce_add_epi64(below_lanes[side]));
    in[side] = inside_count[side];
  }
  return end;
}

template <bool kFixed, typename Real>
int ThresholdsPassedPerPointAvx512(
    const Real* g, const Real* p, int n, const Real* bound, Real mean_focal, uint8_t* passed) {
  using A = Avx512<Real>;
  using V = typename A::V;
  constexpr int L = A::kLanes;
  constexpr int kThresholdCount = 5;
  constexpr auto kAll = static_cast<typename A::Mask>(~0u);
  const Sorter<Real> sort;
  const V focal = A::Set1(mean_focal);
  V bounds[kThresholdCount];
  for (int j = 0; j < kThresholdCount; ++j) bounds[j] = A::Set1(bound[j]);
  const int end = n - n % L;
  for (int k = 0; k < end; k += L) {
    const Real* gk = g + 3 * k;
    const Real* pk = p + 3 * k;
    const V g0 = A::Load(gk), g1 = A::Load(gk + L), g2 = A::Load(gk + 2 * L);
    const V p0 = A::Load(pk), p1 = A::Load(pk + L), p2 = A::Load(pk + 2 * L);
    const V gz = sort.Coordinate(2, g0, g1, g2);
    const V pz = sort.Coordinate(2, p0, p1, p2);
    const V point_scale = A::Div(gz, pz);
    const V dx =
        A::Sub(A::Mul(sort.Coordinate(0, p0, p1, p2), point_scale), sort.Coordinate(0, g0, g1, g2));
    const V dy =
        A::Sub(A::Mul(sort.Coordinate(1, p0, p1, p2), point_scale), sort.Coordinate(1, g0, g1, g2));
    const V dz = A::Sub(A::Mul(pz, point_scale), gz);
    const V d2 = A::Add(A::Add(A::Mul(dx, dx), A::Mul(dy, dy)), A::Mul(dz, dz));
    const V m = A::Div(gz, focal);
    const V m2 = A::Mul(m, m);
    __m512i count = _mm512_setzero_si512();
    for (int j = 0; j < kThresholdCount; ++j) {
      count = A::CountIf(
          count, A::template Cmp<_CMP_LT_OQ>(kAll, d2, kFixed ? bounds[j] : A::Mul(bounds[j], m2)));
    }
    A::StoreBytes(count, passed + k);
  }
  return end;
}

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
                    uint32_t* bins) {
  using A = Avx512<Real>;
  using V = typename A::V;
  using Mask = typename A::Mask;
  constexpr int L = A::kLanes;
  constexpr int kThresholdCount = 5;
  constexpr int kBinLevels = kThresholdCount + 1;
  constexpr bool kIsDouble = L == 8;
  const Sorter<Real> sort;
  const V s = A::Set1(scale), focal = A::Set1(mean_focal);
  V bounds[kThresholdCount];
  for (int j = 0; j < kThresholdCount; ++j) bounds[j] = A::Set1(bound[j]);
  // Per lane, for each threshold j: the GT-visible points within it and (`both`) those of them
  // predicted visible too. Doubles keep both in one int64 lane (low and high 32 bits: a lane
  // counts at most n / 8 < 2^32 points); floats in two int32 lanes.
  const __m512i zero = _mm512_setzero_si512();
  __m512i within[kThresholdCount], both[kThresholdCount];
  for (int j = 0; j < kThresholdCount; ++j) within[j] = both[j] = zero;
  __m512i gt_visible = zero, gt_and_pred_visible = zero, pred_visible = zero, kept = zero;
  const __m512i one = kIsDouble ? _mm512_set1_epi64(1) : _mm512_set1_epi32(1);
  const __m512i one_and_both = _mm512_set1_epi64(1 + (int64_t{1} << 32));
  const auto add_if = [](__m512i count, Mask k, __m512i by) {
    if constexpr (kIsDouble) {
      return _mm512_mask_add_epi64(count, k, count, by);
    } else {
      return _mm512_mask_add_epi32(count, k, count, by);
    }
  };
  const int end = n - n % L;
  const bool prefetch = !CacheLineAligned(g) || !CacheLineAligned(p);
  for (int k = 0; k < end; k += L) {
    const Real* gk = g + 3 * k;
    const Real* pk = p + 3 * k;
    if (prefetch) {
      PrefetchTriples(gk, k, end);
      PrefetchTriples(pk, k, end);
    }
    const V g0 = A::Load(gk), g1 = A::Load(gk + L), g2 = A::Load(gk + 2 * L);
    const V p0 = A::Load(pk), p1 = A::Load(pk + L), p2 = A::Load(pk + 2 * L);
    // p * s - g on the interleaved triples: each element the scalar code's dx, dy or dz.
    const V e0 = A::Sub(A::Mul(p0, s), g0);
    const V e1 = A::Sub(A::Mul(p1, s), g1);
    const V e2 = A::Sub(A::Mul(p2, s), g2);
    const V q0 = A::Mul(e0, e0), q1 = A::Mul(e1, e1), q2 = A::Mul(e2, e2);
    const V d2 = A::Add(A::Add(sort.Coordinate(0, q0, q1, q2), sort.Coordinate(1, q0, q1, q2)),
                        sort.Coordinate(2, q0, q1, q2));
    const V m = A::Div(sort.Coordinate(2, g0, g1, g2), focal);
    const V m2 = A::Mul(m, m);
    const Mask in_mask =
        valid ? static_cast<Mask>(~A::ZeroBytes(valid + k)) : static_cast<Mask>(~0u);
    const Mask gv = A::ZeroBytes(gt_occluded + k) & in_mask;
    const Mask pv = A::ZeroBytes(pred_occluded + k) & in_mask;
    if (valid) kept = add_if(kept, in_mask, one);
    pred_visible = add_if(pred_visible, pv, one);
    if constexpr (kIsDouble) {
      // 1 per GT-visible point, plus 2^32 where it is predicted visible too.
      const __m512i by = _mm512_mask_mov_epi64(one, pv, one_and_both);
      gt_visible = add_if(gt_visible, gv, by);
      for (int j = 0; j < kThresholdCount; ++j) {
        const Mask close =
            A::template Cmp<_CMP_LT_OQ>(gv, d2, kFixed ? bounds[j] : A::Mul(bounds[j], m2));
        within[j] = add_if(within[j], close, by);
      }
    } else {
      gt_visible = add_if(gt_visible, gv, one);
      gt_and_pred_visible = add_if(gt_and_pred_visible, gv & pv, one);
      for (int j = 0; j < kThresholdCount; ++j) {
        const Mask close =
            A::template Cmp<_CMP_LT_OQ>(gv, d2, kFixed ? bounds[j] : A::Mul(bounds[j], m2));
        within[j] = add_if(within[j], close, one);
        both[j] = add_if(both[j], close & pv, one);
      }
    }
  }
  // Lane sums: (GT visible, and predicted visible too) of a count.
  const auto sums = [](__m512i count, __m512i count_both) {
    if constexpr (kIsDouble) {
      const auto total = static_cast<uint64_t>(_mm512_reduce_add_epi64(count));
      return std::pair<int64_t, int64_t>(static_cast<int64_t>(total & 0xffffffffu),
                                         static_cast<int64_t>(total >> 32));
    } else {
      return std::pair<int64_t, int64_t>(_mm512_reduce_add_epi32(count),
                                         _mm512_reduce_add_epi32(count_both));
    }
  };
  const auto [gt_n, both_n] = sums(gt_visible, gt_and_pred_visible);
  const int64_t pred_n = sums(pred_visible, zero).first;
  const int64_t kept_n = valid ? sums(kept, zero).first : end;
  // passed >= l <=> within the l-th largest threshold: at_least[l] for l = 0..6 (6: none).
  int64_t at_least_gt_only[kBinLevels + 1], at_least_both[kBinLevels + 1];
  at_least_gt_only[0] = gt_n - both_n;
  at_least_both[0] = both_n;
  for (int l = 1; l <= kThresholdCount; ++l) {
    const auto [w, b] = sums(within[kThresholdCount - l], both[kThresholdCount - l]);
    at_least_gt_only[l] = w - b;
    at_least_both[l] = b;
  }
  at_least_gt_only[kBinLevels] = at_least_both[kBinLevels] = 0;
  for (int l = 0; l < kBinLevels; ++l) {
    bins[2 * kBinLevels + l] +=
        static_cast<uint32_t>(at_least_gt_only[l] - at_least_gt_only[l + 1]);
    bins[3 * kBinLevels + l] += static_cast<uint32_t>(at_least_both[l] - at_least_both[l + 1]);
  }
  // GT-occluded points at level 0: predicted visible or not.
  bins[1 * kBinLevels] += static_cast<uint32_t>(pred_n - both_n);
  bins[0] += static_cast<uint32_t>(kept_n - gt_n - (pred_n - both_n));
  return end;
}

template int64_t WindowRunPairAvx512(const float*,
                                     const float*,
                                     const uint8_t*,
                                     const uint8_t*,
                                     const uint8_t*,
                                     int64_t,
                                     const float*,
                                     const float*,
                                     size_t*,
                                     size_t*,
                                     float* const*,
                                     size_t*);
template int64_t WindowRunPairAvx512(const double*,
                                     const double*,
                                     const uint8_t*,
                                     const uint8_t*,
                                     const uint8_t*,
                                     int64_t,
                                     const double*,
                                     const double*,
                                     size_t*,
                                     size_t*,
                                     double* const*,
                                     size_t*);
template int ThresholdsPassedPerPointAvx512<false>(
    const float*, const float*, int, const float*, float, uint8_t*);
template int ThresholdsPassedPerPointAvx512<true>(
    const float*, const float*, int, const float*, float, uint8_t*);
template int ThresholdsPassedPerPointAvx512<false>(
    const double*, const double*, int, const double*, double, uint8_t*);
template int ThresholdsPassedPerPointAvx512<true>(
    const double*, const double*, int, const double*, double, uint8_t*);

}  // namespace lt3d::metrics::simd

namespace lt3d::metrics::simd {
template int CountBinsAvx512<false>(const float*,
                                    const float*,
                                    const uint8_t*,
                                    const uint8_t*,
                                    const uint8_t*,
                                    int,
                                    float,
                                    const float*,
                                    float,
                                    uint32_t*);
template int CountBinsAvx512<true>(const float*,
                                   const float*,
                                   const uint8_t*,
                                   const uint8_t*,
                                   const uint8_t*,
                                   int,
                                   float,
                                   const float*,
                                   float,
                                   uint32_t*);
template int CountBinsAvx512<false>(const double*,
                                    const double*,
                                    const uint8_t*,
                                    const uint8_t*,
                                    const uint8_t*,
                                    int,
                                    double,
                                    const double*,
                                    double,
                                    uint32_t*);
template int CountBinsAvx512<true>(const double*,
                                   const double*,
                                   const uint8_t*,
                                   const uint8_t*,
                                   const uint8_t*,
                                   int,
                                   double,
                                   const double*,
                                   double,
                                   uint32_t*);
}  // namespace lt3d::metrics::simd
