#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <catch2/catch.hpp>

#include "baselines/point_grid.h"
#include "baselines/registry.h"
#include "baselines/scene_flow.h"
#include "baselines/test_scene.h"
#include "core/error.h"
#include "core/npz.h"
#include "core/parallel.h"
#include "tests/test_util.h"

namespace lt3d {
namespace {

constexpr int kFrames = 8;
constexpr float kDx = 1.3f, kDy = -0.7f, kDepth = 4.0f;

// Brute-force k nearest: (squared distance, index) ascending.
std::vector<std::pair<float, int>> BruteKnn(const std::vector<float>& xyz,
                                            const Eigen::Vector3f& q,
                                            int k) {
  std::vector<std::pair<float, int>> all;
  for (size_t i = 0; i < xyz.size() / 3; ++i) {
    const Eigen::Vector3f p(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
    all.emplace_back((p - q).squaredNorm(), static_cast<int>(i));
  }
  std::sort(all.begin(), all.end());
  all.resize(std::min(all.size(), static_cast<size_t>(k)));
  return all;
}

TEST_CASE("PointGrid kNN equals brute force on random, flat, clustered and duplicate points") {
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> box(-3, 3);
  std::normal_distribution<float> cluster(0, 0.05f);
  for (int layout = 0; layout < 4; ++layout) {
    std::vector<float> xyz;
    for (int i = 0; i < 2000; ++i) {
      Eigen::Vector3f p(box(rng), box(rng), box(rng));
      if (layout == 1) p.z() = 0.5f;  // a plane
      if (layout == 2)
        p = Eigen::Vector3f(cluster(rng), cluster(rng), cluster(rng)) +
            (i % 3) * Eigen::Vector3f::Ones();
      if (layout == 3) p = Eigen::Vector3f::Constant(static_cast<float>(i % 7));  // many ties
      xyz.insert(xyz.end(), {p.x(), p.y(), p.z()});
    }
    for (const float cell : {0.f, 0.01f, 2.f}) {
      const PointGrid grid(xyz.data(), xyz.size() / 3, cell);
      std::vector<int> indices;
      std::vector<float> d2;
      for (int j = 0; j < 100; ++j) {
        // Queries inside and well outside the points' box.
        const Eigen::Vector3f q =
            Eigen::Vector3f(box(rng), box(rng), box(rng)) * (j % 4 == 0 ? 3.f : 1.f);
        for (const int k : {1, 3, 8}) {
          grid.Knn(q, k, &indices, &d2);
          const auto expected = BruteKnn(xyz, q, k);
          REQUIRE(indices.size() == expected.size());
          for (size_t m = 0; m < expected.size(); ++m) {
            CAPTURE(layout, cell, j, k, m);
            CHECK(indices[m] == expected[m].second);
            CHECK(d2[m] == expected[m].first);
          }
        }
      }
    }
  }
  const PointGrid empty(nullptr, 0);
  std::vector<int> indices = {1};
  std::vector<float> d2 = {1};
  empty.Knn(Eigen::Vector3f::Zero(), 3, &indices, &d2);
  CHECK(indices.empty());
}

// Largest world-frame distance to the GT over the (GT-)visible points, and over all points.
std::pair<float, float> XyzError(const TrackSet& prediction, const TrackSet& gt) {
  float visible = 0, all = 0;
  for (int i = 0; i < gt.num_tracks; ++i) {
    for (int t = 0; t < gt.num_frames; ++t) {
      const float e = (prediction.Xyz(i, t) - gt.Xyz(i, t)).norm();
      all = std::max(all, std::isfinite(e) ? e : INFINITY);
      if (!gt.Occluded(i, t)) visible = std::max(visible, std::isfinite(e) ? e : INFINITY);
    }
  }
  return {visible, all};
}

TEST_CASE("Oracle 2D with sigma 0, lifted with nearest depth, reproduces the GT 3D tracks") {
  const Sequence seq = test::PlanarSequence(kFrames, kDx, kDy, kDepth, 30, 3);
  BaselineOptions options;
  options.oracle2d.sigma_px = 0;
  options.oracle2d.slip_probability = 0;
  options.lift.sampling.interp = Interp::kNearest;
  const BaselineResult result = RunBaseline("oracle2d", seq, options);
  CHECK(result.prediction.method == "oracle2d+nearest");
  REQUIRE(result.lifted);
  REQUIRE(result.prediction.tracks.Validate().empty());
  const auto [visible, all] = XyzError(result.prediction.tracks, *seq.gt);
  CHECK(visible < 1e-4f);
  // The occluded point's depth is interpolated in time; the plane's depth is constant.
  CHECK(all < 1e-4f);
  CHECK(result.prediction.tracks.Occluded(0, 3) == seq.gt->Occluded(0, 3));
  CHECK(result.lift_stats.num_points == 30 * kFrames);
  CHECK_THAT(result.Summary(), Catch::Contains("oracle2d+nearest: 30 tracks x 8 frames"));
}

TEST_CASE("KLT and DIS lifted with depth stay within their 2D error of the GT 3D tracks") {
  const Sequence seq = test::PlanarSequence(kFrames, kDx, kDy, kDepth, 30);
  BaselineOptions options;
  // One pixel at 4 m with a 200 px focal length is 2 cm.
  const float metres_per_px = kDepth / static_cast<float>(test::kFocal);
  for (const auto& [name, bound_px] :
       std::vector<std::pair<std::string, float>>{{"klt", 0.5f}, {"dis", 1.0f}}) {
    const BaselineResult result = RunBaseline(name, seq, options);
    CAPTURE(name);
    CHECK(result.prediction.method == (name == "klt" ? "klt+bilinear" : "dis-fine+bilinear"));
    const auto [visible, all] = XyzError(result.prediction.tracks, *seq.gt);
    CHECK(visible < bound_px * metres_per_px);
    CHECK(result.tracks_2d.num_tracks == 30);
  }
}

TEST_CASE("External 2D predictions in raster coordinates lift to the GT 3D tracks") {
  const Sequence seq = test::PlanarSequence(kFrames, kDx, kDy, kDepth, 10);
  std::vector<float> raster = seq.gt->uv;
  for (float& x : raster) x += 0.5f;
  std::vector<uint8_t> visible(seq.gt->occluded.size(), 1);
  const auto path = test::ScratchDir("baselines_registry_external") / "tapir.npz";
  WriteNpz(path,
           {{"tracks", NpyArray::FromFloat({10, kFrames, 2}, raster.data())},
            {"visibles", NpyArray::FromBool({10, kFrames}, visible.data())}},
           false);
  BaselineOptions options;
  options.pred2d = path;
  options.coords = CoordConvention::kRaster;
  options.lift.sampling.interp = Interp::kBilinear;
  const BaselineResult result = RunBaseline("external", seq, options);
  CHECK(result.prediction.method == "external+bilinear");
  CHECK(XyzError(result.prediction.tracks, *seq.gt).second < 1e-4f);

  options.pred2d.clear();
  CHECK_THROWS_AS(RunBaseline("external", seq, options), InvalidArgument);
}

TEST_CASE("chain-gt follows a translating plane exactly without noise, and its noise is seeded") {
  const Sequence seq = test::PlanarSequence(kFrames, kDx, kDy, kDepth, 30);
  BaselineOptions options;
  const BaselineResult exact = RunBaseline("chain-gt", seq, options);
  CHECK(exact.prediction.method == "chain-gt");
  CHECK_FALSE(exact.lifted);
  const TrackSet& tracks = exact.prediction.tracks;
  REQUIRE(tracks.Validate().empty());
  CHECK(XyzError(tracks, *seq.gt).second < 1e-4f);
  float worst_uv = 0;
  long occluded = 0;
  for (int i = 0; i < tracks.num_tracks; ++i) {
    for (int t = 0; t < kFrames; ++t) {
      worst_uv = std::max(worst_uv, (tracks.Uv(i, t) - seq.gt->Uv(i, t)).norm());
      occluded += tracks.Occluded(i, t);
    }
  }
  CHECK(worst_uv < 0.01f);
  CHECK(occluded == 0);

  options.oracle_flow.sigma_m = 0.01f;
  options.oracle_flow.seed = 3;
  const BaselineResult noisy = RunBaseline("chain-gt", seq, options);
  SetNumThreads(1);
  const BaselineResult noisy_one_thread = RunBaseline("chain-gt", seq, options);
  SetNumThreads(0);
  CHECK(noisy.prediction.tracks.xyz == noisy_one_thread.prediction.tracks.xyz);
  const float drift = XyzError(noisy.prediction.tracks, *seq.gt).second;
  // A random walk of up to 7 steps of 1 cm per axis, averaged over 3 neighbours.
  CHECK(drift > 1e-3f);
  CHECK(drift < 0.1f);
}

TEST_CASE("static holds every query at its query point, visible, projected into each camera") {
  Sequence seq = test::PlanarSequence(kFrames, kDx, kDy, kDepth, 12);
  seq.gt->query_frame[1] = -1;  // a track never queried has no position
  const BaselineResult result = RunBaseline("static", seq, BaselineOptions{});
  CHECK(result.prediction.method == "static");
  CHECK_FALSE(result.lifted);
  const TrackSet& tracks = result.prediction.tracks;
  REQUIRE(tracks.Validate().empty());
  REQUIRE(tracks.num_tracks == seq.gt->num_tracks);
  for (int i = 0; i < tracks.num_tracks; ++i) {
    for (int t = 0; t < kFrames; ++t) {
      INFO("track " << i << " frame " << t);
      CHECK_FALSE(tracks.Occluded(i, t));
      if (i == 1) {
        CHECK(std::isnan(tracks.Xyz(i, t).x()));
        continue;
      }
      const Eigen::Vector3f query(&seq.gt->query_xyz[3 * i]);
      CHECK(tracks.Xyz(i, t) == query);
      // The fixed camera sees the held point where the query was; the plane moved on by
      // (t - tq) * (kDx, kDy) pixels, which a tracker would have followed.
      const Eigen::Vector2f query_uv(&seq.gt->query_uv[2 * i]);
      CHECK((tracks.Uv(i, t) - query_uv).norm() < 1e-3f);
      if (t != seq.gt->query_frame[i]) {
        CHECK((tracks.Uv(i, t) - seq.gt->Uv(i, t)).norm() > 0.5f * std::hypot(kDx, kDy));
      }
    }
  }
}

TEST_CASE(
    "Scene-flow chaining marks a point occluded when the depth map shows something in front") {
  Sequence seq = test::PlanarSequence(3, 0, 0, kDepth, 2);
  // Frame 2's depth is nearer by 10% around track 0's pixel: an occluder in front of the plane.
  std::vector<FrameData> frames = test::TranslatingFrames(3, 0, 0, kDepth);
  const Eigen::Vector2f uv = seq.gt->Uv(0, 2);
  cv::circle(frames[2].depth,
             cv::Point(static_cast<int>(uv.x()), static_cast<int>(uv.y())),
             6,
             cv::Scalar(kDepth * 0.9),
             cv::FILLED);
  seq.frames = std::make_shared<InMemoryFrames>(std::move(frames));
  seq.gt->query_frame = {0, 0};
  for (int i = 0; i < 2; ++i) {
    seq.gt->query_uv[2 * i] = seq.gt->Uv(i, 0).x();
    seq.gt->query_uv[2 * i + 1] = seq.gt->Uv(i, 0).y();
    for (int k = 0; k < 3; ++k) seq.gt->query_xyz[3 * i + k] = seq.gt->Xyz(i, 0)[k];
  }
  const TrackSet tracks = RunBaseline("chain-gt", seq, BaselineOptions{}).prediction.tracks;
  CHECK_FALSE(tracks.Occluded(0, 1));
  CHECK(tracks.Occluded(0, 2));
  CHECK_FALSE(tracks.Occluded(1, 2));
}

TEST_CASE("RunBaseline rejects unknown names, missing GT and invalid options") {
  Sequence seq = test::PlanarSequence(2, 0, 0, kDepth, 2);
  CHECK_THROWS_WITH(RunBaseline("raft", seq, BaselineOptions{}),
                    Catch::Contains("unknown baseline 'raft'") &&
                        Catch::Contains("klt, dis, oracle2d, external, chain-gt"));
  BaselineOptions bad;
  bad.klt.window = 4;
  CHECK_THROWS_AS(RunBaseline("klt", seq, bad), InvalidArgument);
  seq.gt.reset();
  CHECK_THROWS_WITH(RunBaseline("klt", seq, BaselineOptions{}),
                    Catch::Contains("has no GT tracks"));
  CHECK(FindBaseline("external").needs_pred2d);
}

TEST_CASE("RegisterBaseline adds runnable and unavailable baselines after the built-in ones") {
  const Sequence seq = test::PlanarSequence(2, 0, 0, kDepth, 2);
  BaselineInfo echo;
  echo.name = "test-echo";
  echo.description = "the GT tracks themselves";
  echo.lifts_2d = false;
  // The runner sees the validated options: a field no built-in baseline reads reaches it.
  RegisterBaseline(echo, [](const Sequence& s, const BaselineOptions& options) {
    BaselineResult result;
    result.prediction.tracks = *s.gt;
    result.prediction.method = "test-echo:" + options.checkpoint.string();
    return result;
  });
  BaselineOptions options;
  options.checkpoint = "model.pt";
  const BaselineResult result = RunBaseline("test-echo", seq, options);
  CHECK(result.prediction.method == "test-echo:model.pt");
  CHECK(result.prediction.tracks.xyz == seq.gt->xyz);
  // The registry's checks still run before a registered runner.
  BaselineOptions bad;
  bad.klt.window = 4;
  CHECK_THROWS_AS(RunBaseline("test-echo", seq, bad), InvalidArgument);

  BaselineInfo absent = echo;
  absent.name = "test-absent";
  absent.unavailable = "test-absent needs a build it is not in";
  RegisterBaseline(absent, nullptr);
  CHECK_THROWS_WITH(RunBaseline("test-absent", seq, BaselineOptions{}),
                    "test-absent needs a build it is not in");

  const std::vector<BaselineInfo> all = Baselines();
  REQUIRE(all.size() >= 9);
  CHECK(all[0].name == "klt");
  CHECK(all[all.size() - 2].name == "test-echo");
  CHECK(all.back().name == "test-absent");
  CHECK(FindBaseline("test-absent").unavailable == absent.unavailable);

  // Re-registering replaces the entry instead of listing it twice.
  RegisterBaseline(absent, nullptr);
  CHECK(Baselines().size() == all.size());

  BaselineInfo builtin = echo;
  builtin.name = "klt";
  CHECK_THROWS_WITH(RegisterBaseline(builtin, nullptr), Catch::Contains("built in"));
  CHECK_THROWS_WITH(RegisterBaseline(echo, nullptr), Catch::Contains("neither"));
  CHECK_THROWS_WITH(
      RegisterBaseline(absent,
                       [](const Sequence&, const BaselineOptions&) { return BaselineResult{}; }),
      Catch::Contains("both"));
}

}  // namespace
}  // namespace lt3d
