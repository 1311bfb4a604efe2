// Hand-made cases with known answers and edge cases (empty, all occluded, one frame, NaN
// predictions), plus property tests of the fast kernels against metrics/reference.h.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <random>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/parallel.h"
#include "metrics/aggregate.h"
#include "metrics/golden.h"
#include "metrics/novel_view.h"
#include "metrics/pointodyssey.h"
#include "metrics/reference.h"
#include "metrics/sceneflow.h"
#include "metrics/seed3d.h"
#include "metrics/tapvid.h"
#include "metrics/tapvid3d.h"
#include "metrics/tapvid3d_simd.h"
#include "tests/test_util.h"

namespace lt3d::metrics {
namespace {

using Catch::Matchers::WithinAbs;

// Arrays of one synthetic video in double precision, track-major.
struct Video {
  int n = 0, T = 0;
  std::vector<double> gt, pred;  // [n][T][dims]
  std::vector<uint8_t> gt_occluded, pred_occluded, valid;
  std::vector<int32_t> query_frame;

  Video(int n_, int T_, int dims) : n(n_), T(T_) {
    gt.assign(static_cast<size_t>(n) * T * dims, 0.0);
    pred = gt;
    gt_occluded.assign(static_cast<size_t>(n) * T, 0);
    pred_occluded = gt_occluded;
    valid.assign(static_cast<size_t>(n) * T, 1);
    query_frame.assign(n, 0);
  }

  Seed3dInput<double> Seed3d() const {
    Seed3dInput<double> in;
    in.num_tracks = n;
    in.num_frames = T;
    in.gt_xyz = gt.data();
    in.pred_xyz = pred.data();
    in.gt_occluded = gt_occluded.data();
    in.pred_occluded = pred_occluded.data();
    in.valid = valid.data();
    in.query_frame = query_frame.data();
    return in;
  }
  Tapvid2dInput<double> Tapvid2d() const {
    Tapvid2dInput<double> in;
    in.num_tracks = n;
    in.num_frames = T;
    in.gt_uv = gt.data();
    in.pred_uv = pred.data();
    in.gt_occluded = gt_occluded.data();
    in.pred_occluded = pred_occluded.data();
    in.valid = valid.data();
    in.query_frame = query_frame.data();
    return in;
  }
  Tapvid3dInput<double> Tapvid3d() const {
    Tapvid3dInput<double> in;
    in.num_tracks = n;
    in.num_frames = T;
    in.gt_xyz = gt.data();
    in.pred_xyz = pred.data();
    in.gt_occluded = gt_occluded.data();
    in.pred_occluded = pred_occluded.data();
    in.valid = valid.data();
    in.query_frame = query_frame.data();
    in.fx = 300;
    in.fy = 320;
    return in;
  }
};

// GT positions in front of a camera (z in [1, 5] m), predictions within a few centimetres to
// tens of centimetres, random flags and queries.
Video RandomVideo3d(std::mt19937& rng, int n, int T) {
  Video v(n, T, 3);
  std::uniform_real_distribution<double> xy(-1, 1), z(1, 5), unit(0, 1);
  std::uniform_int_distribution<int> frame(0, T - 1);
  for (int i = 0; i < n; ++i) {
    const double spread = std::pow(10.0, -2.5 + 2.5 * unit(rng));  // 3 mm .. 1 m
    const double pred_scale = 0.8 + 0.4 * unit(rng);
    for (int t = 0; t < T; ++t) {
      const size_t index = static_cast<size_t>(i) * T + t;
      const double g[3] = {xy(rng), xy(rng), z(rng)};
      for (int d = 0; d < 3; ++d) {
        v.gt[3 * index + d] = g[d];
        v.pred[3 * index + d] = g[d] * pred_scale + spread * (unit(rng) - 0.5);
      }
      v.gt_occluded[index] = unit(rng) < 0.3;
      v.pred_occluded[index] = unit(rng) < 0.3;
      v.valid[index] = unit(rng) < 0.9;
    }
    v.query_frame[i] = frame(rng);
  }
  return v;
}

// A video's input d with other xyz arrays (of any precision) in place of its own.
template <typename Real>
Tapvid3dInput<Real> WithXyz(const Tapvid3dInput<double>& d, const Real* gt, const Real* pred) {
  Tapvid3dInput<Real> in;
  in.num_tracks = d.num_tracks;
  in.num_frames = d.num_frames;
  in.gt_xyz = gt;
  in.pred_xyz = pred;
  in.gt_occluded = d.gt_occluded;
  in.pred_occluded = d.pred_occluded;
  in.valid = d.valid;
  in.query_frame = d.query_frame;
  in.fx = d.fx;
  in.fy = d.fy;
  return in;
}

// Float copies of a video's xyz, as the TrackSet entry points pass them; the flags stay the
// video's, which must outlive this.
struct FloatTapvid3d {
  std::vector<float> gt, pred;
  Tapvid3dInput<float> in;

  explicit FloatTapvid3d(const Video& v)
      : gt(v.gt.begin(), v.gt.end()),
        pred(v.pred.begin(), v.pred.end()),
        in(WithXyz(v.Tapvid3d(), gt.data(), pred.data())) {}
};

void RequireSameValues(const MetricMap& a, const MetricMap& b, double tolerance) {
  REQUIRE(a.size() == b.size());
  for (const auto& [name, value] : a) {
    INFO(name);
    const double other = b.at(name);
    if (std::isnan(value) || std::isnan(other)) {
      CHECK((std::isnan(value) && std::isnan(other)));
    } else {
      CHECK_THAT(value, WithinAbs(other, tolerance));
    }
  }
}

// The scalings the reference computes per video (all but the local neighbourhood).
constexpr Tapvid3dScaling kVideoLevelScalings[] = {Tapvid3dScaling::kNone,
                                                   Tapvid3dScaling::kMedian,
                                                   Tapvid3dScaling::kMean,
                                                   Tapvid3dScaling::kPerTrajectory,
                                                   Tapvid3dScaling::kMedianOnQueries,
                                                   Tapvid3dScaling::kReproduce2d};

// Fast kernel against the reference loop for every scaling the reference covers.
template <typename Real>
void RequireTapvid3dLikeReference(const Tapvid3dInput<Real>& in, double tolerance) {
  for (Tapvid3dScaling scaling : kVideoLevelScalings) {
    for (bool fixed : {false, true}) {
      INFO(Tapvid3dScalingName(scaling) << " fixed=" << fixed);
      Tapvid3dOptions options;
      options.scaling = scaling;
      options.use_fixed_metric_threshold = fixed;
      RequireSameValues(ComputeTapvid3d(in, options).Values(),
                        reference::Tapvid3d(in, options).Values(),
                        tolerance);
    }
  }
}

bool AllNaN(const MetricMap& m) {
  for (const auto& entry : m) {
    if (!std::isnan(entry.second)) return false;
  }
  return true;
}

// Makes every third track of `v` nearly still: each frame within +-1.2 cm per axis of its query
// point, so the moving/static split sees points on both sides of its 1 cm line.
void MakeSomeTracksStill(std::mt19937& rng, Video& v) {
  std::uniform_real_distribution<double> jitter(-0.012, 0.012);
  for (int i = 0; i < v.n; i += 3) {
    const size_t q = static_cast<size_t>(i) * v.T + v.query_frame[i];
    for (int t = 0; t < v.T; ++t) {
      const size_t index = static_cast<size_t>(i) * v.T + t;
      if (index == q) continue;
      for (int d = 0; d < 3; ++d) {
        v.gt[3 * index + d] = v.gt[3 * q + d] + jitter(rng);
        v.pred[3 * index + d] = v.gt[3 * q + d] + jitter(rng);
      }
    }
  }
}

TEST_CASE("seed3d: fast kernel equals the reference loop on random videos", "[property]") {
  std::mt19937 rng(1);
  for (int trial = 0; trial < 40; ++trial) {
    Video v = RandomVideo3d(rng, 1 + trial * 7, 1 + (trial * 13) % 40);
    MakeSomeTracksStill(rng, v);
    Seed3dOptions options;
    options.query_mode = trial % 2 ? QueryMode::kStrided : QueryMode::kFirst;
    options.survival_threshold_m = trial % 3 == 0 ? 0.5 : 0.05;
    RequireSameValues(ComputeSeed3d(v.Seed3d(), options).Values(),
                      reference::Seed3d(v.Seed3d(), options).Values(),
                      1e-12);
  }
}

TEST_CASE("tapvid2d: fast kernel equals the reference loop on random videos", "[property]") {
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> pos(0, 256), noise(-12, 12), unit(0, 1);
  for (int trial = 0; trial < 40; ++trial) {
    Video v(1 + trial * 5, 2 + trial % 30, 2);
    for (size_t k = 0; k < v.gt.size(); ++k) {
      v.gt[k] = pos(rng);
      v.pred[k] = v.gt[k] + noise(rng) * unit(rng);
    }
    for (size_t k = 0; k < v.gt_occluded.size(); ++k) {
      v.gt_occluded[k] = unit(rng) < 0.3;
      v.pred_occluded[k] = unit(rng) < 0.3;
      v.valid[k] = unit(rng) < 0.9;
    }
    for (int i = 0; i < v.n; ++i) v.query_frame[i] = static_cast<int32_t>(unit(rng) * v.T);
    Tapvid2dInput<double> in = v.Tapvid2d();
    in.scale_x = 256.0 / 960;
    in.scale_y = 256.0 / 540;
    const QueryMode mode = trial % 2 ? QueryMode::kStrided : QueryMode::kFirst;
    RequireSameValues(
        ComputeTapvid2d(in, mode).Values(), reference::Tapvid2d(in, mode).Values(), 1e-12);
    // The video-level counts are the sums of the per-track counts.
    TapvidCounts summed;
    for (const TapvidResult& r : ComputeTapvid2dTrackwise(in, mode)) summed += r.counts;
    RequireSameValues(
        TapvidResult::FromCounts(summed).Values(), ComputeTapvid2d(in, mode).Values(), 1e-12);
  }
}

TEST_CASE("tapvid3d: fast kernel equals the reference loop for every video-level scaling",
          "[property]") {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 24; ++trial) {
    const Video v = RandomVideo3d(rng, 1 + trial * 9, 1 + (trial * 11) % 30);
    RequireTapvid3dLikeReference(v.Tapvid3d(), 1e-12);
  }
}

TEST_CASE("metrics: results do not depend on the thread count", "[property]") {
  std::mt19937 rng(4);
  const Video v = RandomVideo3d(rng, 700, 50);
  Seed3dOptions seed_options;
  seed_options.query_mode = QueryMode::kStrided;
  Tapvid3dOptions tap_options;
  SetNumThreads(1);
  const Seed3dResult seed_one = ComputeSeed3d(v.Seed3d(), seed_options);
  const TapvidResult tap_one = ComputeTapvid3d(v.Tapvid3d(), tap_options);
  SetNumThreads(0);
  const Seed3dResult seed_all = ComputeSeed3d(v.Seed3d(), seed_options);
  const TapvidResult tap_all = ComputeTapvid3d(v.Tapvid3d(), tap_options);
  CHECK(seed_one.survival_rate == seed_all.survival_rate);
  CHECK(seed_one.delta_avg == seed_all.delta_avg);
  CHECK(tap_one.average_jaccard == tap_all.average_jaccard);
}

TEST_CASE("metrics: float kernels agree with double kernels", "[property]") {
  std::mt19937 rng(5);
  const Video v = RandomVideo3d(rng, 300, 40);
  const std::vector<float> gt(v.gt.begin(), v.gt.end()), pred(v.pred.begin(), v.pred.end());
  Seed3dInput<float> in;
  in.num_tracks = v.n;
  in.num_frames = v.T;
  in.gt_xyz = gt.data();
  in.pred_xyz = pred.data();
  in.gt_occluded = v.gt_occluded.data();
  in.pred_occluded = v.pred_occluded.data();
  in.valid = v.valid.data();
  in.query_frame = v.query_frame.data();
  RequireSameValues(ComputeSeed3d(in, {}).Values(), ComputeSeed3d(v.Seed3d(), {}).Values(), 2e-3);
}

TEST_CASE("seed3d: hand-made track with known survival and deltas", "[seed3d]") {
  // One track queried at frame 2 of 6; errors by frame (cm): 0, 3, [query], 1.5, 60, 1.
  Video v(1, 6, 3);
  v.query_frame[0] = 2;
  const double errors_m[6] = {0.0, 0.03, 0.0, 0.015, 0.6, 0.01};
  for (int t = 0; t < 6; ++t) v.pred[3 * t] = errors_m[t];
  v.gt_occluded[5] = 1;  // frame 5 is occluded in GT
  Seed3dOptions options;
  SECTION("first: frames 3, 4, 5; the walk dies at frame 4") {
    const Seed3dResult r = ComputeSeed3d(v.Seed3d(), options);
    CHECK(r.counts.mask == 3);
    CHECK(r.occlusion_accuracy == Approx(2.0 / 3));
    CHECK(r.delta[0] == 0.0);           // 1 cm: 1.5 and 60 cm are both out
    CHECK(r.delta[1] == Approx(0.5));   // 2 cm: 1.5 cm in
    CHECK(r.delta_occluded[0] == 0.0);  // 1 cm is not < 1 cm (strict)
    CHECK(r.delta_occluded[1] == 1.0);
    CHECK(r.survival_rate == Approx(1.0 / 3));
  }
  SECTION("strided: backward walk 1, 0 survives both frames") {
    options.query_mode = QueryMode::kStrided;
    const Seed3dResult r = ComputeSeed3d(v.Seed3d(), options);
    CHECK(r.counts.mask == 5);
    CHECK(r.survival_rate == Approx(3.0 / 5));
  }
  SECTION("a smaller survival threshold ends the backward walk at frame 1") {
    options.query_mode = QueryMode::kStrided;
    options.survival_threshold_m = 0.02;
    CHECK(ComputeSeed3d(v.Seed3d(), options).survival_rate == Approx(1.0 / 5));
  }
  SECTION("invalid frames are skipped, not failures") {
    v.valid[4] = 0;
    CHECK(ComputeSeed3d(v.Seed3d(), options).survival_rate == 1.0);
  }
}

TEST_CASE("seed3d: moving and static points, hand-made", "[seed3d]") {
  // One track queried at frame 0 at the origin; the prediction holds it there (the static
  // baseline). GT x by frame (cm): [query] 0, 0.5, 2, 1, 50; frame 4 occluded in GT.
  // Frames 1 and 3 are static (0.5 cm, and exactly 1 cm: "more than 1 cm" is moving), frames 2
  // and 4 moving. Errors equal the GT offsets: 0.5, 2, 1, 50 cm.
  Video v(1, 5, 3);
  const double gt_x_m[5] = {0.0, 0.005, 0.02, 0.01, 0.5};
  for (int t = 0; t < 5; ++t) v.gt[3 * t] = gt_x_m[t];
  v.gt_occluded[4] = 1;
  const Seed3dResult r = ComputeSeed3d(v.Seed3d(), {});
  CHECK(r.counts.visible_by_motion[kStatic] == 2);
  CHECK(r.counts.visible_by_motion[kMoving] == 1);
  CHECK(r.counts.occluded_by_motion[kMoving] == 1);
  CHECK(r.counts.occluded_by_motion[kStatic] == 0);
  // Static: 1 cm holds 0.5 but not 1 (strict) -> 1/2, every larger threshold both.
  CHECK(r.delta_by_motion[kStatic][0] == 0.5);
  CHECK(r.delta_by_motion[kStatic][1] == 1.0);
  CHECK(r.delta_avg_by_motion[kStatic] == Approx(0.9));
  // Moving: 2 cm misses 1 and 2 cm (strict), passes 4, 8, 16 -> 3/5. Had frame 3 (1 cm) been
  // counted as moving it would be (1/2 + 1/2 + 1 + 1 + 1) / 5 = 0.8.
  CHECK(r.delta_by_motion[kMoving][1] == 0.0);
  CHECK(r.delta_by_motion[kMoving][2] == 1.0);
  CHECK(r.delta_avg_by_motion[kMoving] == Approx(0.6));
  CHECK(r.delta_avg_occluded_by_motion[kMoving] == 0.0);       // 50 cm passes nothing
  CHECK(std::isnan(r.delta_avg_occluded_by_motion[kStatic]));  // no occluded static point
  // The unsplit delta over the three visible points: (1/3 + 2/3 + 1 + 1 + 1) / 5.
  CHECK(r.delta_avg == Approx(0.8));
  const MetricMap values = r.Values();
  CHECK(values.at("delta_avg_moving") == Approx(0.6));
  CHECK(values.at("delta_avg_static") == Approx(0.9));
  CHECK(values.at("delta_1cm_static") == 0.5);
  CHECK(values.at("delta_occluded_16cm_moving") == 0.0);
  CHECK(std::isnan(values.at("delta_avg_occluded_static")));
  CHECK(values.at("delta_avg_occluded_moving") == 0.0);
  // The reference loop agrees (its own distance code, not the squared shortcut).
  RequireSameValues(values, reference::Seed3d(v.Seed3d(), Seed3dOptions{}).Values(), 1e-15);

  SECTION("the split follows the query frame, not frame 0") {
    // Queried at frame 2 (x = 2 cm): frames 3 (1 cm away) and 4 are scored ('first' mode);
    // frame 3 is static, frame 4 (48 cm away) moving.
    v.query_frame[0] = 2;
    const Seed3dResult q2 = ComputeSeed3d(v.Seed3d(), {});
    CHECK(q2.counts.visible_by_motion[kStatic] == 1);
    CHECK(q2.counts.visible_by_motion[kMoving] == 0);
    CHECK(q2.counts.occluded_by_motion[kMoving] == 1);
  }
}

TEST_CASE("metrics: an empty video gives NaN everywhere and no crash", "[edge]") {
  const Video v(0, 10, 3);
  CHECK(AllNaN(ComputeSeed3d(v.Seed3d(), {}).Values()));
  CHECK(AllNaN(ComputeTapvid2d(v.Tapvid2d(), QueryMode::kStrided).Values()));
  CHECK(ComputeTapvid2dTrackwise(v.Tapvid2d(), QueryMode::kFirst).empty());
  for (const char* scaling :
       {"none", "median", "mean", "per_trajectory", "median_on_queries", "reproduce_2d"}) {
    Tapvid3dOptions options;
    options.scaling = ParseTapvid3dScaling(scaling);
    CHECK(AllNaN(ComputeTapvid3d(v.Tapvid3d(), options).Values()));
  }
  Pips2Input<double> pips;
  pips.num_frames = 10;
  CHECK(AllNaN(ComputePips2(pips, {}).Values()));
  CHECK(AllNaN(ComputeSceneFlow(SceneFlowInput<double>{}, {}).Values()));
  const TrackSet empty(0, 10);
  Camera camera;
  camera.intrinsics = Intrinsics{500, 500, 320, 240, 640, 480};
  camera.cam_from_world = LookAtCamFromWorld({3, 0, 1}, {0, 0, 0}, {0, 0, 1});
  CHECK(AllNaN(ComputeNovelView(empty, empty, {camera}, {}).Values()));
  CHECK(ComputeSeed3d(empty, empty, {}).ToJson()["delta_avg"].is_null());
}

TEST_CASE("metrics: all points occluded in GT", "[edge]") {
  std::mt19937 rng(6);
  Video v = RandomVideo3d(rng, 5, 8);
  std::fill(v.gt_occluded.begin(), v.gt_occluded.end(), 1);
  const Seed3dResult seed = ComputeSeed3d(v.Seed3d(), {});
  CHECK(std::isnan(seed.delta_avg));
  CHECK(!std::isnan(seed.delta_avg_occluded));
  CHECK(!std::isnan(seed.occlusion_accuracy));
  SECTION("predicted visible: jaccard is 0, pts_within undefined") {
    std::fill(v.pred_occluded.begin(), v.pred_occluded.end(), 0);
    const TapvidResult r = ComputeTapvid3d(v.Tapvid3d(), {});
    CHECK(std::isnan(r.average_pts_within_thresh));
    CHECK(r.average_jaccard == 0.0);
    CHECK(r.occlusion_accuracy == 0.0);
  }
  SECTION("predicted occluded too: jaccard undefined, occlusion accuracy 1") {
    std::fill(v.pred_occluded.begin(), v.pred_occluded.end(), 1);
    const TapvidResult r = ComputeTapvid3d(v.Tapvid3d(), {});
    CHECK(std::isnan(r.average_jaccard));
    CHECK(r.occlusion_accuracy == 1.0);
  }
}

TEST_CASE("metrics: one frame", "[edge]") {
  Video v(3, 1, 3);
  for (int i = 0; i < 3; ++i) v.gt[3 * i + 2] = v.pred[3 * i + 2] = 2.0;
  SECTION("first mode scores nothing after the query") {
    CHECK(AllNaN(ComputeSeed3d(v.Seed3d(), {}).Values()));
    CHECK(AllNaN(ComputeTapvid2d(v.Tapvid2d(), QueryMode::kFirst).Values()));
  }
  SECTION("TAPVid-3D scores the query frame") {
    const TapvidResult r = ComputeTapvid3d(v.Tapvid3d(), {});
    CHECK(r.average_jaccard == 1.0);
    CHECK(r.occlusion_accuracy == 1.0);
  }
}

TEST_CASE("metrics: NaN predictions are misses", "[edge]") {
  Video v(2, 6, 3);
  for (size_t k = 0; k < v.gt.size(); k += 3) v.gt[k + 2] = 2.0;
  std::fill(v.pred.begin(), v.pred.end(), std::nan(""));
  const Seed3dResult seed = ComputeSeed3d(v.Seed3d(), {});
  CHECK(seed.delta_avg == 0.0);
  CHECK(seed.survival_rate == 0.0);
  const TapvidResult tap2 = ComputeTapvid2d(v.Tapvid2d(), QueryMode::kFirst);
  CHECK(tap2.average_pts_within_thresh == 0.0);
  CHECK(tap2.average_jaccard == 0.0);
  for (const char* scaling : {"none", "median", "per_trajectory", "reproduce_2d"}) {
    Tapvid3dOptions options;
    options.scaling = ParseTapvid3dScaling(scaling);
    const TapvidResult r = ComputeTapvid3d(v.Tapvid3d(), options);
    INFO(scaling);
    CHECK(r.average_pts_within_thresh == 0.0);
    CHECK(r.average_jaccard == 0.0);
  }
  // One NaN in an otherwise perfect video costs exactly that point.
  Video w(1, 5, 3);
  for (int t = 0; t < 5; ++t) w.gt[3 * t + 2] = w.pred[3 * t + 2] = 1.0;
  w.pred[3 * 2] = std::nan("");
  CHECK(ComputeSeed3d(w.Seed3d(), {}).delta_avg == Approx(0.75));
}

TEST_CASE("tapvid2d: pixel sizes rescale to 256x256 and queries are excluded", "[tapvid2d]") {
  TrackSet gt(1, 3), pred(1, 3);
  gt.query_frame[0] = 0;
  // 10 px off in x on a 1024-wide frame is 2.5 px at 256: within 4, not within 2.
  for (int t = 0; t < 3; ++t) pred.Uv(0, t) = gt.Uv(0, t) + Eigen::Vector2f(10, 0);
  Tapvid2dOptions options;
  options.image_width = 1024;
  options.image_height = 512;
  const TapvidResult r = ComputeTapvid2d(gt, pred, options);
  CHECK(r.counts.evaluated == 2);
  CHECK(r.pts_within[1] == 0.0);
  CHECK(r.pts_within[2] == 1.0);
  options.image_width = 0;
  CHECK_THROWS_AS(ComputeTapvid2d(gt, pred, options), InvalidArgument);
}

TEST_CASE("tapvid3d: local neighbourhood of isolated tracks is per-trajectory scaling",
          "[tapvid3d]") {
  std::mt19937 rng(7);
  Video v = RandomVideo3d(rng, 12, 10);
  // Tracks 1 m apart, far beyond the 5 cm neighbourhood.
  for (int i = 0; i < v.n; ++i) {
    for (int t = 0; t < v.T; ++t) v.gt[3 * (static_cast<size_t>(i) * v.T + t)] += i;
  }
  std::fill(v.valid.begin(), v.valid.end(), 1);
  Tapvid3dOptions local, per_track;
  local.scaling = Tapvid3dScaling::kLocalNeighborhood;
  per_track.scaling = Tapvid3dScaling::kPerTrajectory;
  const auto a = ComputeTapvid3dTrackwise(v.Tapvid3d(), local);
  const auto b = ComputeTapvid3dTrackwise(v.Tapvid3d(), per_track);
  REQUIRE(a.size() == b.size());
  for (size_t i = 0; i < a.size(); ++i) RequireSameValues(a[i].Values(), b[i].Values(), 1e-12);
  CHECK_THROWS_AS(ComputeTapvid3d(v.Tapvid3d(), local), InvalidArgument);
}

void RequireSameCounts(const TapvidCounts& a, const TapvidCounts& b) {
  CHECK(a.evaluated == b.evaluated);
  CHECK(a.occlusion_correct == b.occlusion_correct);
  CHECK(a.visible == b.visible);
  for (int k = 0; k < kNumThresholds; ++k) {
    INFO("threshold " << k);
    CHECK(a.within[k] == b.within[k]);
    CHECK(a.true_positives[k] == b.true_positives[k]);
    CHECK(a.false_positives[k] == b.false_positives[k]);
  }
}

TEST_CASE("tapvid3d: float track kernel counts exactly like the per-point code", "[tapvid3d]") {
  // Isolated tracks: the local neighbourhood scores each track alone, point by point, with
  // per-trajectory scaling, so both paths must count the same points as passing. 37 frames
  // leave a tail after the multiples of 4 points; some predictions are NaN.
  std::mt19937 rng(8);
  Video v = RandomVideo3d(rng, 16, 37);
  // Tracks 10 m apart, predictions off by 2 mm .. 13 cm around them, so that every threshold
  // splits some track's points.
  std::uniform_real_distribution<double> unit(0, 1);
  for (int i = 0; i < v.n; ++i) {
    const double spread = 0.002 * std::pow(2.0, i % 7);
    for (int t = 0; t < v.T; ++t) {
      const size_t index = static_cast<size_t>(i) * v.T + t;
      v.gt[3 * index] += 10.0 * i;
      for (int d = 0; d < 3; ++d) {
        v.pred[3 * index + d] = v.gt[3 * index + d] + spread * (unit(rng) - 0.5);
      }
    }
  }
  for (size_t k = 0; k < v.pred.size(); k += 97) v.pred[k] = std::nan("");
  const FloatTapvid3d f(v);
  for (bool fixed : {false, true}) {
    INFO("fixed=" << fixed);
    Tapvid3dOptions local, per_track;
    local.scaling = Tapvid3dScaling::kLocalNeighborhood;
    per_track.scaling = Tapvid3dScaling::kPerTrajectory;
    local.use_fixed_metric_threshold = per_track.use_fixed_metric_threshold = fixed;
    const auto a = ComputeTapvid3dTrackwise(f.in, local);
    const auto b = ComputeTapvid3dTrackwise(f.in, per_track);
    REQUIRE(a.size() == b.size());
    for (size_t i = 0; i < a.size(); ++i) {
      INFO("track " << i);
      RequireSameCounts(a[i].counts, b[i].counts);
    }
  }
}

// Runs the TAPVid-3D kernels at one SIMD level while it lives.
struct SimdLevelGuard {
  simd::Level previous;
  explicit SimdLevelGuard(simd::Level level) : previous(simd::SetLevel(level)) {}
  ~SimdLevelGuard() { simd::SetLevel(previous); }
};

// The vector kernels count the depth-adaptive thresholds from bit patterns where m2 = (z_gt /
// mean_focal)^2 is in range; this checks them, point by point, against d2 < x^2 * m2 evaluated
// here as spec/metrics.md writes it, on the values where the bit form could go wrong: distances
// exactly on a threshold and one ulp either side, zero, NaN of either sign (inf - inf gives a
// negative one on x86), infinity, and GT depths whose m2 is zero, subnormal, NaN, infinite or
// so large that 256 * m2 overflows (those groups take the comparisons). A count off by one
// threshold on any point (the nearest wrong answer) changes within[] or true_positives[].
template <typename Real>
void CheckExponentThresholds() {
  using Limits = std::numeric_limits<Real>;
  const Real nan = Limits::quiet_NaN(), inf = Limits::infinity();
  std::vector<Real> gt, pred;  // xyz per point
  auto add = [&](Real gz, Real dx, Real px_override = 0, bool override_x = false) {
    gt.insert(gt.end(), {Real(0.5), Real(-0.25), gz});
    pred.insert(pred.end(), {override_x ? px_override : Real(0.5) + dx, Real(-0.25), gz});
  };
  // Depth 2, focal 1: m2 = 4, thresholds x^2 * 4 on d2 = dx^2 (dx exact powers of two).
  for (Real x : {Real(1), Real(2), Real(4), Real(8), Real(16), Real(32)}) {
    for (Real dx :
         {Real(2) * x, std::nextafter(Real(2) * x, Real(0)), std::nextafter(Real(2) * x, inf)}) {
      add(Real(2), dx);
    }
  }
  add(Real(2), Real(0));
  add(Real(3), Real(0), nan, true);
  add(Real(3), Real(0), std::copysign(nan, Real(-1)), true);
  add(Real(3), Real(0), inf, true);
  add(Real(3), Real(0), -inf, true);
  // inf - inf: GT x infinite too (a NaN distance, m2 still normal).
  gt.insert(gt.end(), {inf, Real(0), Real(3)});
  pred.insert(pred.end(), {inf, Real(0), Real(3)});
  add(Real(1.5), Real(1e-3));
  add(Real(5), Real(7));
  // GT depths outside the bit form's range, each in its own group of 4 and mixed with normal ones.
  const Real max_root = std::sqrt(Limits::max());
  for (Real gz : {Real(0),
                  Limits::denorm_min(),
                  Limits::min(),
                  std::sqrt(Limits::min()) / 2,
                  nan,
                  inf,
                  max_root,
                  max_root / 8,
                  max_root / 32,
                  -Real(3)}) {
    add(gz, Real(0));
    add(gz, gz / 4);
    add(Real(2), Real(1));
    add(Real(2), Real(3));
  }
  const int T = static_cast<int>(gt.size() / 3);
  const std::vector<uint8_t> visible(T, 0);
  Tapvid3dInput<Real> in;
  in.num_tracks = 1;
  in.num_frames = T;
  in.gt_xyz = gt.data();
  in.pred_xyz = pred.data();
  in.gt_occluded = visible.data();
  in.pred_occluded = visible.data();
  in.fx = in.fy = 1;
  Tapvid3dOptions options;
  options.scaling = Tapvid3dScaling::kNone;
  const TapvidCounts counts = AccumulateTapvid3dTrack(in, options, 1.0, 0);
  // Expected: per point, the thresholds passed by the comparisons themselves.
  std::array<double, kNumThresholds> within{};
  for (int t = 0; t < T; ++t) {
    const Real* g = &gt[3 * t];
    const Real* p = &pred[3 * t];
    const Real dx = p[0] * Real(1) - g[0], dy = p[1] * Real(1) - g[1], dz = p[2] * Real(1) - g[2];
    const Real d2 = dx * dx + dy * dy + dz * dz;
    const Real m = g[2] / Real(1);
    const Real m2 = m * m;
    for (int k = 0; k < kNumThresholds; ++k) {
      const Real x2 = static_cast<Real>(kThresholds[k] * kThresholds[k]);
      within[k] += d2 < x2 * m2;
    }
  }
  CHECK(counts.evaluated == T);
  for (int k = 0; k < kNumThresholds; ++k) {
    INFO("threshold " << kThresholds[k] << ", " << T << " points");
    CHECK(counts.within[k] == within[k]);
    CHECK(counts.true_positives[k] == within[k]);
  }
  // The nearest wrong answer is in reach: the boundary points alone move within[] by one.
  CHECK(within[0] > 0);
  CHECK(within[0] < T);
}

TEST_CASE("tapvid3d: vector threshold counts equal the comparisons on edge values", "[tapvid3d]") {
  // Each kernel the CPU can run: AVX2's groups of 8 points hold two of the groups of 4 above.
  std::vector<simd::Level> levels = {simd::Level::kSse2};
  if (simd::Avx2Available()) levels.push_back(simd::Level::kAvx2);
  if (simd::Avx512Available()) levels.push_back(simd::Level::kAvx512);
  for (simd::Level level : levels) {
    INFO("level (0 SSE2, 1 AVX2, 2 AVX-512) " << static_cast<int>(level));
    SimdLevelGuard guard(level);
    CheckExponentThresholds<float>();
    CheckExponentThresholds<double>();
  }
}

TEST_CASE("tapvid3d: thresholds are strict, a point exactly on one misses it", "[tapvid3d]") {
  // Depth 1 m and focal length 1: the thresholds are 1, 2, 4, 8, 16 m, and errors of whole
  // metres are exact in float and double. Eight points, so the float kernel takes its vector
  // path for them.
  Video v(1, 8, 3);
  const double errors[8] = {0.5, 1, 2, 3, 4, 8, 16, 17};
  for (int t = 0; t < 8; ++t) {
    v.gt[3 * t + 2] = v.pred[3 * t + 2] = 1.0;
    v.pred[3 * t] = errors[t];
  }
  const FloatTapvid3d f(v);
  Tapvid3dInput<double> in = v.Tapvid3d();
  Tapvid3dInput<float> in_float = f.in;
  in.fx = in.fy = in_float.fx = in_float.fy = 1;
  Tapvid3dOptions options;
  options.scaling = Tapvid3dScaling::kNone;
  for (const TapvidResult& r : {ComputeTapvid3d(in, options), ComputeTapvid3d(in_float, options)}) {
    CHECK(r.pts_within[0] == 1.0 / 8);
    CHECK(r.pts_within[1] == 2.0 / 8);
    CHECK(r.pts_within[2] == 4.0 / 8);
    CHECK(r.pts_within[3] == 5.0 / 8);
    CHECK(r.pts_within[4] == 6.0 / 8);
  }
}

// The norms nanmedian and nanmean see: floored squared norms (in Real) of the points visible in
// both, NaN skipped, in index order.
template <typename Real>
void KeptNorms(const Video& v,
               const Real* gt,
               const Real* pred,
               std::vector<double>* gt_norms,
               std::vector<double>* pred_norms) {
  auto norm = [](const Real* x) {
    const Real s = x[0] * x[0] + x[1] * x[1] + x[2] * x[2];
    return std::sqrt(static_cast<double>(s < Real(1e-12) ? Real(1e-12) : s));
  };
  for (size_t k = 0; k < v.valid.size(); ++k) {
    if (!v.valid[k] || v.gt_occluded[k] || v.pred_occluded[k]) continue;
    const double g = norm(&gt[3 * k]), p = norm(&pred[3 * k]);
    if (!std::isnan(g)) gt_norms->push_back(g);
    if (!std::isnan(p)) pred_norms->push_back(p);
  }
}

TEST_CASE("tapvid3d: float median and mean scales equal a per-point float computation",
          "[tapvid3d]") {
  std::mt19937 rng(9);
  Video v = RandomVideo3d(rng, 50, 301);
  for (size_t k = 0; k < v.pred.size(); k += 89) v.pred[k] = std::nan("");
  const FloatTapvid3d f(v);
  std::vector<double> gt_norms, pred_norms;
  KeptNorms(v, f.gt.data(), f.pred.data(), &gt_norms, &pred_norms);
  auto mean = [](const std::vector<double>& values) {
    double sum = 0;
    for (double value : values) sum += value;
    return sum / static_cast<double>(values.size());
  };
  const double expected_mean = mean(gt_norms) / mean(pred_norms);
  const double expected_median = NanMedian(gt_norms) / NanMedian(pred_norms);
  CHECK(Tapvid3dTrackScales(f.in, Tapvid3dScaling::kMedian)[0] == expected_median);
  CHECK(Tapvid3dTrackScales(f.in, Tapvid3dScaling::kMean)[0] == expected_mean);
}

TEST_CASE("tapvid3d: the median scale of a large video is exact where a sample misleads",
          "[tapvid3d]") {
  // 512 x 300 points: large enough that the median is first bounded from a strided sample
  // (metrics/tapvid3d.cc). Spikes (norms x100) on every P-th point: for P = 77, the sample's
  // stride on this shape, every sampled point is a spike and the sample's window misses the
  // middle ranks, so the full selection must run; for the other periods it holds.
  for (int period : {0, 76, 77, 154}) {
    INFO("spike period " << period);
    std::mt19937 rng(31);
    Video v = RandomVideo3d(rng, 512, 300);
    std::vector<double> sampled_gt;
    for (size_t k = 0; period > 0 && k < v.valid.size(); k += period) {
      for (int d = 0; d < 3; ++d) v.gt[3 * k + d] *= 100;
      v.valid[k] = 1;
      v.gt_occluded[k] = v.pred_occluded[k] = 0;
      sampled_gt.push_back(std::sqrt(v.gt[3 * k] * v.gt[3 * k] + v.gt[3 * k + 1] * v.gt[3 * k + 1] +
                                     v.gt[3 * k + 2] * v.gt[3 * k + 2]));
    }
    const FloatTapvid3d f(v);
    std::vector<double> gt_norms, pred_norms;
    KeptNorms(v, v.gt.data(), v.pred.data(), &gt_norms, &pred_norms);
    const double expected = NanMedian(gt_norms) / NanMedian(pred_norms);
    // The spikes alone have a GT median 100x the true one: a selection that trusted the sample
    // (all spikes for P = 77) would be off by that much.
    if (period > 0) CHECK(NanMedian(sampled_gt) > 10 * NanMedian(gt_norms));
    CHECK(Tapvid3dTrackScales(v.Tapvid3d(), Tapvid3dScaling::kMedian)[0] == expected);
    std::vector<double> gt_float, pred_float;
    KeptNorms(v, f.gt.data(), f.pred.data(), &gt_float, &pred_float);
    CHECK(Tapvid3dTrackScales(f.in, Tapvid3dScaling::kMedian)[0] ==
          NanMedian(gt_float) / NanMedian(pred_float));
  }
}

TEST_CASE("tapvid3d: the windowed median is exact on odd sizes, NaN points and no valid mask",
          "[tapvid3d]") {
  // 509 x 301 points: the window pass's runs end in a partial block of 16 (its scalar tail)
  // and the last chunk is short; NaN predictions and GT points must drop out of the medians
  // as nanmedian drops them. Every valid flag set equals a null valid mask. A NaN counted as
  // kept, or a tail point skipped, moves a middle rank: the medians below would differ.
  std::mt19937 rng(32);
  Video v = RandomVideo3d(rng, 509, 301);
  for (size_t k = 0; k < v.valid.size(); k += 13) v.pred[3 * k + k % 3] = std::nan("");
  for (size_t k = 5; k < v.valid.size(); k += 29) v.gt[3 * k + 2] = std::nan("");
  for (bool all_valid : {false, true}) {
    INFO("all valid " << all_valid);
    if (all_valid) std::fill(v.valid.begin(), v.valid.end(), 1);
    Tapvid3dInput<double> in = v.Tapvid3d();
    if (all_valid) in.valid = nullptr;
    std::vector<double> gt_norms, pred_norms;
    KeptNorms(v, v.gt.data(), v.pred.data(), &gt_norms, &pred_norms);
    CHECK(Tapvid3dTrackScales(in, Tapvid3dScaling::kMedian)[0] ==
          NanMedian(gt_norms) / NanMedian(pred_norms));
    FloatTapvid3d f(v);
    if (all_valid) f.in.valid = nullptr;
    std::vector<double> gt_float, pred_float;
    KeptNorms(v, f.gt.data(), f.pred.data(), &gt_float, &pred_float);
    CHECK(Tapvid3dTrackScales(f.in, Tapvid3dScaling::kMedian)[0] ==
          NanMedian(gt_float) / NanMedian(pred_float));
  }
}

TEST_CASE("tapvid3d: float kernels agree with the reference loop for every video-level scaling",
          "[property]") {
  std::mt19937 rng(10);
  for (int T : {37, 64, 301}) {
    INFO("T=" << T);
    const Video v = RandomVideo3d(rng, 40, T);
    // The reference works in double: a point on a threshold may count on one side only.
    RequireTapvid3dLikeReference(FloatTapvid3d(v).in, 2e-3);
  }
}

TEST_CASE("tapvid3d: neighbours share the centre track's scale and weight", "[tapvid3d]") {
  // Two tracks 1 cm apart at 2 m depth; track 1's prediction is twice too far, track 0's is exact.
  Video v(2, 1, 3);
  v.gt = {0, 0, 2, 0.01, 0, 2};
  v.pred = {0, 0, 2, 0.02, 0, 4};
  Tapvid3dOptions options;
  options.scaling = Tapvid3dScaling::kLocalNeighborhood;
  const auto r = ComputeTapvid3dTrackwise(v.Tapvid3d(), options);
  // Track 0 (scale 1) sees its own exact point and track 1's unscaled miss: half within.
  CHECK(r[0].pts_within[4] == 0.5);
  // Track 1 (scale 0.5) sees track 0 scaled to half its depth (a miss) and itself exact.
  CHECK(r[1].pts_within[4] == 0.5);
  CHECK(r[0].counts.visible == Approx(1.0));  // 2 neighbours weighted by 1 / 2
}

// The AVX2 kernels (metrics/tapvid3d_avx2.cc) against the SSE2 ones and against per-point code,
// on the values where a lane could go its own way. Where this build or CPU has no AVX2 the
// comparisons cannot run; the test says so.

// Coordinates a point may take: ordinary ones, and NaN of either sign, infinities, zero, the
// smallest subnormal and normal numbers and values whose squares overflow.
template <typename Real>
Real EdgeCoordinate(std::mt19937& rng, Real ordinary) {
  using Limits = std::numeric_limits<Real>;
  const Real edges[] = {Limits::quiet_NaN(),
                        -Limits::quiet_NaN(),
                        Limits::infinity(),
                        -Limits::infinity(),
                        Real(0),
                        Limits::denorm_min(),
                        Limits::min(),
                        std::sqrt(Limits::max()),
                        Limits::max()};
  std::uniform_int_distribution<int> pick(0, 59);
  const int k = pick(rng);
  return k < static_cast<int>(std::size(edges)) ? edges[k] : ordinary;
}

// A random video whose points take edge values about one coordinate in 20.
template <typename Real>
struct EdgeVideo3d {
  Video v;
  std::vector<Real> gt, pred;
  EdgeVideo3d(std::mt19937& rng, int n, int T) : v(RandomVideo3d(rng, n, T)) {
    for (double& x : v.gt) gt.push_back(EdgeCoordinate(rng, static_cast<Real>(x)));
    for (double& x : v.pred) pred.push_back(EdgeCoordinate(rng, static_cast<Real>(x)));
  }
  Tapvid3dInput<Real> In(bool with_valid) const {
    Tapvid3dInput<Real> in = WithXyz(v.Tapvid3d(), gt.data(), pred.data());
    if (!with_valid) in.valid = nullptr;
    return in;
  }
};

// Same doubles bit for bit (NaN included).
void RequireSameBits(const std::vector<double>& a, const std::vector<double>& b) {
  REQUIRE(a.size() == b.size());
  for (size_t k = 0; k < a.size(); ++k) {
    INFO(k << ": " << a[k] << " vs " << b[k]);
    CHECK(std::memcmp(&a[k], &b[k], sizeof(double)) == 0);
  }
}

std::vector<double> ResultBits(const TapvidResult& r) {
  std::vector<double> bits;
  for (const auto& [name, value] : r.Values()) bits.push_back(value);
  const TapvidCounts& c = r.counts;
  bits.insert(bits.end(), {c.evaluated, c.occlusion_correct, c.visible});
  for (int k = 0; k < kNumThresholds; ++k) {
    bits.insert(bits.end(), {c.within[k], c.true_positives[k], c.false_positives[k]});
  }
  return bits;
}

template <typename Real>
std::vector<double> AllOutputs(const Tapvid3dInput<Real>& in) {
  std::vector<double> out;
  for (Tapvid3dScaling scaling : kVideoLevelScalings) {
    const std::vector<double> scales = Tapvid3dTrackScales(in, scaling);
    out.insert(out.end(), scales.begin(), scales.end());
    for (bool fixed : {false, true}) {
      Tapvid3dOptions options;
      options.scaling = scaling;
      options.use_fixed_metric_threshold = fixed;
      const std::vector<double> bits = ResultBits(ComputeTapvid3d(in, options));
      out.insert(out.end(), bits.begin(), bits.end());
    }
  }
  return out;
}

template <typename Real>
void CheckAvx2LikeSse2() {
  // 509 x 301 points: the windowed median runs (at least 64 x 2,048 points), and neither the
  // tracks nor the chunks are multiples of 8, 16 or 64 points.
  for (const auto& [n, T] : {std::pair{509, 301}, std::pair{3, 37}}) {
    std::mt19937 rng(41 + n);
    const EdgeVideo3d<Real> video(rng, n, T);
    for (bool with_valid : {true, false}) {
      INFO(n << " x " << T << " valid mask " << with_valid);
      const Tapvid3dInput<Real> in = video.In(with_valid);
      std::vector<double> sse2, avx2;
      {
        SimdLevelGuard level(simd::Level::kSse2);
        sse2 = AllOutputs(in);
      }
      {
        SimdLevelGuard level(simd::Level::kAvx2);
        avx2 = AllOutputs(in);
      }
      RequireSameBits(sse2, avx2);
      if (simd::Avx512Available()) {
        SimdLevelGuard level(simd::Level::kAvx512);
        RequireSameBits(sse2, AllOutputs(in));
      }
      // The edge values reach the metrics: some scale or value is NaN and some is not.
      CHECK(std::any_of(sse2.begin(), sse2.end(), [](double x) { return std::isnan(x); }));
      CHECK(std::any_of(sse2.begin(), sse2.end(), [](double x) { return x > 0; }));
    }
  }
}

// What a window pass over the first `done` points of xyz must give, from the per-point
// definition: the kept points that are not NaN, those below lo, and the values in [lo, hi] in
// index order.
template <typename Real>
struct ExpectedWindow {
  size_t kept = 0, below = 0;
  std::vector<Real> window;

  ExpectedWindow(const Real* xyz,
                 const Tapvid3dInput<Real>& in,
                 const uint8_t* valid,
                 int done,
                 Real lo,
                 Real hi) {
    for (int k = 0; k < done; ++k) {
      const Real* x = xyz + 3 * k;
      const Real s = x[0] * x[0] + x[1] * x[1] + x[2] * x[2];
      const Real f = s < Real(1e-12) ? Real(1e-12) : s;
      if ((valid && !valid[k]) || in.gt_occluded[k] || in.pred_occluded[k] || std::isnan(f)) {
        continue;
      }
      ++kept;
      below += f < lo;
      if (f >= lo && f <= hi) window.push_back(f);
    }
  }
};

// The AVX2 window pass against the per-point definition: count, below count and the values
// inside [lo, hi] in index order; on runs of every length up to a chunk's, so that the 64- and
// 32-point blocks, the 8-point groups and the caller's tail all occur.
template <typename Real>
void CheckAvx2WindowRun() {
  std::mt19937 rng(43);
  const int kMax = 256;
  const EdgeVideo3d<Real> video(rng, 1, kMax);
  const Tapvid3dInput<Real> in = video.In(true);
  std::vector<Real> norm2(kMax), window(kMax + 1);
  for (int n : {0, 7, 8, 9, 31, 32, 40, 63, 64, 65, 127, 200, 255, 256}) {
    for (bool with_valid : {true, false}) {
      INFO("n " << n << " valid mask " << with_valid);
      // The window around 9 m^2 (norms of 1..5 m): about a fifth of the points inside.
      const Real lo = 6, hi = 12;
      size_t kept = 0, below = 0, inside = 0;
      const uint8_t* valid = with_valid ? in.valid : nullptr;
      const int done = simd::WindowRunAvx2(in.gt_xyz,
                                           valid,
                                           in.gt_occluded,
                                           in.pred_occluded,
                                           n,
                                           lo,
                                           hi,
                                           norm2.data(),
                                           &kept,
                                           &below,
                                           window.data(),
                                           &inside);
      CHECK(done == n - n % 8);
      for (int k = 0; k < done; ++k) {
        const Real* x = in.gt_xyz + 3 * k;
        const Real s = x[0] * x[0] + x[1] * x[1] + x[2] * x[2];
        const Real f = s < Real(1e-12) ? Real(1e-12) : s;
        CHECK((std::isnan(f) ? std::isnan(norm2[k]) : f == norm2[k]));
      }
      const ExpectedWindow<Real> expected(in.gt_xyz, in, valid, done, lo, hi);
      const size_t expected_kept = expected.kept;
      const std::vector<Real>& expected_window = expected.window;
      CHECK(kept == expected_kept);
      CHECK(below == expected.below);
      REQUIRE(inside == expected_window.size());
      CHECK(std::equal(expected_window.begin(), expected_window.end(), window.begin()));
      // Runs of 64 points and more hold points inside the window and outside it.
      if (n >= 64) CHECK((inside > 0 && inside < expected_kept));
    }
  }
}

// The AVX-512 window pass of both sides the same way, each side with its own window, with the
// 16 slots of slack and the register of 8 or 16 points; the sides' windows differ (GT around 9 m^2,
// the prediction's around 4), so a pass that mixed them up would fail.
template <typename Real>
void CheckAvx512WindowRun() {
  std::mt19937 rng(47);
  const int kMax = 256;
  const EdgeVideo3d<Real> video(rng, 1, kMax);
  const Tapvid3dInput<Real> in = video.In(true);
  constexpr int kLanes = 64 / sizeof(Real);
  for (int n : {0, 7, 8, 9, 15, 16, 17, 31, 32, 40, 63, 64, 65, 127, 200, 255, 256}) {
    for (bool with_valid : {true, false}) {
      INFO("n " << n << " valid mask " << with_valid);
      const Real lo[2] = {6, 2}, hi[2] = {12, 6};
      // Slots already taken before the call: the pass appends after them.
      const size_t before = 3;
      std::vector<Real> windows[2];
      Real* window_data[2];
      for (int side = 0; side < 2; ++side) {
        windows[side].assign(before + kMax + simd::kWindowSlack, Real(-1));
        window_data[side] = windows[side].data();
      }
      size_t kept[2] = {5, 6}, below[2] = {7, 8}, inside[2] = {before, before};
      const uint8_t* valid = with_valid ? in.valid : nullptr;
      const int64_t done = simd::WindowRunPairAvx512(in.gt_xyz,
                                                     in.pred_xyz,
                                                     valid,
                                                     in.gt_occluded,
                                                     in.pred_occluded,
                                                     n,
                                                     lo,
                                                     hi,
                                                     kept,
                                                     below,
                                                     window_data,
                                                     inside);
      CHECK(done == n - n % kLanes);
      const Real* xyz[2] = {in.gt_xyz, in.pred_xyz};
      for (int side = 0; side < 2; ++side) {
        INFO("side " << side);
        const ExpectedWindow<Real> expected(
            xyz[side], in, valid, static_cast<int>(done), lo[side], hi[side]);
        CHECK(kept[side] == 5 + side + expected.kept);
        CHECK(below[side] == 7 + side + expected.below);
        REQUIRE(inside[side] == before + expected.window.size());
        const auto& w = windows[side];
        CHECK(std::all_of(w.begin(), w.begin() + before, [](Real v) { return v == -1; }));
        CHECK(std::equal(expected.window.begin(), expected.window.end(), w.begin() + before));
        if (n >= 64) CHECK((expected.window.size() > 0 && expected.window.size() < expected.kept));
      }
    }
  }
}

TEST_CASE("tapvid3d: AVX-512 kernels give the SSE2 kernels' bits on edge values", "[tapvid3d]") {
  if (!simd::Avx512Available()) {
    WARN("this CPU has no AVX-512 (F, BW, VL, DQ): nothing to compare");
    return;
  }
  // CheckAvx2LikeSse2 compares all three levels where the CPU has them; the window pass here.
  SECTION("float") { CheckAvx512WindowRun<float>(); }
  SECTION("double") { CheckAvx512WindowRun<double>(); }
}

TEST_CASE("tapvid3d: AVX2 kernels give the SSE2 kernels' bits on edge values", "[tapvid3d]") {
  if (!simd::Avx2Available()) {
    WARN("this build or CPU has no AVX2 kernels: nothing to compare");
    return;
  }
  SECTION("float") {
    CheckAvx2LikeSse2<float>();
    CheckAvx2WindowRun<float>();
  }
  SECTION("double") {
    CheckAvx2LikeSse2<double>();
    CheckAvx2WindowRun<double>();
  }
}

TEST_CASE("tapvid3d: SIMD levels: SSE2 can be forced, AVX2 and AVX-512 only where present",
          "[tapvid3d]") {
  const simd::Level before = simd::ActiveLevel();
  {
    SimdLevelGuard level(simd::Level::kSse2);
    CHECK(simd::ActiveLevel() == simd::Level::kSse2);
  }
  CHECK(simd::ActiveLevel() == before);
  if (simd::Avx2Available()) {
    SimdLevelGuard level(simd::Level::kAvx2);
    CHECK(simd::ActiveLevel() == simd::Level::kAvx2);
  } else {
    CHECK_THROWS_AS(simd::SetLevel(simd::Level::kAvx2), InvalidArgument);
  }
  if (simd::Avx512Available()) {
    SimdLevelGuard level(simd::Level::kAvx512);
    CHECK(simd::ActiveLevel() == simd::Level::kAvx512);
  } else {
    CHECK_THROWS_AS(simd::SetLevel(simd::Level::kAvx512), InvalidArgument);
  }
}

TEST_CASE("pips2: hand-made errors", "[pips2]") {
  // 2 tracks x 3 frames on a 512x256 frame: x errors are halved, y errors unchanged.
  const std::vector<double> gt(12, 100.0);
  std::vector<double> pred = gt;
  pred[2 * 1] += 3;      // track 0 frame 1: 1.5 px
  pred[2 * 2] += 40;     // track 0 frame 2: 20 px, fails survival
  pred[2 * 4 + 1] += 5;  // track 1 frame 1: 5 px
  const std::vector<uint8_t> valid = {1, 1, 1, 1, 1, 0};
  Pips2Input<double> in;
  in.num_tracks = 2;
  in.num_frames = 3;
  in.gt_uv = gt.data();
  in.pred_uv = pred.data();
  in.valid = valid.data();
  Pips2Options options;
  options.width = 512;
  options.height = 256;
  const Pips2Result r = ComputePips2(in, options);
  // Valid frames after 0: 1.5, 20, 5 px.
  CHECK_THAT(r.d[0], WithinAbs(0.0, 1e-9));
  CHECK_THAT(r.d[1], WithinAbs(100.0 / 3 * 3 / (3 + 1e-6), 1e-9));
  CHECK_THAT(r.d[3], WithinAbs(200.0 / (3 + 1e-6), 1e-9));
  CHECK_THAT(r.survival, WithinAbs(100.0 * 5 / 6, 1e-9));
  CHECK_THAT(r.median_l2, WithinAbs((1.5 + 2.5) / 2, 1e-9));
}

TEST_CASE("pips2: point selection follows the fullseq loader", "[pips2]") {
  const int N = 5, S = 10;
  std::vector<float> uv(N * S * 2, 50.f);
  std::vector<uint8_t> visible(N * S, 1), valid(N * S, 1);
  visible[1 * S + 0] = 0;                                  // track 1 not visible at frame 0
  for (int t = 0; t < 3; ++t) visible[2 * S + t + 1] = 0;  // track 2 visible in 7 frames only
  uv[2 * (3 * S + 4)] = std::nanf("");  // track 3 jumps to (0, 50) at frame 4: invalid, kept
  uv[2 * (4 * S + 6)] = 700.f;          // track 4 moves 650 px: dropped
  Pips2SelectionOptions options;
  options.num_points = 2;
  const Pips2Selection s =
      SelectPips2Points(N, S, uv.data(), visible.data(), valid.data(), options);
  REQUIRE(s.track_ids == std::vector<int>{0, 3});
  CHECK(s.valid[1 * S + 4] == 0);
  CHECK(s.visible[1 * S + 4] == 0);
  CHECK(s.uv[2 * (1 * S + 4)] == 0.f);
}

TEST_CASE("sceneflow: hand-made flows", "[sceneflow]") {
  const std::vector<double> pc1 = {0, 0, 10, 1, 1, 20};
  const std::vector<double> flow_gt = {1, 0, 0, 0, 0, 1};
  const std::vector<double> flow_pred = {1.04, 0, 0, 0, 0, 1.5};
  SceneFlowInput<double> in;
  in.num_points = 2;
  in.pc1 = pc1.data();
  in.flow_gt = flow_gt.data();
  in.flow_pred = flow_pred.data();
  const SceneFlowResult r = ComputeSceneFlow(in, {});
  CHECK_THAT(r.epe3d, WithinAbs((0.04 + 0.5) / 2, 1e-12));
  CHECK(r.acc3d_strict == 0.5);
  CHECK(r.acc3d_relax == 0.5);
  CHECK(r.outliers3d == 0.5);
  // Point 0: flow 105 px in u, error 4.2 px (relative 0.04 < 0.05: accurate).
  CHECK(r.acc2d == 1.0);
}

TEST_CASE("novel view: exact predictions score 1 at every angle, points behind miss",
          "[novel_view]") {
  TrackSet gt(4, 3);
  for (int i = 0; i < 4; ++i) {
    gt.query_frame[i] = 0;
    for (int t = 0; t < 3; ++t) gt.Xyz(i, t) = Eigen::Vector3f(0.1f * i, 0.05f * t, 0.2f);
  }
  TrackSet pred = gt;
  Camera camera;
  camera.intrinsics = Intrinsics{500, 500, 320, 240, 640, 480};
  camera.cam_from_world = LookAtCamFromWorld({4, 0, 1}, {0, 0, 0}, {0, 0, 1});
  NovelViewResult r = ComputeNovelView(gt, pred, {camera}, {});
  REQUIRE(r.angles.size() == 7);
  for (const auto& a : r.angles) CHECK(a.delta_avg == 1.0);
  // At 90 degrees the camera sits on +y; a prediction moved to y = 10 is behind it.
  pred.Xyz(0, 1) = Eigen::Vector3f(0, 10, 0);
  NovelViewOptions options;
  options.angles_deg = {0, 90};
  r = ComputeNovelView(gt, pred, {camera}, options);
  CHECK(r.angles[1].visible == 8);
  CHECK(r.angles[1].within[4] == 7);
  CHECK(r.Values().count("delta_avg_90deg") == 1);
  const Camera rotated = RotatedLookAtCamera(camera, 3.14159265358979 / 2, {0, 0, 0}, {0, 0, 1});
  CHECK(rotated.CentreInWorld().isApprox(Eigen::Vector3d(0, 4, 1), 1e-9));
  options.up_in_world = {1, 0, 0.25};
  CHECK_THROWS_AS(ComputeNovelView(gt, pred, {camera}, options), InvalidArgument);
}

TEST_CASE("aggregate: means, pooled values, seeded bootstrap, source means", "[aggregate]") {
  const std::vector<MetricMap> videos = {
      {{"a", 0.2}, {"b", 1.0}}, {{"a", 0.4}, {"b", NaN()}}, {{"a", 0.9}, {"b", 3.0}}};
  AggregateOptions options;
  options.seed = 3;
  const AggregateResult r = AggregateVideos(videos, {{"a", 0.55}}, options);
  CHECK(r.metrics.at("a").mean == Approx(0.5));
  CHECK(r.metrics.at("a").pooled == 0.55);
  CHECK(r.metrics.at("a").num_videos == 3);
  CHECK(r.metrics.at("b").mean == Approx(2.0));
  CHECK(r.metrics.at("b").num_videos == 2);
  CHECK(std::isnan(r.metrics.at("b").pooled));
  CHECK(r.metrics.at("a").ci_low <= r.metrics.at("a").mean);
  CHECK(r.metrics.at("a").ci_high >= r.metrics.at("a").mean);
  CHECK(r.metrics.at("a").ci_low >= 0.2);
  CHECK(r.metrics.at("a").ci_high <= 0.9);
  const AggregateResult again = AggregateVideos(videos, {}, options);
  CHECK(again.metrics.at("a").ci_low == r.metrics.at("a").ci_low);
  CHECK(again.metrics.at("a").ci_high == r.metrics.at("a").ci_high);
  CHECK(r.ToJson()["b"]["pooled"].is_null());

  const SourceMeans s = MeanOfSourceMeans(videos, {"adt", "adt", "pstudio"});
  CHECK(s.per_source.at("adt").at("a") == Approx(0.3));
  CHECK(s.overall.at("a") == Approx((0.3 + 0.9) / 2));
  CHECK(s.overall.at("b") == Approx(2.0));
  CHECK_THROWS_AS(MeanOfSourceMeans(videos, {"adt"}), InvalidArgument);
}

// Reference values of Percentile and the bootstrap interval from numpy 1.x (/usr/bin/python3),
// made by this script:
//   import numpy as np
//   vals = np.array([0.73, 0.11, 0.58, 0.94, 0.27, 0.35, 0.66])
//   [np.percentile(vals, q) for q in [0, 2.5, 10, 50, 83.3, 97.5, 100]];
//   np.percentile([0.42], 97.5) rng = np.random.default_rng(19); V, R = 8, 25 values =
//   np.array([0.61, 0.48, np.nan, 0.83, 0.52, 0.70, 0.39, 0.91]) draws = rng.integers(0, V,
//   size=(R, V))            # printed into kFixedDraws below means = np.sort([np.nanmean(values[d])
//   for d in draws]) for conf in [0.95, 0.9]: t = (1 - conf) / 2; np.percentile(means, [100 * t,
//   100 * (1 - t)]) rng = np.random.default_rng(2026) v2 = np.array([0.61, 0.48, 0.83, 0.52, 0.70,
//   0.39, 0.91, 0.45, 0.77, 0.58]) m2 = v2[rng.integers(0, 10, size=(400000, 10))].mean(axis=1)
//   np.percentile(m2, [2.5, 97.5, 5, 95]); m2.std()
TEST_CASE("aggregate: Percentile matches numpy.percentile", "[aggregate]") {
  std::vector<double> vals = {0.73, 0.11, 0.58, 0.94, 0.27, 0.35, 0.66};
  std::sort(vals.begin(), vals.end());
  const std::vector<std::pair<double, double>> fraction_numpy = {{0.0, 0.11},
                                                                 {0.025, 0.134},
                                                                 {0.10, 0.20600000000000002},
                                                                 {0.50, 0.58},
                                                                 {0.833, 0.72986},
                                                                 {0.975, 0.9084999999999999},
                                                                 {1.0, 0.94}};
  for (const auto& [fraction, numpy] : fraction_numpy) {
    INFO("fraction " << fraction);
    CHECK_THAT(Percentile(vals, fraction), WithinAbs(numpy, 1e-12));
  }
  // Nearest-rank instead of interpolation would give 0.11 at 2.5% and 0.94 at 97.5%, 0.024 and
  // 0.031 away from numpy's values; the tolerance is 1e-12.
  CHECK_THAT(Percentile({0.42}, 0.975), WithinAbs(0.42, 0));
  CHECK(std::isnan(Percentile({}, 0.5)));
}

TEST_CASE("aggregate: bootstrap interval on fixed draws matches numpy", "[aggregate]") {
  const std::vector<double> values = {0.61, 0.48, NaN(), 0.83, 0.52, 0.70, 0.39, 0.91};
  const std::vector<int> flat = {
      4, 3, 2, 7, 3, 2, 7, 0, 3, 2, 0, 5, 7, 6, 2, 4, 6, 2, 3, 7, 1, 7, 5, 3, 6, 3, 2, 4, 7,
      5, 5, 4, 6, 3, 5, 3, 4, 5, 2, 7, 1, 0, 5, 0, 4, 6, 1, 3, 4, 6, 4, 4, 4, 3, 0, 7, 6, 2,
      2, 5, 7, 4, 2, 0, 4, 1, 4, 6, 6, 4, 1, 5, 1, 3, 1, 6, 0, 6, 2, 3, 3, 1, 6, 6, 6, 3, 7,
      4, 4, 4, 4, 0, 6, 4, 1, 0, 7, 0, 6, 6, 4, 1, 3, 5, 0, 3, 3, 4, 6, 4, 2, 1, 4, 0, 0, 5,
      4, 0, 0, 0, 3, 0, 2, 4, 0, 7, 1, 4, 7, 0, 6, 4, 2, 3, 1, 5, 6, 0, 0, 5, 3, 7, 4, 1, 7,
      7, 4, 4, 5, 6, 6, 1, 3, 3, 5, 6, 7, 6, 6, 4, 4, 5, 4, 4, 2, 3, 4, 2, 5, 3, 4, 4, 6, 3,
      7, 0, 3, 7, 7, 7, 4, 5, 5, 1, 1, 6, 2, 2, 3, 0, 0, 1, 2, 6, 1, 6, 2, 7, 6, 6};
  REQUIRE(flat.size() == 25 * 8);
  std::vector<std::vector<int>> draws;
  for (size_t r = 0; r < 25; ++r)
    draws.emplace_back(flat.begin() + 8 * r, flat.begin() + 8 * r + 8);

  const Interval i95 = BootstrapInterval(values, draws, 0.95);
  CHECK_THAT(i95.low, WithinAbs(0.4966666666666667, 1e-12));
  CHECK_THAT(i95.high, WithinAbs(0.7543333333333333, 1e-12));
  const Interval i90 = BootstrapInterval(values, draws, 0.90);
  CHECK_THAT(i90.low, WithinAbs(0.50425, 1e-12));
  CHECK_THAT(i90.high, WithinAbs(0.7402857142857142, 1e-12));
  // The wrong answers the 1e-12 tolerance rejects: an interval collapsed to the mean (numpy's
  // nanmean 0.634, > 0.1 from both ends) and the other confidence's tails (> 0.007 apart).
  const double mean = AggregateVideos({{{"a", 0.61}},
                                       {{"a", 0.48}},
                                       {{"a", NaN()}},
                                       {{"a", 0.83}},
                                       {{"a", 0.52}},
                                       {{"a", 0.70}},
                                       {{"a", 0.39}},
                                       {{"a", 0.91}}},
                                      {},
                                      AggregateOptions{})
                          .metrics.at("a")
                          .mean;
  CHECK_THAT(mean, WithinAbs(0.6342857142857142, 1e-12));
  CHECK(mean - i95.low > 0.1);
  CHECK(i95.high - mean > 0.1);
  CHECK(i90.low - i95.low > 0.007);
  CHECK(i95.high - i90.high > 0.01);

  CHECK(std::isnan(BootstrapInterval(values, {}, 0.95).low));
  CHECK(std::isnan(BootstrapInterval(values, {{2, 2}}, 0.95).high));  // only NaN drawn
}

TEST_CASE("aggregate: AggregateVideos' interval is the bootstrap of its draws, near numpy's",
          "[aggregate]") {
  const std::vector<double> v2 = {0.61, 0.48, 0.83, 0.52, 0.70, 0.39, 0.91, 0.45, 0.77, 0.58};
  std::vector<MetricMap> videos;
  for (double v : v2) videos.push_back({{"a", v}});
  AggregateOptions options;
  options.bootstrap_resamples = 20000;
  options.seed = 11;
  const MetricSummary s = AggregateVideos(videos, {}, options).metrics.at("a");
  const Interval exact = BootstrapInterval(v2, BootstrapDraws(10, 20000, 11), 0.95);
  CHECK(s.ci_low == exact.low);
  CHECK(s.ci_high == exact.high);
  // numpy with its own generator and 400,000 resamples: 2.5% 0.525, 97.5% 0.728, 5% 0.540,
  // 95% 0.711, sd of the resampled means 0.052. With 20,000 resamples the Monte-Carlo error of a
  // 2.5% quantile is about sqrt(0.025 * 0.975 / 20000) / (phi(1.96) / 0.052) = 0.001; the
  // tolerance 0.005 is five of those. It rejects the nearest wrong answers: the 90% tails (0.015
  // and 0.017 away) and an interval collapsed to the mean 0.624 (0.1 away).
  CHECK_THAT(s.ci_low, WithinAbs(0.525, 0.005));
  CHECK_THAT(s.ci_high, WithinAbs(0.728, 0.005));
  CHECK(s.mean == Approx(0.624).margin(1e-12));

  const std::vector<std::vector<int>> draws = BootstrapDraws(10, 20000, 11);
  std::vector<int> counts(10, 0);
  for (const auto& d : draws) {
    REQUIRE(d.size() == 10);
    for (int v : d) ++counts.at(v);
  }
  // 200,000 uniform draws over 10 videos: 20,000 each, sd 134; 1,000 is over 7 sd.
  for (int c : counts) CHECK(std::abs(c - 20000) < 1000);
  CHECK(BootstrapDraws(0, 50, 1).empty());
}

TEST_CASE("golden runner: reports a changed expected value and an unknown kind", "[golden]") {
  std::ifstream in((test::SharedDir() / "data" / "golden" / "reference_formulas.json").string());
  nlohmann::json root = nlohmann::json::parse(in);
  root["cases"][0]["expected"]["delta_avg"] =
      root["cases"][0]["expected"]["delta_avg"].get<double>() + 1e-5;
  root["cases"][1]["kind"] = "no_such_metric";
  const auto path = test::ScratchDir("metrics_golden") / "changed.json";
  std::ofstream(path.string()) << root.dump();
  const GoldenReport report = RunGoldenFile(path.string());
  CHECK(report.NumFailed() == 2);
  CHECK(report.Summary() == fmt::format("{} passed, 2 failed", root["cases"].size() - 2));
  REQUIRE(report.cases[0].mismatches.size() == 1);
  CHECK(report.cases[0].mismatches[0].metric == "delta_avg");
  CHECK_THROWS_AS(RunGoldenFile((path.parent_path() / "missing.json").string()), IoError);
}

}  // namespace
}  // namespace lt3d::metrics
