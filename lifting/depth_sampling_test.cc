#include "lifting/depth_sampling.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <random>
#include <vector>

#include <catch2/catch.hpp>

#include "core/error.h"

namespace lt3d {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

cv::Mat MakeMap(int width, int height, const std::vector<float>& row_major) {
  cv::Mat m(height, width, CV_32FC1);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) m.at<float>(y, x) = row_major[y * width + x];
  }
  return m;
}

DepthSampleOptions Mode(Interp interp) {
  DepthSampleOptions o;
  o.interp = interp;
  return o;
}

float Sample(const cv::Mat& m, float u, float v, Interp interp, std::optional<float> prev = {}) {
  const DepthSample s = SampleDepth(DepthView::FromMat(m), u, v, Mode(interp), prev);
  REQUIRE(s.z.has_value());
  return *s.z;
}

bool HasDepth(const cv::Mat& m, float u, float v, const DepthSampleOptions& o) {
  return SampleDepth(DepthView::FromMat(m), u, v, o).z.has_value();
}

// A straightforward double-precision reading of the rules in depth_sampling.h, to check the
// fast kernels against on random inputs.
std::optional<double> ReferenceSample(
    const cv::Mat& m, double u, double v, const DepthSampleOptions& o, double prev) {
  auto valid = [&](int x, int y) {
    if (x < 0 || y < 0 || x >= m.cols || y >= m.rows) return false;
    const float z = m.at<float>(y, x);
    return std::isfinite(z) && z > 0 && z <= o.max_depth_m;
  };
  if (!(u >= -0.5 && v >= -0.5 && u < m.cols - 0.5 && v < m.rows - 0.5)) return std::nullopt;
  auto nearest = [&]() -> std::optional<double> {
    const int xr = static_cast<int>(std::floor(u + 0.5)),
              yr = static_cast<int>(std::floor(v + 0.5));
    if (valid(xr, yr)) return m.at<float>(yr, xr);
    std::optional<double> best;
    double best_d2 = 2;
    for (int y = yr - 1; y <= yr + 1; ++y) {
      for (int x = xr - 1; x <= xr + 1; ++x) {
        const double d2 = (x - u) * (x - u) + (y - v) * (y - v);
        if (valid(x, y) && d2 <= 1 && d2 < best_d2) {
          best_d2 = d2;
          best = m.at<float>(y, x);
        }
      }
    }
    return best;
  };
  if (o.interp == Interp::kNearest) return nearest();
  const int x0 = static_cast<int>(std::floor(u)), y0 = static_cast<int>(std::floor(v));
  struct Corner {
    int x, y;
    double w;
  };
  const double ax = u - x0, ay = v - y0;
  const Corner corners[4] = {{x0, y0, (1 - ax) * (1 - ay)},
                             {x0 + 1, y0, ax * (1 - ay)},
                             {x0, y0 + 1, (1 - ax) * ay},
                             {x0 + 1, y0 + 1, ax * ay}};
  std::vector<double> zs;
  double num = 0, den = 0;
  for (const Corner& c : corners) {
    if (!valid(c.x, c.y)) continue;
    const double z = m.at<float>(c.y, c.x);
    zs.push_back(z);
    if (c.w > 0) {
      num += c.w * z;
      den += c.w;
    }
  }
  if (o.interp == Interp::kEdgeAware && zs.size() >= 2) {
    const double lo = *std::min_element(zs.begin(), zs.end());
    const double hi = *std::max_element(zs.begin(), zs.end());
    if (hi > lo * o.edge_ratio || hi - lo > o.edge_range_m) {
      if (std::isnan(prev)) return nearest();
      double best = zs[0];
      for (double z : zs) {
        if (std::abs(z - prev) < std::abs(best - prev)) best = z;
      }
      return best;
    }
  }
  if (den <= 0) return std::nullopt;
  return num / den;
}

TEST_CASE("ParseInterp accepts the three names and rejects others") {
  for (Interp interp : {Interp::kBilinear, Interp::kNearest, Interp::kEdgeAware}) {
    CHECK(ParseInterp(InterpName(interp)) == interp);
  }
  CHECK(ParseInterp("edge-aware") == Interp::kEdgeAware);
  CHECK_THROWS_AS(ParseInterp("bicubic"), InvalidArgument);
  CHECK_THROWS_WITH(ParseInterp(""), Catch::Contains("bilinear, nearest or edge-aware"));
}

TEST_CASE("DepthSampleOptions::Validate rejects bad thresholds") {
  CHECK(DepthSampleOptions().Validate().empty());
  DepthSampleOptions o;
  o.max_depth_m = 0;
  CHECK_FALSE(o.Validate().empty());
  o = DepthSampleOptions();
  o.max_depth_m = kInf;
  CHECK_FALSE(o.Validate().empty());
  o = DepthSampleOptions();
  o.edge_ratio = 0.9f;
  CHECK_FALSE(o.Validate().empty());
  o = DepthSampleOptions();
  o.edge_range_m = -1;
  CHECK_FALSE(o.Validate().empty());
}

TEST_CASE("DepthView::FromMat requires CV_32FC1") {
  CHECK_THROWS_AS(DepthView::FromMat(cv::Mat()), InvalidArgument);
  CHECK_THROWS_AS(DepthView::FromMat(cv::Mat(4, 4, CV_64FC1)), InvalidArgument);
  cv::Mat big(10, 12, CV_32FC1, cv::Scalar(1));
  const DepthView roi = DepthView::FromMat(big(cv::Rect(2, 3, 5, 4)));
  CHECK(roi.width == 5);
  CHECK(roi.height == 4);
  CHECK(roi.stride == 12);
}

TEST_CASE("bilinear reproduces a plane exactly and nearest reads the containing pixel") {
  // z = 2 + 0.01 x + 0.02 y: bilinear interpolation is exact on affine functions.
  const int w = 40, h = 30;
  cv::Mat plane(h, w, CV_32FC1);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) plane.at<float>(y, x) = 2.0f + 0.01f * x + 0.02f * y;
  }
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> ud(0.0f, w - 1.0f), vd(0.0f, h - 1.0f);
  for (int k = 0; k < 200; ++k) {
    const float u = ud(rng), v = vd(rng);
    CHECK(Sample(plane, u, v, Interp::kBilinear) ==
          Approx(2.0 + 0.01 * u + 0.02 * v).epsilon(1e-6));
    // A plane has no discontinuity: edge-aware equals bilinear.
    CHECK(Sample(plane, u, v, Interp::kEdgeAware) == Sample(plane, u, v, Interp::kBilinear));
    const int xr = static_cast<int>(std::floor(u + 0.5f)),
              yr = static_cast<int>(std::floor(v + 0.5f));
    CHECK(Sample(plane, u, v, Interp::kNearest) == plane.at<float>(yr, xr));
  }
  // Pixel centres read the pixel; halves round up for nearest.
  CHECK(Sample(plane, 3, 4, Interp::kBilinear) == plane.at<float>(4, 3));
  CHECK(Sample(plane, 3.5f, 4.5f, Interp::kNearest) == plane.at<float>(5, 4));
  CHECK(Sample(plane, 3.49f, 4.49f, Interp::kNearest) == plane.at<float>(4, 3));
}

TEST_CASE("bilinear renormalises over valid corners for every invalid-depth rule") {
  DepthSampleOptions o = Mode(Interp::kBilinear);
  o.max_depth_m = 100.0f;
  // Corner (1, 1) invalid in each of the five ways; position (0.25, 0.75) has weights
  // 0.1875, 0.0625, 0.5625 on the valid corners (1, 2, 3) and 0.1875 on the invalid one.
  const double expected = (0.1875 * 1 + 0.0625 * 2 + 0.5625 * 3) / 0.8125;
  for (float bad : {0.0f, -1.0f, kNaN, kInf, -kInf, 150.0f}) {
    INFO("invalid value " << bad);
    const cv::Mat m = MakeMap(2, 2, {1, 2, 3, bad});
    const DepthSample s = SampleDepth(DepthView::FromMat(m), 0.25f, 0.75f, o);
    REQUIRE(s.z.has_value());
    CHECK(*s.z == Approx(expected).epsilon(1e-6));
    // Centre of the invalid pixel: only it has positive weight, so there is no depth.
    CHECK_FALSE(HasDepth(m, 1, 1, o));
  }
  // At the range limit itself the pixel is valid.
  CHECK(SampleDepth(DepthView::FromMat(MakeMap(2, 2, {100, 100, 100, 100})), 0.5f, 0.5f, o).z ==
        100.0f);
  // All four invalid: no depth, never z = 0.
  const cv::Mat none = MakeMap(2, 2, {0, kNaN, -3, kInf});
  for (Interp interp : {Interp::kBilinear, Interp::kNearest, Interp::kEdgeAware}) {
    CHECK_FALSE(HasDepth(none, 0.5f, 0.5f, Mode(interp)));
  }
}

TEST_CASE("positions outside the map or not finite have no depth, border cells use in-map pixels") {
  const cv::Mat m = MakeMap(3, 2, {1, 2, 3, 4, 5, 6});
  for (Interp interp : {Interp::kBilinear, Interp::kNearest, Interp::kEdgeAware}) {
    INFO(InterpName(interp));
    const DepthSampleOptions o = Mode(interp);
    CHECK_FALSE(HasDepth(m, -0.51f, 0, o));
    CHECK_FALSE(HasDepth(m, 0, -0.51f, o));
    CHECK_FALSE(HasDepth(m, 2.5f, 0, o));
    CHECK_FALSE(HasDepth(m, 0, 1.5f, o));
    CHECK_FALSE(HasDepth(m, kNaN, 0, o));
    CHECK_FALSE(HasDepth(m, 0, kInf, o));
    CHECK(HasDepth(m, -0.5f, -0.5f, o));
  }
  // Left of the first column only column 0 is in the map: (-0.3, 0.5) blends 1 and 4 equally.
  CHECK(Sample(m, -0.3f, 0.5f, Interp::kBilinear) == Approx(2.5));
  // Below the last row and right of the last column only pixel (2, 1) is left.
  CHECK(Sample(m, 2.4f, 1.4f, Interp::kBilinear) == Approx(6.0));
}

TEST_CASE("nearest falls back to the nearest valid pixel within 1 px") {
  // 3x3 with an invalid centre.
  const cv::Mat m = MakeMap(3, 3, {11, 12, 13, 21, 0, 23, 31, 32, 33});
  // (1.2, 1.0): right neighbour at 0.8 px, left at 1.2 px.
  CHECK(Sample(m, 1.2f, 1.0f, Interp::kNearest) == 23.0f);
  // (1.0, 1.3): lower neighbour at 0.7 px.
  CHECK(Sample(m, 1.0f, 1.3f, Interp::kNearest) == 32.0f);
  // (0.6, 0.6) rounds to the invalid centre; (1, 0) and (0, 1) tie at 0.72 px, nearer than the
  // diagonal (0, 0) at 0.85 px, and (1, 0) comes first in row-major order.
  CHECK(Sample(m, 0.6f, 0.6f, Interp::kNearest) == 12.0f);
  // At the centre the 4 neighbours tie at exactly 1 px: the first in row-major order wins.
  CHECK(Sample(m, 1.0f, 1.0f, Interp::kNearest) == 12.0f);
  // Only a diagonal is valid and it is 1.41 px away from the centre: no depth.
  const cv::Mat diagonal_only = MakeMap(3, 3, {5, 0, 0, 0, 0, 0, 0, 0, 0});
  CHECK_FALSE(HasDepth(diagonal_only, 1.0f, 1.0f, Mode(Interp::kNearest)));
  CHECK(Sample(diagonal_only, 0.6f, 0.6f, Interp::kNearest) == 5.0f);
  // Beyond max range counts as invalid too: (1.6, 1.0) rounds to 23 m, over a 20 m range, and no
  // other valid pixel is within 1 px.
  DepthSampleOptions o = Mode(Interp::kNearest);
  o.max_depth_m = 20.0f;
  CHECK(Sample(m, 1.6f, 1.0f, Interp::kNearest) == 23.0f);
  CHECK_FALSE(HasDepth(m, 1.6f, 1.0f, o));
  const cv::Mat far_centre = MakeMap(3, 3, {11, 12, 13, 21, 30, 23, 31, 32, 33});
  o.max_depth_m = 25.0f;
  CHECK(*SampleDepth(DepthView::FromMat(far_centre), 1.1f, 1.0f, o).z == 23.0f);
}

TEST_CASE("edge-aware picks the corner closest to the previous depth at a step") {
  // Foreground at 1 m on columns 0-1, background at 5 m on columns 2-3.
  const cv::Mat step = MakeMap(4, 2, {1, 1, 5, 5, 1, 1, 5, 5});
  const DepthView view = DepthView::FromMat(step);
  const DepthSampleOptions o = Mode(Interp::kEdgeAware);
  // Halfway across the boundary bilinear gives 3 m, a depth of neither surface.
  CHECK(Sample(step, 1.5f, 0.5f, Interp::kBilinear) == Approx(3.0));
  DepthSample s = SampleDepth(view, 1.5f, 0.5f, o, 1.2f);
  CHECK(s.at_discontinuity);
  CHECK(*s.z == 1.0f);
  CHECK(*SampleDepth(view, 1.5f, 0.5f, o, 4.0f).z == 5.0f);
  // Without a previous depth: the nearest pixel ((1.6, 0.5) rounds to column 2).
  s = SampleDepth(view, 1.6f, 0.5f, o);
  CHECK(s.at_discontinuity);
  CHECK(*s.z == 5.0f);
  CHECK(*SampleDepth(view, 1.4f, 0.5f, o).z == 1.0f);
  // Away from the boundary the 4 pixels agree: bilinear, no discontinuity.
  s = SampleDepth(view, 0.5f, 0.5f, o, 5.0f);
  CHECK_FALSE(s.at_discontinuity);
  CHECK(*s.z == 1.0f);
}

TEST_CASE("edge-aware thresholds: ratio and optional range") {
  // 2.0 vs 2.1 m: ratio 1.05, under the default 1.1, so bilinear.
  const cv::Mat slope = MakeMap(2, 1, {2.0f, 2.1f});
  const DepthView view = DepthView::FromMat(slope);
  DepthSampleOptions o = Mode(Interp::kEdgeAware);
  DepthSample s = SampleDepth(view, 0.5f, 0.0f, o, 2.0f);
  CHECK_FALSE(s.at_discontinuity);
  CHECK(*s.z == Approx(2.05));
  o.edge_ratio = 1.04f;
  s = SampleDepth(view, 0.5f, 0.0f, o, 2.09f);
  CHECK(s.at_discontinuity);
  CHECK(*s.z == 2.1f);
  o.edge_ratio = 2.0f;
  o.edge_range_m = 0.05f;  // 0.1 m apart: over the range bound
  s = SampleDepth(view, 0.5f, 0.0f, o, 1.5f);
  CHECK(s.at_discontinuity);
  CHECK(*s.z == 2.0f);
  // Invalid corners take no part in the test: one valid corner is never a discontinuity.
  const cv::Mat one_valid = MakeMap(2, 2, {3.0f, 0.0f, kNaN, kInf});
  s = SampleDepth(DepthView::FromMat(one_valid), 0.3f, 0.3f, Mode(Interp::kEdgeAware), 9.0f);
  CHECK_FALSE(s.at_discontinuity);
  CHECK(*s.z == Approx(3.0));
}

TEST_CASE("fast kernels match a double-precision reference on random maps with holes") {
  std::mt19937 rng(12345);
  const int w = 23, h = 17;
  cv::Mat m(h, w, CV_32FC1);
  std::uniform_real_distribution<float> depth(0.5f, 12.0f), unit(0.0f, 1.0f);
  const float bad[] = {0.0f, -2.0f, kNaN, kInf, 60.0f};
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      // Piecewise surfaces (steps every 5 columns) with 20% invalid pixels of every kind.
      float z = depth(rng) * 0.1f + static_cast<float>(1 + (x / 5) * 3);
      if (unit(rng) < 0.2f) z = bad[static_cast<int>(unit(rng) * 4.999f)];
      m.at<float>(y, x) = z;
    }
  }
  const DepthView view = DepthView::FromMat(m);
  std::uniform_real_distribution<float> ud(-0.7f, w - 0.3f), vd(-0.7f, h - 0.3f);
  std::uniform_real_distribution<float> prev_d(0.0f, 16.0f);
  for (Interp interp : {Interp::kBilinear, Interp::kNearest, Interp::kEdgeAware}) {
    DepthSampleOptions o = Mode(interp);
    o.max_depth_m = 50.0f;
    const size_t n = 4000;
    std::vector<float> uv(2 * n), prev(n), z(n);
    std::vector<uint8_t> has(n), edge(n);
    for (size_t k = 0; k < n; ++k) {
      uv[2 * k] = ud(rng);
      uv[2 * k + 1] = vd(rng);
      prev[k] = k % 3 == 0 ? kNaN : prev_d(rng);
    }
    SampleDepths(view, uv.data(), n, o, prev.data(), z.data(), has.data(), edge.data());
    size_t num_with_depth = 0;
    for (size_t k = 0; k < n; ++k) {
      INFO(InterpName(interp) << " at (" << uv[2 * k] << ", " << uv[2 * k + 1] << ")");
      const std::optional<double> ref = ReferenceSample(m, uv[2 * k], uv[2 * k + 1], o, prev[k]);
      REQUIRE(has[k] == ref.has_value());
      const std::optional<float> prev_k =
          std::isnan(prev[k]) ? std::nullopt : std::optional<float>(prev[k]);
      const DepthSample single = SampleDepth(view, uv[2 * k], uv[2 * k + 1], o, prev_k);
      REQUIRE(single.z.has_value() == ref.has_value());
      CHECK(edge[k] == single.at_discontinuity);
      if (!ref) {
        CHECK(std::isnan(z[k]));
        continue;
      }
      ++num_with_depth;
      CHECK(z[k] == Approx(*ref).epsilon(1e-5));
      CHECK(*single.z == z[k]);
    }
    // The map is mostly valid: most positions have depth, and some do not.
    CHECK(num_with_depth > n / 2);
    CHECK(num_with_depth < n);
  }
}

}  // namespace
}  // namespace lt3d

namespace lt3d {
namespace {

// The bilinear mode's two paths on the same positions, compared bit for bit.
bool SameBilinearBits(const cv::Mat& depth,
                      const std::vector<float>& uv,
                      float max_depth_m,
                      std::vector<float>* scalar_out) {
  const DepthView view = DepthView::FromMat(depth);
  const size_t n = uv.size() / 2;
  std::vector<float> scalar(n, -1.0f), avx2(n, -2.0f);
  SampleBilinear(view, uv.data(), n, max_depth_m, scalar.data(), KernelPath::kScalar);
  SampleBilinear(view, uv.data(), n, max_depth_m, avx2.data(), KernelPath::kAvx2);
  if (scalar_out) *scalar_out = scalar;
  return std::memcmp(scalar.data(), avx2.data(), n * sizeof(float)) == 0;
}

TEST_CASE("bilinear's AVX2 path gives the scalar path's bits on holes, borders and bad positions") {
  if (!KernelPathAvailable(KernelPath::kAvx2)) {
    WARN("no AVX2 on this CPU: only the scalar path runs");
    return;
  }
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  const float bad_depth[] = {0.0f, -0.0f, -2.0f, kNaN, kInf, -kInf, 1e-42f, 80.0f};
  // Maps down to one pixel (no fast region), with a hole in one pixel of four; a sub-matrix so
  // that the row stride is not the width.
  for (auto [width, height] : {std::pair{1, 1}, {2, 1}, {1, 3}, {2, 2}, {3, 5}, {37, 23}}) {
    cv::Mat full(height + 2, width + 3, CV_32FC1);
    for (int y = 0; y < full.rows; ++y) {
      for (int x = 0; x < full.cols; ++x) {
        full.at<float>(y, x) = unit(rng) < 0.25f ? bad_depth[rng() % 8] : 0.5f + 10 * unit(rng);
      }
    }
    const cv::Mat depth = full(cv::Rect(1, 1, width, height));
    // Random positions across and past the map, exact pixel centres and cell edges, the map's
    // bounds and the values next to them, and positions that are not finite.
    std::vector<float> uv;
    for (int k = 0; k < 3000; ++k) {
      uv.push_back(-1.5f + (width + 2) * unit(rng));
      uv.push_back(-1.5f + (height + 2) * unit(rng));
    }
    const float w = static_cast<float>(width), h = static_cast<float>(height);
    const float special_u[] = {-0.5f, std::nextafter(-0.5f, 0.0f), -0.0f, 0.0f, 0.5f, 1.0f,
                               w - 1.0f, std::nextafter(w - 1.0f, 0.0f), w - 0.5f,
                               std::nextafter(w - 0.5f, 0.0f), kNaN, kInf, -kInf, 1e-40f};
    const float special_v[] = {-0.5f, std::nextafter(-0.5f, 0.0f), -0.0f, 0.0f, 0.5f, 1.0f,
                               h - 1.0f, std::nextafter(h - 1.0f, 0.0f), h - 0.5f,
                               std::nextafter(h - 0.5f, 0.0f), kNaN, kInf, -kInf, 1e-40f};
    for (float u : special_u) {
      for (float v : special_v) {
        uv.push_back(u);
        uv.push_back(v);
      }
    }
    for (int x = 0; x < width; ++x) {
      for (int y = 0; y < height; ++y) {
        uv.push_back(static_cast<float>(x));
        uv.push_back(static_cast<float>(y));
      }
    }
    for (float max_depth_m : {std::numeric_limits<float>::max(), 6.0f}) {
      INFO(width << "x" << height << " map, max depth " << max_depth_m);
      REQUIRE(SameBilinearBits(depth, uv, max_depth_m, nullptr));
    }
  }
  // The comparison sees a wrong answer: the map one pixel to the right (off by one) gives other
  // bits on the same positions, and the 960x540 case has both paths' fast and renormalised lanes.
  cv::Mat big(540, 961, CV_32FC1);
  for (int y = 0; y < big.rows; ++y) {
    for (int x = 0; x < big.cols; ++x) {
      big.at<float>(y, x) = unit(rng) < 0.05f ? kNaN : 1.0f + 0.01f * x + 0.02f * y;
    }
  }
  std::vector<float> uv;
  for (int k = 0; k < 20000; ++k) {
    uv.push_back(959.0f * unit(rng));
    uv.push_back(539.0f * unit(rng));
  }
  std::vector<float> scalar, shifted;
  REQUIRE(SameBilinearBits(big(cv::Rect(0, 0, 960, 540)), uv, 100.0f, &scalar));
  REQUIRE(SameBilinearBits(big(cv::Rect(1, 0, 960, 540)), uv, 100.0f, &shifted));
  REQUIRE(std::memcmp(scalar.data(), shifted.data(), scalar.size() * sizeof(float)) != 0);
  const size_t num_none = std::count_if(scalar.begin(), scalar.end(), [](float z) {
    return std::isnan(z);
  });
  // About 0.05^4 of the positions have no valid corner: some, far from all.
  REQUIRE(num_none < scalar.size() / 100);
}

}  // namespace
}  // namespace lt3d
