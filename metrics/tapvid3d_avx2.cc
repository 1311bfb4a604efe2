// AVX2 kernels of the TAPVid-3D metrics (see tapvid3d_simd.h). This file alone is compiled with
// -mavx2 -mpopcnt -mno-fma -ffp-contract=off and includes no header with inline functions of
// external linkage other than the intrinsics, so that no AVX2 code reaches a function that the
// rest of the library shares; its functions run only after the run-time check. Every lane does
// the SSE2 kernels' operations in their order (products, then left-to-right sums; max(floor, s);
// ordered comparisons), so the results are theirs bit for bit.
#include <immintrin.h>

#include <cfloat>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "metrics/tapvid3d_simd.h"

namespace lt3d::metrics::simd {

namespace {

// Eight consecutive xyz float points (24 floats) as x, y and z vectors: each 128-bit half does
// the SSE2 kernel's 4-point shuffles, the low half on points 0-3 and the high half on 4-7.
inline void LoadXyz8(const float* xyz, __m256& x, __m256& y, __m256& z) {
  const auto halves = [xyz](int at) {
    return _mm256_insertf128_ps(
        _mm256_castps128_ps256(_mm_loadu_ps(xyz + at)), _mm_loadu_ps(xyz + at + 12), 1);
  };
  const __m256 a0 = halves(0), a1 = halves(4), a2 = halves(8);
  const __m256 x2y2x3y3 = _mm256_shuffle_ps(a1, a2, _MM_SHUFFLE(2, 1, 3, 2));
  const __m256 y0z0y1z1 = _mm256_shuffle_ps(a0, a1, _MM_SHUFFLE(1, 0, 2, 1));
  x = _mm256_shuffle_ps(a0, x2y2x3y3, _MM_SHUFFLE(2, 0, 3, 0));
  y = _mm256_shuffle_ps(y0z0y1z1, x2y2x3y3, _MM_SHUFFLE(3, 1, 2, 0));
  z = _mm256_shuffle_ps(y0z0y1z1, a2, _MM_SHUFFLE(3, 0, 3, 1));
}

// Four consecutive xyz double points (12 doubles), the halves on points 0-1 and 2-3.
inline void LoadXyz4(const double* xyz, __m256d& x, __m256d& y, __m256d& z) {
  const auto halves = [xyz](int at) {
    return _mm256_insertf128_pd(
        _mm256_castpd128_pd256(_mm_loadu_pd(xyz + at)), _mm_loadu_pd(xyz + at + 6), 1);
  };
  const __m256d a0 = halves(0), a1 = halves(2), a2 = halves(4);  // x0 y0 | z0 x1 | y1 z1
  x = _mm256_shuffle_pd(a0, a1, 0b1010);
  y = _mm256_shuffle_pd(a0, a2, 0b0101);
  z = _mm256_shuffle_pd(a1, a2, 0b1010);
}

// One AVX2 register of Real, as kernels::Simd is one SSE2 register.
template <typename Real>
struct Avx;

template <>
struct Avx<float> {
  using V = __m256;
  static constexpr int kLanes = 8;
  static V Set1(float x) { return _mm256_set1_ps(x); }
  static V Add(V a, V b) { return _mm256_add_ps(a, b); }
  static V Sub(V a, V b) { return _mm256_sub_ps(a, b); }
  static V Mul(V a, V b) { return _mm256_mul_ps(a, b); }
  static V Div(V a, V b) { return _mm256_div_ps(a, b); }
  static V Max(V a, V b) { return _mm256_max_ps(a, b); }
  static V And(V a, V b) { return _mm256_and_ps(a, b); }
  template <int kPredicate>
  static V Cmp(V a, V b) {
    return _mm256_cmp_ps(a, b, kPredicate);
  }
  static uint32_t Bits(V mask) { return static_cast<uint32_t>(_mm256_movemask_ps(mask)); }
  static void Store(float* out, V x) { _mm256_storeu_ps(out, x); }
  static void LoadXyz(const float* xyz, V& x, V& y, V& z) { LoadXyz8(xyz, x, y, z); }
};

template <>
struct Avx<double> {
  using V = __m256d;
  static constexpr int kLanes = 4;
  static V Set1(double x) { return _mm256_set1_pd(x); }
  static V Add(V a, V b) { return _mm256_add_pd(a, b); }
  static V Sub(V a, V b) { return _mm256_sub_pd(a, b); }
  static V Mul(V a, V b) { return _mm256_mul_pd(a, b); }
  static V Div(V a, V b) { return _mm256_div_pd(a, b); }
  static V Max(V a, V b) { return _mm256_max_pd(a, b); }
  static V And(V a, V b) { return _mm256_and_pd(a, b); }
  template <int kPredicate>
  static V Cmp(V a, V b) {
    return _mm256_cmp_pd(a, b, kPredicate);
  }
  static uint32_t Bits(V mask) { return static_cast<uint32_t>(_mm256_movemask_pd(mask)); }
  static void Store(double* out, V x) { _mm256_storeu_pd(out, x); }
  static void LoadXyz(const double* xyz, V& x, V& y, V& z) { LoadXyz4(xyz, x, y, z); }
};

// x*x + y*y + z*z, the scalar code's order.
template <typename Real>
typename Avx<Real>::V SquaredNorm(typename Avx<Real>::V x,
                                  typename Avx<Real>::V y,
                                  typename Avx<Real>::V z) {
  using A = Avx<Real>;
  return A::Add(A::Add(A::Mul(x, x), A::Mul(y, y)), A::Mul(z, z));
}

// Bit k set where point k of `count` (8 or 32) consecutive points is kept: visible in GT and
// prediction, and valid where valid is not null.
inline uint32_t KeptBits8(const uint8_t* valid,
                          const uint8_t* gt_occluded,
                          const uint8_t* pred_occluded) {
  const __m128i zero = _mm_setzero_si128();
  const auto load = [](const uint8_t* p) {
    return _mm_loadl_epi64(reinterpret_cast<const __m128i*>(p));
  };
  __m128i kept = _mm_and_si128(_mm_cmpeq_epi8(load(gt_occluded), zero),
                               _mm_cmpeq_epi8(load(pred_occluded), zero));
  if (valid) kept = _mm_andnot_si128(_mm_cmpeq_epi8(load(valid), zero), kept);
  return static_cast<uint32_t>(_mm_movemask_epi8(kept)) & 0xffu;
}

inline uint32_t KeptBits32(const uint8_t* valid,
                           const uint8_t* gt_occluded,
                           const uint8_t* pred_occluded) {
  const __m256i zero = _mm256_setzero_si256();
  const auto load = [](const uint8_t* p) {
    return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p));
  };
  __m256i kept = _mm256_and_si256(_mm256_cmpeq_epi8(load(gt_occluded), zero),
                                  _mm256_cmpeq_epi8(load(pred_occluded), zero));
  if (valid) kept = _mm256_andnot_si256(_mm256_cmpeq_epi8(load(valid), zero), kept);
  return static_cast<uint32_t>(_mm256_movemask_epi8(kept));
}

struct WindowBits {
  uint32_t not_nan = 0, below = 0, inside = 0;
};

// Eight points of the window pass: out[k] = f = max(1e-12, |x|^2), and the bits of f not NaN,
// f < lo and lo <= f <= hi.
template <typename Real>
WindowBits WindowGroup8(const Real* xyz,
                        typename Avx<Real>::V lo,
                        typename Avx<Real>::V hi,
                        Real* out) {
  using A = Avx<Real>;
  using V = typename A::V;
  const V floor = A::Set1(Real(1e-12));
  WindowBits bits;
  for (int g = 0; g < 8 / A::kLanes; ++g) {
    V x, y, z;
    A::LoadXyz(xyz + 3 * A::kLanes * g, x, y, z);
    const V f = A::Max(floor, SquaredNorm<Real>(x, y, z));
    A::Store(out + A::kLanes * g, f);
    const int shift = A::kLanes * g;
    bits.not_nan |= A::Bits(A::template Cmp<_CMP_EQ_OQ>(f, f)) << shift;
    bits.below |= A::Bits(A::template Cmp<_CMP_LT_OQ>(f, lo)) << shift;
    bits.inside |= A::Bits(A::template Cmp<_CMP_LE_OQ>(f, hi)) << shift;
  }
  // lo <= f <= hi is f <= hi and not f < lo: both comparisons are false for NaN.
  bits.inside &= ~bits.below;
  return bits;
}

// Eight int32 lanes of values 0..255 stored as bytes to out[0..8).
inline void StoreBytes8(__m256i counts, uint8_t* out) {
  const __m128i halves =
      _mm_packs_epi32(_mm256_castsi256_si128(counts), _mm256_extracti128_si256(counts, 1));
  _mm_storel_epi64(reinterpret_cast<__m128i*>(out), _mm_packus_epi16(halves, halves));
}

// Four int64 lanes of values 0..255 stored as bytes to out[0..4).
inline void StoreBytes4(__m256i counts, uint8_t* out) {
  const __m128i low = _mm256_castsi256_si128(
      _mm256_permutevar8x32_epi32(counts, _mm256_setr_epi32(0, 2, 4, 6, 0, 2, 4, 6)));
  const __m128i halves = _mm_packs_epi32(low, low);
  const int32_t bytes = _mm_cvtsi128_si32(_mm_packus_epi16(halves, halves));
  std::memcpy(out, &bytes, sizeof(bytes));
}

// Float lanes: the thresholds passed from the bit patterns (tapvid3d.cc's
// StorePassedByExponent, whose comment derives it): clamp(4 - q, 0, 5) with
// q = (bits(d2) & 0x7fffffff) - bits(m2) >> 24, where every lane's m2 is normal and 256 m2 finite.
inline __m256i PassedByExponent(__m256 d2, __m256 m2) {
  const __m256i d2_bits = _mm256_and_si256(_mm256_castps_si256(d2), _mm256_set1_epi32(0x7fffffff));
  const __m256i q = _mm256_srai_epi32(_mm256_sub_epi32(d2_bits, _mm256_castps_si256(m2)), 24);
  return _mm256_min_epi32(
      _mm256_max_epi32(_mm256_sub_epi32(_mm256_set1_epi32(4), q), _mm256_setzero_si256()),
      _mm256_set1_epi32(5));
}

}  // namespace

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
                  size_t* in) {
  using A = Avx<Real>;
  const typename A::V vlo = A::Set1(lo), vhi = A::Set1(hi);
  const int end = n - n % 8;
  size_t kept_count = 0, below_count = 0, inside_count = *in;
  for (int base = 0; base < end; base += 64) {
    const int len = end - base < 64 ? end - base : 64;
    const uint8_t* v = valid ? valid + base : nullptr;
    uint64_t kept_bits = 0, not_nan = 0, below_bits = 0, inside = 0;
    int k = 0;
    for (; k + 32 <= len; k += 32) {
      kept_bits |= uint64_t{KeptBits32(
                       v ? v + k : nullptr, gt_occluded + base + k, pred_occluded + base + k)}
                   << k;
    }
    for (; k < len; k += 8) {
      kept_bits |=
          uint64_t{KeptBits8(v ? v + k : nullptr, gt_occluded + base + k, pred_occluded + base + k)}
          << k;
    }
    for (k = 0; k < len; k += 8) {
      const WindowBits bits = WindowGroup8(xyz + 3 * (base + k), vlo, vhi, norm2 + base + k);
      not_nan |= uint64_t{bits.not_nan} << k;
      below_bits |= uint64_t{bits.below} << k;
      inside |= uint64_t{bits.inside} << k;
    }
    kept_count += static_cast<size_t>(__builtin_popcountll(kept_bits & not_nan));
    below_count += static_cast<size_t>(__builtin_popcountll(kept_bits & below_bits));
    inside_count = AppendInside(norm2 + base, kept_bits & inside, len, window, inside_count);
  }
  *kept += kept_count;
  *below += below_count;
  *in = inside_count;
  return end;
}

template <bool kFixed, bool kPerPointScale, typename Real>
int ThresholdsPassedAvx2(const Real* g,
                         const Real* p,
                         int n,
                         Real scale,
                         const Real* bound,
                         Real mean_focal,
                         uint8_t* passed) {
  using A = Avx<Real>;
  using V = typename A::V;
  constexpr bool kIsFloat = A::kLanes == 8;
  constexpr int kThresholdCount = 5;
  const V s = A::Set1(scale), focal = A::Set1(mean_focal);
  V bounds[kThresholdCount];
  for (int j = 0; j < kThresholdCount; ++j) bounds[j] = A::Set1(bound[j]);
  const V m2_min = A::Set1(Real(FLT_MIN)), m2_max = A::Set1(Real(FLT_MAX / 256));
  const int end = n - n % A::kLanes;
  for (int k = 0; k < end; k += A::kLanes) {
    V gx, gy, gz, px, py, pz;
    A::LoadXyz(g + 3 * k, gx, gy, gz);
    A::LoadXyz(p + 3 * k, px, py, pz);
    const V point_scale = kPerPointScale ? A::Div(gz, pz) : s;
    const V dx = A::Sub(A::Mul(px, point_scale), gx);
    const V dy = A::Sub(A::Mul(py, point_scale), gy);
    const V dz = A::Sub(A::Mul(pz, point_scale), gz);
    const V d2 = SquaredNorm<Real>(dx, dy, dz);
    const V m = A::Div(gz, focal);
    const V m2 = A::Mul(m, m);
    // As in the SSE2 kernel, the exponent form for float only (for doubles it measured no faster).
    if constexpr (!kFixed && kIsFloat) {
      const V in_range =
          A::And(A::template Cmp<_CMP_GE_OQ>(m2, m2_min), A::template Cmp<_CMP_LE_OQ>(m2, m2_max));
      if (A::Bits(in_range) == 0xffu) {
        StoreBytes8(PassedByExponent(d2, m2), passed + k);
        continue;
      }
    }
    __m256i count = _mm256_setzero_si256();
    for (int j = 0; j < kThresholdCount; ++j) {
      const V below = A::template Cmp<_CMP_LT_OQ>(d2, kFixed ? bounds[j] : A::Mul(bounds[j], m2));
      if constexpr (kIsFloat) {
        count = _mm256_sub_epi32(count, _mm256_castps_si256(below));
      } else {
        count = _mm256_sub_epi64(count, _mm256_castpd_si256(below));
      }
    }
    if constexpr (kIsFloat) {
      StoreBytes8(count, passed + k);
    } else {
      StoreBytes4(count, passed + k);
    }
  }
  return end;
}

template int WindowRunAvx2(const float*,
                           const uint8_t*,
                           const uint8_t*,
                           const uint8_t*,
                           int,
                           float,
                           float,
                           float*,
                           size_t*,
                           size_t*,
                           float*,
                           size_t*);
template int WindowRunAvx2(const double*,
                           const uint8_t*,
                           const uint8_t*,
                           const uint8_t*,
                           int,
                           double,
                           double,
                           double*,
                           size_t*,
                           size_t*,
                           double*,
                           size_t*);
template int ThresholdsPassedAvx2<false, false>(
    const float*, const float*, int, float, const float*, float, uint8_t*);
template int ThresholdsPassedAvx2<false, true>(
    const float*, const float*, int, float, const float*, float, uint8_t*);
template int ThresholdsPassedAvx2<true, false>(
    const float*, const float*, int, float, const float*, float, uint8_t*);
template int ThresholdsPassedAvx2<true, true>(
    const float*, const float*, int, float, const float*, float, uint8_t*);
template int ThresholdsPassedAvx2<false, false>(
    const double*, const double*, int, double, const double*, double, uint8_t*);
template int ThresholdsPassedAvx2<false, true>(
    const double*, const double*, int, double, const double*, double, uint8_t*);
template int ThresholdsPassedAvx2<true, false>(
    const double*, const double*, int, double, const double*, double, uint8_t*);
template int ThresholdsPassedAvx2<true, true>(
    const double*, const double*, int, double, const double*, double, uint8_t*);

}  // namespace lt3d::metrics::simd
