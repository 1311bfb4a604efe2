#include "lifting/world_cloud.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <random>

#include <catch2/catch.hpp>

#include "core/error.h"
#include "core/parallel.h"

namespace lt3d {
namespace {

// A random camera looking at the origin from about 5 m.
Camera RandomCamera(std::mt19937& rng, int width, int height) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  Camera cam;
  cam.intrinsics.fx = 0.8 * width + 50 * unit(rng);
  cam.intrinsics.fy = cam.intrinsics.fx * (1 + 0.05 * unit(rng));
  cam.intrinsics.cx = 0.5 * (width - 1) + 3 * unit(rng);
  cam.intrinsics.cy = 0.5 * (height - 1) + 3 * unit(rng);
  cam.intrinsics.width = width;
  cam.intrinsics.height = height;
  const Eigen::Vector3d centre(5 * unit(rng), 5 * unit(rng), 2 + unit(rng));
  cam.cam_from_world =
      LookAtCamFromWorld(centre, Eigen::Vector3d(0, 0, 0.5), Eigen::Vector3d::UnitZ());
  return cam;
}

// Frame t of a seeded random video: depths in (0.2, 40) m with a share of no-depth pixels (0,
// negative, NaN, inf) and random colours. At 5% and these widths some rows have every depth and
// most have holes, so the kernel's two row paths both run.
FrameData RandomFrame(int t, int width, int height, float no_depth_share = 0.05f) {
  std::mt19937 rng(1000 + t);
  std::uniform_real_distribution<float> depth(0.2f, 40.0f), unit(0.0f, 1.0f);
  const float no_depth[] = {
      0.0f, -1.0f, std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity()};
  FrameData frame;
  frame.depth.create(height, width, CV_32FC1);
  frame.rgb.create(height, width, CV_8UC3);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      frame.depth.at<float>(y, x) =
          unit(rng) < no_depth_share ? no_depth[static_cast<int>(unit(rng) * 3.999f)] : depth(rng);
      frame.rgb.at<cv::Vec3b>(y, x) = cv::Vec3b(rng() % 256, rng() % 256, rng() % 256);
    }
  }
  return frame;
}

Sequence RandomVideo(int num_frames, int width, int height) {
  Sequence seq;
  seq.name = "random";
  seq.width = width;
  seq.height = height;
  std::mt19937 rng(7);
  for (int t = 0; t < num_frames; ++t) seq.cameras.push_back(RandomCamera(rng, width, height));
  seq.frames = std::make_shared<LambdaFrames>(
      num_frames, [width, height](int t) { return RandomFrame(t, width, height); });
  return seq;
}

bool SameBits(const WorldCloud& a, const WorldCloud& b) {
  // memcmp needs valid pointers even for 0 bytes, and an empty vector's data() may be null.
  auto same = [](const auto& x, const auto& y) {
    return x.size() == y.size() &&
           (x.empty() || std::memcmp(x.data(), y.data(), x.size() * sizeof(x[0])) == 0);
  };
  return a.frame == b.frame && same(a.xyz_in_world, b.xyz_in_world) && same(a.rgb, b.rgb) &&
         same(a.pixel_index, b.pixel_index);
}

TEST_CASE("world_cloud: BackProjectFrame agrees with the per-pixel formula") {
  std::mt19937 rng(3);
  BackProjectOptions everything;
  everything.pixel_index = true;
  WorldCloud reused;
  for (int trial = 0; trial < 6; ++trial) {
    // Sizes up and down, so the reused cloud both grows and shrinks; trial 0 has no holes.
    const int W = 37 + 11 * (trial % 3), H = 23 + 7 * (trial % 4);
    const Camera cam = RandomCamera(rng, W, H);
    const FrameData frame = RandomFrame(trial, W, H, trial == 0 ? 0.0f : 0.05f);
    const WorldCloud cloud = BackProjectFrame(frame, cam, trial, everything);
    CHECK(cloud.frame == trial);
    BackProjectFrame(frame, cam, trial, everything, &reused);
    CHECK(SameBits(reused, cloud));
    const Rigid3 world_from_cam = cam.WorldFromCam();
    const Eigen::Matrix3d R = world_from_cam.rotation.toRotationMatrix();
    const Intrinsics& K = cam.intrinsics;
    size_t n = 0, exact = 0;
    double max_rel_err = 0;
    for (int y = 0; y < H; ++y) {
      for (int x = 0; x < W; ++x) {
        const float z = frame.depth.at<float>(y, x);
        if (!(std::isfinite(z) && z > 0)) continue;
        REQUIRE(n < cloud.NumPoints());
        CHECK(cloud.pixel_index[n] == y * W + x);
        const Eigen::Vector3d expected = cam.WorldFromCam() * cam.intrinsics.Unproject(x, y, z);
        const Eigen::Vector3d got = Eigen::Vector3f(&cloud.xyz_in_world[3 * n]).cast<double>();
        // Relative to the terms summed: the ray times z, and the camera centre.
        const double scale =
            1 + (expected - cam.CentreInWorld()).norm() + cam.CentreInWorld().norm();
        max_rel_err = std::max(max_rel_err, (got - expected).norm() / scale);
        // The kernel's own arithmetic, one pixel at a time: the SIMD rows give the same bits.
        bool same = true;
        for (int c = 0; c < 3; ++c) {
          const double column = (x - K.cx) / K.fx * R(c, 0);
          const double row = (y - K.cy) / K.fy * R(c, 1) + R(c, 2);
          const float coordinate =
              static_cast<float>(z * (column + row) + world_from_cam.translation[c]);
          same = same && std::memcmp(&coordinate, &cloud.xyz_in_world[3 * n + c], 4) == 0;
        }
        exact += same;
        const cv::Vec3b rgb = frame.rgb.at<cv::Vec3b>(y, x);
        for (int c = 0; c < 3; ++c) CHECK(cloud.rgb[3 * n + c] == rgb[c]);
        ++n;
      }
    }
    CHECK(n == cloud.NumPoints());
    CHECK(cloud.rgb.size() == 3 * n);
    CHECK(cloud.pixel_index.size() == n);
    if (trial == 0) {
      CHECK(n == static_cast<size_t>(W * H));
    } else {
      CHECK(n > 0.9 * W * H);
    }
    // Double arithmetic rounded to float once: half a float ulp (2^-24 = 6e-8) of the terms.
    INFO("max relative error " << max_rel_err);
    CHECK(max_rel_err < 1e-7);
    CHECK(exact == n);

    // Leaving arrays out leaves the others as they were.
    WorldCloud expected_default = cloud;
    expected_default.pixel_index.clear();
    CHECK(SameBits(BackProjectFrame(frame, cam, trial), expected_default));
    BackProjectOptions points_only;
    points_only.colour = false;
    WorldCloud expected_points = expected_default;
    expected_points.rgb.clear();
    CHECK(SameBits(BackProjectFrame(frame, cam, trial, points_only), expected_points));
    FrameData depth_only;
    depth_only.depth = frame.depth;
    CHECK(SameBits(BackProjectFrame(depth_only, cam, trial), expected_points));
  }

  FrameData no_depth;
  no_depth.rgb = cv::Mat(4, 4, CV_8UC3);
  CHECK_THROWS_AS(BackProjectFrame(no_depth, Camera(), 0), InvalidArgument);
  FrameData mismatched = RandomFrame(0, 8, 8);
  mismatched.rgb = cv::Mat(4, 8, CV_8UC3);
  CHECK_THROWS_AS(BackProjectFrame(mismatched, Camera(), 0), InvalidArgument);
}

TEST_CASE("world_cloud: the pipeline's clouds equal the serial reference bit for bit") {
  const Sequence seq = RandomVideo(23, 64, 40);
  BackProjectOptions everything;
  everything.pixel_index = true;
  BackProjectOptions points_only;
  points_only.colour = false;
  for (const BackProjectOptions& cloud_options : {BackProjectOptions(), everything, points_only}) {
    INFO("colour " << cloud_options.colour << ", pixel index " << cloud_options.pixel_index);
    std::vector<WorldCloud> serial;
    for (int t = 0; t < seq.NumFrames(); ++t) {
      serial.push_back(BackProjectFrame(seq.Frame(t), seq.cameras[t], t, cloud_options));
    }
    for (int threads : {1, 2, 4}) {
      for (int in_flight : {0, 1, 3}) {
        INFO("threads " << threads << ", frames in flight " << in_flight);
        SetNumThreads(threads);
        WorldCloudPipelineOptions options;
        options.max_frames_in_flight = in_flight;
        options.cloud = cloud_options;
        std::vector<WorldCloud> clouds;
        const WorldCloudPipelineResult result = RunWorldCloudPipeline(
            seq, options, [&](const WorldCloud& cloud) { clouds.push_back(cloud); });
        REQUIRE(clouds.size() == serial.size());
        size_t points = 0;
        for (size_t t = 0; t < serial.size(); ++t) {
          CHECK(SameBits(clouds[t], serial[t]));
          points += serial[t].NumPoints();
        }
        CHECK(result.num_frames == 23);
        CHECK(result.num_points == points);
        CHECK(result.load_cpu_seconds > 0);
        CHECK(result.LoadShare() > 0);
        CHECK(result.LoadShare() < 1);
      }
    }
    SetNumThreads(0);

    // A range of frames.
    WorldCloudPipelineOptions range;
    range.begin_frame = 5;
    range.end_frame = 9;
    range.cloud = cloud_options;
    std::vector<int> frames;
    RunWorldCloudPipeline(seq, range, [&](const WorldCloud& cloud) {
      CHECK(SameBits(cloud, serial[cloud.frame]));
      frames.push_back(cloud.frame);
    });
    CHECK(frames == std::vector<int>{5, 6, 7, 8});
  }
}

TEST_CASE("world_cloud: a failing frame or bad options stop the pipeline with the error") {
  Sequence seq = RandomVideo(12, 16, 16);
  const std::shared_ptr<const FrameSource> frames = seq.frames;
  seq.frames = std::make_shared<LambdaFrames>(12, [frames](int t) {
    if (t == 7) throw IoError("frame 7 is unreadable");
    return frames->Load(t);
  });
  int consumed = 0;
  CHECK_THROWS_AS(RunWorldCloudPipeline(seq, {}, [&](const WorldCloud&) { ++consumed; }), IoError);
  CHECK(consumed <= 7);

  WorldCloudPipelineOptions past_end;
  past_end.end_frame = 13;
  CHECK_THROWS_AS(RunWorldCloudPipeline(seq, past_end, [](const WorldCloud&) {}), InvalidArgument);
  WorldCloudPipelineOptions backwards;
  backwards.begin_frame = 4;
  backwards.end_frame = 2;
  CHECK_FALSE(backwards.Validate().empty());
}

}  // namespace
}  // namespace lt3d
