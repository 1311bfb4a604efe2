#include "lifting/lift.h"

#include <atomic>
#include <cmath>
#include <cstring>
#include <memory>
#include <random>
#include <vector>

#include <catch2/catch.hpp>

#include "core/error.h"
#include "core/parallel.h"

namespace lt3d {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr int kWidth = 64, kHeight = 48;

Intrinsics SmallIntrinsics() {
  Intrinsics in;
  in.fx = in.fy = 50;
  in.cx = 31.5;
  in.cy = 23.5;
  in.width = kWidth;
  in.height = kHeight;
  return in;
}

// A camera looking along world +z from (0, 0, -0.2 t): the world plane z = 5 is at depth 5 + 0.2 t.
Camera DollyCamera(int t) {
  Camera cam;
  cam.intrinsics = SmallIntrinsics();
  cam.cam_from_world = Rigid3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 0.2 * t));
  return cam;
}

Sequence MakeSequence(std::vector<Camera> cams, std::vector<cv::Mat> depths) {
  Sequence seq;
  seq.name = "lift_test";
  seq.width = kWidth;
  seq.height = kHeight;
  seq.cameras = std::move(cams);
  std::vector<FrameData> frames(depths.size());
  for (size_t t = 0; t < depths.size(); ++t) frames[t].depth = depths[t];
  seq.frames = std::make_shared<InMemoryFrames>(std::move(frames));
  return seq;
}

TEST_CASE("InterpolateDepthOverTime interpolates gaps and holds past the ends") {
  const uint8_t sampled[] = {0, 1, 0, 0, 1, 0, 1, 0};
  float z[] = {9, 2, 9, 9, 5, 9, 3, 9};
  DepthOrigin origin[8];
  InterpolateDepthOverTime(8, sampled, z, origin);
  const float expected[] = {2, 2, 3, 4, 5, 4, 3, 3};
  const DepthOrigin expected_origin[] = {DepthOrigin::kHeld,
                                         DepthOrigin::kSampled,
                                         DepthOrigin::kInterpolated,
                                         DepthOrigin::kInterpolated,
                                         DepthOrigin::kSampled,
                                         DepthOrigin::kInterpolated,
                                         DepthOrigin::kSampled,
                                         DepthOrigin::kHeld};
  for (int t = 0; t < 8; ++t) {
    INFO("frame " << t);
    CHECK(z[t] == Approx(expected[t]));
    CHECK(origin[t] == expected_origin[t]);
  }
  const uint8_t never[] = {0, 0, 0};
  float none[] = {1, 1, 1};
  DepthOrigin none_origin[3];
  InterpolateDepthOverTime(3, never, none, none_origin);
  for (int t = 0; t < 3; ++t) {
    CHECK(std::isnan(none[t]));
    CHECK(none_origin[t] == DepthOrigin::kNone);
  }
}

TEST_CASE("LiftTracks recovers a static plane through occlusions, holes and missing pixels") {
  const int num_frames = 6;
  std::vector<Camera> cams;
  std::vector<cv::Mat> depths;
  for (int t = 0; t < num_frames; ++t) {
    cams.push_back(DollyCamera(t));
    depths.emplace_back(kHeight, kWidth, CV_32FC1, cv::Scalar(5.0 + 0.2 * t));
  }
  // Six points on the plane z = 5, at least 6.9 px apart in every frame.
  const int n = 6;
  TrackSet gt(n, num_frames);
  for (int i = 0; i < n; ++i) {
    for (int t = 0; t < num_frames; ++t) {
      const Eigen::Vector3d x_in_world(-2.0 + 0.8 * i, 0.1 * i - 0.2, 5.0);
      gt.Xyz(i, t) = x_in_world.cast<float>();
      gt.Uv(i, t) = cams[t].intrinsics.Project(cams[t].cam_from_world * x_in_world).cast<float>();
    }
  }
  TrackSet tracks_2d = gt;
  tracks_2d.xyz.assign(tracks_2d.xyz.size(), 0.0f);
  // Track 1 is occluded in frames 2-3 by a 1 m occluder over its pixel, which must not be used.
  for (int t : {2, 3}) {
    tracks_2d.occluded[tracks_2d.Index(1, t)] = 1;
    const Eigen::Vector2f uv = gt.Uv(1, t);
    depths[t](cv::Rect(static_cast<int>(uv.x()) - 2, static_cast<int>(uv.y()) - 2, 6, 6))
        .setTo(cv::Scalar(1.0));
  }
  // Track 2 is occluded in frames 0-1 (held from frame 2).
  for (int t : {0, 1}) tracks_2d.occluded[tracks_2d.Index(2, t)] = 1;
  // Track 3 is visible but on a depth hole in frame 3 (NaN over its 2x2 bilinear cell).
  {
    const Eigen::Vector2f uv = gt.Uv(3, 3);
    const cv::Rect hole(
        static_cast<int>(std::floor(uv.x())) - 1, static_cast<int>(std::floor(uv.y())) - 1, 4, 4);
    depths[3](hole).setTo(cv::Scalar(kNaN));
  }
  // Track 4 is never visible; track 5 has no pixel (NaN) in frame 4.
  for (int t = 0; t < num_frames; ++t) tracks_2d.occluded[tracks_2d.Index(4, t)] = 1;
  tracks_2d.Uv(5, 4) = Eigen::Vector2f(kNaN, kNaN);
  tracks_2d.query_frame = {0, 0, 2, 0, 0, 0};

  const Sequence seq = MakeSequence(cams, depths);
  for (Interp interp : {Interp::kBilinear, Interp::kNearest, Interp::kEdgeAware}) {
    INFO(InterpName(interp));
    LiftOptions options;
    options.sampling.interp = interp;
    const LiftResult result = LiftTracks(seq, tracks_2d, options);
    const TrackSet& lifted = result.tracks;
    REQUIRE(lifted.Validate().empty());
    CHECK(lifted.occluded == tracks_2d.occluded);
    // Byte comparison: the NaN pixel of track 5 must be copied too.
    CHECK(std::memcmp(lifted.uv.data(), tracks_2d.uv.data(), lifted.uv.size() * sizeof(float)) ==
          0);
    for (int i = 0; i < n; ++i) {
      for (int t = 0; t < num_frames; ++t) {
        INFO("track " << i << " frame " << t);
        const size_t p = lifted.Index(i, t);
        const bool no_depth = i == 4 || (i == 5 && t == 4);
        const bool held = i == 2 && t < 2;
        if (no_depth) {
          CHECK(result.origin[p] == DepthOrigin::kNone);
          CHECK(std::isnan(lifted.xyz[3 * p]));
          continue;
        }
        if (held) {
          CHECK(result.origin[p] == DepthOrigin::kHeld);
          CHECK(result.z_in_cam[p] == result.z_in_cam[lifted.Index(2, 2)]);
          continue;
        }
        const bool filled = (i == 1 && (t == 2 || t == 3)) || (i == 3 && t == 3);
        CHECK(result.origin[p] == (filled ? DepthOrigin::kInterpolated : DepthOrigin::kSampled));
        CHECK(result.z_in_cam[p] == Approx(5.0 + 0.2 * t).epsilon(1e-6));
        CHECK((lifted.Xyz(i, t) - gt.Xyz(i, t)).norm() < 1e-5);
      }
    }
    // Query points are the lifted points at the query frame.
    CHECK((Eigen::Map<const Eigen::Vector3f>(&lifted.query_xyz[3 * 2]) - lifted.Xyz(2, 2)).norm() ==
          0.0f);
    const LiftStats& s = result.stats;
    CHECK(s.num_points == n * num_frames);
    CHECK(s.num_visible == n * num_frames - 2 - 2 - num_frames);
    CHECK(s.num_visible_no_depth == 2);  // track 3 frame 3, track 5 frame 4
    CHECK(s.num_sampled == s.num_visible - 2);
    CHECK(s.num_interpolated == 3);
    CHECK(s.num_held == 2);
    CHECK(s.num_no_depth == num_frames + 1);
    CHECK(s.num_at_discontinuity == 0);
    CHECK_THAT(s.Summary(), Catch::Contains("interpolated 3"));
    const Prediction prediction = result.AsPrediction("oracle+" + InterpName(interp));
    CHECK(prediction.method == "oracle+" + InterpName(interp));
    CHECK(prediction.occlusion_score.empty());
    CHECK(prediction.tracks.Validate().empty());
  }
}

TEST_CASE("LiftTracks edge-aware keeps a track on its surface at a depth step") {
  // Columns 0-31 at 2 m, 32-63 at 6 m; static camera.
  cv::Mat step(kHeight, kWidth, CV_32FC1, cv::Scalar(6.0));
  step(cv::Rect(0, 0, 32, kHeight)).setTo(cv::Scalar(2.0));
  const std::vector<Camera> cams(2, DollyCamera(0));
  const Sequence seq = MakeSequence(cams, {step, step.clone()});
  TrackSet tracks_2d(1, 2);
  tracks_2d.Uv(0, 0) = Eigen::Vector2f(30.0f, 20.0f);  // inside the foreground
  tracks_2d.Uv(0, 1) = Eigen::Vector2f(31.5f, 20.0f);  // half a pixel from the boundary
  auto lifted_z = [&](Interp interp, long* discontinuities) {
    LiftOptions options;
    options.sampling.interp = interp;
    const LiftResult result = LiftTracks(seq, tracks_2d, options);
    CHECK(result.z_in_cam[0] == 2.0f);
    *discontinuities = result.stats.num_at_discontinuity;
    return result.z_in_cam[1];
  };
  long discontinuities = 0;
  CHECK(lifted_z(Interp::kBilinear, &discontinuities) == Approx(4.0));
  CHECK(lifted_z(Interp::kNearest, &discontinuities) == 6.0f);  // 31.5 rounds to column 32
  CHECK(lifted_z(Interp::kEdgeAware, &discontinuities) == 2.0f);
  CHECK(discontinuities == 1);
}

// A random scene with steps, holes and occlusions, large enough for several parallel blocks.
struct RandomScene {
  Sequence seq;
  TrackSet tracks_2d;
  std::shared_ptr<std::vector<std::atomic<int>>> loads;
};

RandomScene MakeRandomScene(int num_tracks, int num_frames) {
  RandomScene scene;
  scene.loads = std::make_shared<std::vector<std::atomic<int>>>(num_frames);
  for (auto& count : *scene.loads) count = 0;
  std::vector<cv::Mat> depths;
  std::mt19937 rng(99);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  for (int t = 0; t < num_frames; ++t) {
    cv::Mat d(kHeight, kWidth, CV_32FC1);
    for (int y = 0; y < kHeight; ++y) {
      for (int x = 0; x < kWidth; ++x) {
        const float z = 1.0f + static_cast<float>((x + 3 * t) / 7 % 3) * 2.0f + 0.01f * y;
        d.at<float>(y, x) = unit(rng) < 0.05f ? 0.0f : z;
      }
    }
    depths.push_back(d);
    scene.seq.cameras.push_back(DollyCamera(t));
  }
  scene.seq.name = "random";
  scene.seq.width = kWidth;
  scene.seq.height = kHeight;
  auto loads = scene.loads;
  scene.seq.frames = std::make_shared<LambdaFrames>(num_frames, [depths, loads](int t) {
    ++(*loads)[t];
    FrameData f;
    f.depth = depths[t];
    return f;
  });
  scene.tracks_2d = TrackSet(num_tracks, num_frames);
  std::uniform_real_distribution<float> ud(-2.0f, kWidth + 1.0f), vd(-1.0f, kHeight - 0.5f);
  for (int i = 0; i < num_tracks; ++i) {
    for (int t = 0; t < num_frames; ++t) {
      scene.tracks_2d.Uv(i, t) = Eigen::Vector2f(ud(rng), vd(rng));
      scene.tracks_2d.occluded[scene.tracks_2d.Index(i, t)] = unit(rng) < 0.3f;
    }
  }
  return scene;
}

TEST_CASE("LiftTracks is bit-identical on any thread count and reads each frame once") {
  const RandomScene scene = MakeRandomScene(1500, 9);
  for (Interp interp : {Interp::kBilinear, Interp::kEdgeAware}) {
    INFO(InterpName(interp));
    LiftOptions options;
    options.sampling.interp = interp;
    SetNumThreads(1);
    options.frames_in_flight = 1;
    for (auto& count : *scene.loads) count = 0;
    const LiftResult serial = LiftTracks(scene.seq, scene.tracks_2d, options);
    for (const auto& count : *scene.loads) CHECK(count == 1);
    SetNumThreads(0);
    options.frames_in_flight = 4;
    const LiftResult parallel = LiftTracks(scene.seq, scene.tracks_2d, options);
    REQUIRE(serial.tracks.xyz.size() == parallel.tracks.xyz.size());
    CHECK(std::memcmp(serial.tracks.xyz.data(),
                      parallel.tracks.xyz.data(),
                      serial.tracks.xyz.size() * sizeof(float)) == 0);
    CHECK(serial.origin == parallel.origin);
    CHECK(serial.stats.Summary() == parallel.stats.Summary());
    // Every kind of origin occurs in this scene.
    CHECK(serial.stats.num_interpolated > 0);
    CHECK(serial.stats.num_held > 0);
    CHECK(serial.stats.num_visible_no_depth > 0);
    if (interp == Interp::kEdgeAware) CHECK(serial.stats.num_at_discontinuity > 0);
  }
}

TEST_CASE("LiftTracks rejects mismatched inputs") {
  const RandomScene scene = MakeRandomScene(4, 3);
  TrackSet wrong_length(4, 2);
  CHECK_THROWS_AS(LiftTracks(scene.seq, wrong_length, LiftOptions()), InvalidArgument);
  LiftOptions bad;
  bad.frames_in_flight = -1;
  CHECK_THROWS_AS(LiftTracks(scene.seq, scene.tracks_2d, bad), InvalidArgument);
  Sequence no_depth = scene.seq;
  no_depth.frames = std::make_shared<LambdaFrames>(3, [](int) { return FrameData(); });
  CHECK_THROWS_WITH(LiftTracks(no_depth, scene.tracks_2d, LiftOptions()),
                    Catch::Contains("frame 0: depth map missing"));
  Sequence small_depth = scene.seq;
  small_depth.frames = std::make_shared<LambdaFrames>(3, [](int) {
    FrameData f;
    f.depth = cv::Mat(kHeight / 2, kWidth / 2, CV_32FC1, cv::Scalar(1.0));
    return f;
  });
  CHECK_THROWS_WITH(LiftTracks(small_depth, scene.tracks_2d, LiftOptions()),
                    Catch::Contains("depth map is 32x24 but the camera is 64x48"));
  Sequence extra_frame = scene.seq;
  extra_frame.frames = std::make_shared<LambdaFrames>(4, [](int) { return FrameData(); });
  CHECK_THROWS_WITH(LiftTracks(extra_frame, scene.tracks_2d, LiftOptions()),
                    Catch::Contains("4 frames but 3 cameras"));
}

}  // namespace
}  // namespace lt3d
