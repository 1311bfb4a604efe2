#include "lifting/lift_kernels.h"

#include <cmath>
#include <limits>

#include "core/error.h"

#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace lt3d {

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// The reference: one point with Intrinsics::Unproject and Rigid3::operator*.
inline void BackProjectPoint(const LiftCameras& cams,
                             int t,
                             const float* uv,
                             float z,
                             float* xyz,
                             DepthOrigin* origin) {
  const double u = uv[0], v = uv[1], depth = z;
  if (std::isfinite(u) && std::isfinite(v) && std::isfinite(depth)) {
    const Eigen::Vector3d x_in_world =
        cams.world_from_cam[t] * cams.intrinsics[t].Unproject(u, v, depth);
    for (int k = 0; k < 3; ++k) xyz[k] = static_cast<float>(x_in_world[k]);
  } else {
    // A point whose pixel is not finite cannot be back-projected whatever its depth.
    xyz[0] = xyz[1] = xyz[2] = kNaN;
  }
  if (std::isnan(xyz[0])) *origin = DepthOrigin::kNone;
}

void BackProjectScalar(const LiftCameras& cams,
                       int t,
                       const float* uv,
                       const float* z,
                       size_t n,
                       float* xyz,
                       DepthOrigin* origin) {
  for (size_t k = 0; k < n; ++k) {
    BackProjectPoint(cams, t, uv + 2 * k, z[k], xyz + 3 * k, origin + k);
    if (++t == cams.num_frames) t = 0;
  }
}

#if defined(__x86_64__)
// Lanes whose value is finite (NaN and infinities fail the comparison).
__attribute__((target("avx2"))) inline __m256d Finite(__m256d x) {
  const __m256d abs = _mm256_andnot_pd(_mm256_set1_pd(-0.0), x);
  return _mm256_cmp_pd(abs, _mm256_set1_pd(std::numeric_limits<double>::infinity()), _CMP_LT_OQ);
}

// Four points at a time: the scalar path's operations lane by lane (Unproject: (u - cx) / fx * z;
// Eigen's q * x: c = q.vec x x, c += c, x + w * c + q.vec x c; then + t), the three coordinates
// interleaved back to x y z x y z ... with shuffles.
__attribute__((target("avx2"))) void BackProjectAvx2(const LiftCameras& cams,
                                                     int t,
                                                     const float* uv,
                                                     const float* z,
                                                     size_t n,
                                                     float* xyz,
                                                     DepthOrigin* origin) {
  const __m256i deinterleave = _mm256_setr_epi32(0, 2, 4, 6, 1, 3, 5, 7);
  const __m256d nan = _mm256_set1_pd(std::numeric_limits<double>::quiet_NaN());
  size_t k = 0;
  for (; k + 4 <= n; k += 4) {
    const __m256 uv8 = _mm256_permutevar8x32_ps(_mm256_loadu_ps(uv + 2 * k), deinterleave);
    const __m256d u = _mm256_cvtps_pd(_mm256_castps256_ps128(uv8));
    const __m256d v = _mm256_cvtps_pd(_mm256_extractf128_ps(uv8, 1));
    const __m256d zc = _mm256_cvtps_pd(_mm_loadu_ps(z + k));
    const __m256d ok = _mm256_and_pd(_mm256_and_pd(Finite(u), Finite(v)), Finite(zc));
    const __m256d xc = _mm256_mul_pd(
        _mm256_div_pd(_mm256_sub_pd(u, _mm256_loadu_pd(&cams.cx[t])), _mm256_loadu_pd(&cams.fx[t])),
        zc);
    const __m256d yc = _mm256_mul_pd(
        _mm256_div_pd(_mm256_sub_pd(v, _mm256_loadu_pd(&cams.cy[t])), _mm256_loadu_pd(&cams.fy[t])),
        zc);
    const __m256d qx = _mm256_loadu_pd(&cams.qx[t]), qy = _mm256_loadu_pd(&cams.qy[t]);
    const __m256d qz = _mm256_loadu_pd(&cams.qz[t]), qw = _mm256_loadu_pd(&cams.qw[t]);
    __m256d cx = _mm256_sub_pd(_mm256_mul_pd(qy, zc), _mm256_mul_pd(qz, yc));
    __m256d cy = _mm256_sub_pd(_mm256_mul_pd(qz, xc), _mm256_mul_pd(qx, zc));
    __m256d cz = _mm256_sub_pd(_mm256_mul_pd(qx, yc), _mm256_mul_pd(qy, xc));
    cx = _mm256_add_pd(cx, cx);
    cy = _mm256_add_pd(cy, cy);
    cz = _mm256_add_pd(cz, cz);
    const __m256d dx = _mm256_sub_pd(_mm256_mul_pd(qy, cz), _mm256_mul_pd(qz, cy));
    const __m256d dy = _mm256_sub_pd(_mm256_mul_pd(qz, cx), _mm256_mul_pd(qx, cz));
    const __m256d dz = _mm256_sub_pd(_mm256_mul_pd(qx, cy), _mm256_mul_pd(qy, cx));
    const __m256d wx = _mm256_add_pd(
        _mm256_add_pd(_mm256_add_pd(xc, _mm256_mul_pd(qw, cx)), dx), _mm256_loadu_pd(&cams.tx[t]));
    const __m256d wy = _mm256_add_pd(
        _mm256_add_pd(_mm256_add_pd(yc, _mm256_mul_pd(qw, cy)), dy), _mm256_loadu_pd(&cams.ty[t]));
    const __m256d wz = _mm256_add_pd(
        _mm256_add_pd(_mm256_add_pd(zc, _mm256_mul_pd(qw, cz)), dz), _mm256_loadu_pd(&cams.tz[t]));
    const __m128 X = _mm256_cvtpd_ps(_mm256_blendv_pd(nan, wx, ok));
    const __m128 Y = _mm256_cvtpd_ps(_mm256_blendv_pd(nan, wy, ok));
    const __m128 Z = _mm256_cvtpd_ps(_mm256_blendv_pd(nan, wz, ok));
    // (x0 y0 z0 x1) (y1 z1 x2 y2) (z2 x3 y3 z3)
    const __m128 xy_lo = _mm_unpacklo_ps(X, Y), xy_hi = _mm_unpackhi_ps(X, Y);
    const __m128 zx_01 = _mm_shuffle_ps(Z, X, _MM_SHUFFLE(1, 1, 0, 0));
    const __m128 yz_11 = _mm_shuffle_ps(Y, Z, _MM_SHUFFLE(1, 1, 1, 1));
    const __m128 zx_23 = _mm_shuffle_ps(Z, X, _MM_SHUFFLE(3, 3, 2, 2));
    const __m128 yz_33 = _mm_shuffle_ps(Y, Z, _MM_SHUFFLE(3, 3, 3, 3));
    float* out = xyz + 3 * k;
    _mm_storeu_ps(out, _mm_shuffle_ps(xy_lo, zx_01, _MM_SHUFFLE(2, 0, 1, 0)));
    _mm_storeu_ps(out + 4, _mm_shuffle_ps(yz_11, xy_hi, _MM_SHUFFLE(1, 0, 2, 0)));
    _mm_storeu_ps(out + 8, _mm_shuffle_ps(zx_23, yz_33, _MM_SHUFFLE(2, 0, 2, 0)));
    const int none = _mm_movemask_ps(_mm_cmpunord_ps(X, X));
    if (none != 0) {
      for (int j = 0; j < 4; ++j) {
        if (none >> j & 1) origin[k + j] = DepthOrigin::kNone;
      }
    }
    t += 4;
    while (t >= cams.num_frames) t -= cams.num_frames;
  }
  BackProjectScalar(cams, t, uv + 2 * k, z + k, n - k, xyz + 3 * k, origin + k);
}
#endif

}  // namespace

LiftCameras::LiftCameras(const std::vector<Camera>& cams)
    : num_frames(static_cast<int>(cams.size())) {
  for (const Camera& cam : cams) {
    intrinsics.push_back(cam.intrinsics);
    world_from_cam.push_back(cam.WorldFromCam());
  }
  const int padded = num_frames > 0 ? num_frames + 3 : 0;
  for (int t = 0; t < padded; ++t) {
    const int f = t % num_frames;
    const Intrinsics& k = intrinsics[f];
    const Rigid3& pose = world_from_cam[f];
    fx.push_back(k.fx);
    fy.push_back(k.fy);
    cx.push_back(k.cx);
    cy.push_back(k.cy);
    qx.push_back(pose.rotation.x());
    qy.push_back(pose.rotation.y());
    qz.push_back(pose.rotation.z());
    qw.push_back(pose.rotation.w());
    tx.push_back(pose.translation.x());
    ty.push_back(pose.translation.y());
    tz.push_back(pose.translation.z());
  }
}

void BackProjectRun(const LiftCameras& cams,
                    int t0,
                    const float* uv,
                    const float* z,
                    size_t n,
                    float* xyz,
                    DepthOrigin* origin,
                    KernelPath path) {
  if (n == 0) return;
  LT3D_ASSERT_MSG(t0 >= 0 && t0 < cams.num_frames, "frame {} of {}", t0, cams.num_frames);
  LT3D_ASSERT_MSG(KernelPathAvailable(path), "the AVX2 lifting kernel needs an AVX2 CPU");
#if defined(__x86_64__)
  if (RunsAvx2(path)) {
    BackProjectAvx2(cams, t0, uv, z, n, xyz, origin);
    return;
  }
#endif
  BackProjectScalar(cams, t0, uv, z, n, xyz, origin);
}

}  // namespace lt3d
