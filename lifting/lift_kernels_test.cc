#include "lifting/lift_kernels.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <random>
#include <vector>

#include <catch2/catch.hpp>

#include "core/parallel.h"
#include "lifting/depth_sampling.h"

namespace lt3d {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

// Cameras with random rotations, positions and intrinsics.
std::vector<Camera> RandomCameras(int num_frames, std::mt19937& rng) {
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> focal(200, 900), centre(100, 500);
  std::vector<Camera> cams(num_frames);
  for (Camera& cam : cams) {
    const Eigen::Quaterniond rotation(normal(rng), normal(rng), normal(rng), normal(rng));
    cam.cam_from_world = Rigid3(rotation, Eigen::Vector3d(normal(rng), normal(rng), normal(rng)));
    cam.intrinsics.fx = focal(rng);
    cam.intrinsics.fy = focal(rng);
    cam.intrinsics.cx = centre(rng);
    cam.intrinsics.cy = centre(rng);
    cam.intrinsics.width = 640;
    cam.intrinsics.height = 480;
  }
  return cams;
}

// Pixels and depths with the edge values mixed in: NaN and infinite pixels, depths that are NaN,
// infinite, zero, negative, subnormal or so large that the world point overflows float.
void RandomPoints(size_t n, std::mt19937& rng, std::vector<float>* uv, std::vector<float>* z) {
  const float odd[] = {kNaN, kInf, -kInf, 0.0f, -0.0f, -3.0f, 1e-42f, 3e38f, -1e30f};
  std::uniform_real_distribution<float> pixel(-50.0f, 700.0f), depth(0.1f, 50.0f), unit(0, 1);
  std::uniform_int_distribution<int> pick(0, 8);
  uv->resize(2 * n);
  z->resize(n);
  for (size_t k = 0; k < n; ++k) {
    (*uv)[2 * k] = unit(rng) < 0.05f ? odd[pick(rng)] : pixel(rng);
    (*uv)[2 * k + 1] = unit(rng) < 0.05f ? odd[pick(rng)] : pixel(rng);
    (*z)[k] = unit(rng) < 0.1f ? odd[pick(rng)] : depth(rng);
  }
}

struct Run {
  std::vector<float> xyz;
  std::vector<DepthOrigin> origin;
};

Run BackProject(const LiftCameras& cams,
                int t0,
                const std::vector<float>& uv,
                const std::vector<float>& z,
                KernelPath path) {
  Run run;
  run.xyz.assign(3 * z.size(), -7.0f);
  run.origin.assign(z.size(), DepthOrigin::kHeld);
  BackProjectRun(cams, t0, uv.data(), z.data(), z.size(), run.xyz.data(), run.origin.data(), path);
  return run;
}

bool SameBits(const Run& a, const Run& b) {
  return a.xyz.size() == b.xyz.size() &&
         std::memcmp(a.xyz.data(), b.xyz.data(), a.xyz.size() * sizeof(float)) == 0 &&
         a.origin == b.origin;
}

TEST_CASE("BackProjectRun's scalar path is Unproject then world_from_cam, NaN where not finite") {
  std::mt19937 rng(7);
  const std::vector<Camera> cams = RandomCameras(3, rng);
  const LiftCameras lift_cams(cams);
  std::vector<float> uv, z;
  RandomPoints(1000, rng, &uv, &z);
  const int t0 = 2;
  const Run run = BackProject(lift_cams, t0, uv, z, KernelPath::kScalar);
  size_t num_none = 0;
  for (size_t k = 0; k < z.size(); ++k) {
    const int t = static_cast<int>((t0 + k) % 3);
    const bool finite = std::isfinite(uv[2 * k]) && std::isfinite(uv[2 * k + 1]) &&
                        std::isfinite(z[k]);
    float expected[3] = {kNaN, kNaN, kNaN};
    if (finite) {
      const Eigen::Vector3d x_in_world =
          cams[t].WorldFromCam() * cams[t].intrinsics.Unproject(uv[2 * k], uv[2 * k + 1], z[k]);
      for (int c = 0; c < 3; ++c) expected[c] = static_cast<float>(x_in_world[c]);
    }
    REQUIRE(std::memcmp(&run.xyz[3 * k], expected, sizeof(expected)) == 0);
    // Untouched (the caller's value) unless the point has no position.
    REQUIRE(run.origin[k] == (finite ? DepthOrigin::kHeld : DepthOrigin::kNone));
    num_none += !finite;
  }
  // The edge values are in the input: about 67 of the 1000 points are expected not finite
  // (5% of u and of v, 10% of z are edge values, a third of them NaN or infinite), none without
  // them.
  REQUIRE(num_none > 30);
}

TEST_CASE("BackProjectRun's AVX2 path gives the scalar path's bits on edge values") {
  if (!KernelPathAvailable(KernelPath::kAvx2)) {
    WARN("no AVX2 on this CPU: only the scalar path runs");
    return;
  }
  std::mt19937 rng(11);
  // Fewer frames than the 4 lanes, a run that is not a multiple of 4, every start frame.
  for (int num_frames : {1, 2, 3, 5, 8}) {
    const LiftCameras cams(RandomCameras(num_frames, rng));
    for (size_t n : {size_t{1}, size_t{3}, size_t{4}, size_t{7}, size_t{1001}}) {
      std::vector<float> uv, z;
      RandomPoints(n, rng, &uv, &z);
      for (int t0 = 0; t0 < num_frames; ++t0) {
        const Run scalar = BackProject(cams, t0, uv, z, KernelPath::kScalar);
        const Run avx2 = BackProject(cams, t0, uv, z, KernelPath::kAvx2);
        INFO("frames " << num_frames << ", points " << n << ", first frame " << t0);
        REQUIRE(SameBits(scalar, avx2));
      }
    }
  }
  // The comparison sees a wrong answer: the cameras of the next frame (off by one) differ from
  // the scalar bits.
  const LiftCameras cams(RandomCameras(5, rng));
  std::vector<float> uv, z;
  RandomPoints(1001, rng, &uv, &z);
  const Run scalar = BackProject(cams, 0, uv, z, KernelPath::kScalar);
  REQUIRE(SameBits(scalar, BackProject(cams, 0, uv, z, KernelPath::kAvx2)));
  REQUIRE_FALSE(SameBits(scalar, BackProject(cams, 1, uv, z, KernelPath::kAvx2)));
}

// LiftTracks against a per-point reference written from its contract (lift.h): sample each
// visible point alone, fill each track in time, back-project with Unproject and world_from_cam.
// Enough tracks for several growth steps of the result and blocks with and without occluded
// points; depth holes, NaN and out-of-image pixels.
TEST_CASE("LiftTracks matches a per-point reference bit for bit") {
  std::mt19937 rng(23);
  const int num_tracks = 5000, num_frames = 5, width = 640, height = 480;
  const std::vector<Camera> cams = RandomCameras(num_frames, rng);
  std::uniform_real_distribution<float> unit(0, 1);
  std::vector<FrameData> frames(num_frames);
  for (FrameData& frame : frames) {
    frame.depth = cv::Mat(height, width, CV_32FC1);
    for (int y = 0; y < height; ++y) {
      for (int x = 0; x < width; ++x) {
        const float hole = unit(rng);
        frame.depth.at<float>(y, x) = hole < 0.03f ? kNaN : hole < 0.06f ? 0.0f : 1 + 9 * unit(rng);
      }
    }
  }
  Sequence seq;
  seq.name = "lift_kernels_test";
  seq.width = width;
  seq.height = height;
  seq.cameras = cams;
  const std::vector<FrameData> frames_copy = frames;
  seq.frames = std::make_shared<InMemoryFrames>(std::move(frames));
  TrackSet tracks_2d(num_tracks, num_frames);
  std::uniform_real_distribution<float> pixel(-5.0f, width + 5.0f);
  for (int i = 0; i < num_tracks; ++i) {
    // Tracks 0-2047 never occluded (their blocks sample in place), the rest often.
    const float occlusion = i < 2048 ? 0.0f : 0.3f;
    for (int t = 0; t < num_frames; ++t) {
      const size_t p = tracks_2d.Index(i, t);
      tracks_2d.uv[2 * p] = unit(rng) < 0.01f ? kNaN : pixel(rng);
      tracks_2d.uv[2 * p + 1] = pixel(rng) * height / width;
      tracks_2d.occluded[p] = unit(rng) < occlusion;
      tracks_2d.valid[p] = 1;
    }
  }
  tracks_2d.SetQueriesToFirstVisible();
  SetNumThreads(1);
  const LiftResult lifted = LiftTracks(seq, tracks_2d, LiftOptions());
  SetNumThreads(0);

  std::vector<float> xyz(3 * tracks_2d.uv.size() / 2), xyz_still(xyz.size());
  std::vector<DepthOrigin> origin(xyz.size() / 3);
  const DepthSampleOptions bilinear;
  for (int i = 0; i < num_tracks; ++i) {
    std::vector<float> z(num_frames);
    std::vector<uint8_t> sampled(num_frames);
    for (int t = 0; t < num_frames; ++t) {
      const size_t p = tracks_2d.Index(i, t);
      if (tracks_2d.occluded[p]) continue;
      const DepthSample s = SampleDepth(DepthView::FromMat(frames_copy[t].depth),
                                        tracks_2d.uv[2 * p],
                                        tracks_2d.uv[2 * p + 1],
                                        bilinear);
      sampled[t] = s.z.has_value();
      z[t] = s.z.value_or(kNaN);
    }
    InterpolateDepthOverTime(num_frames, sampled.data(), z.data(), &origin[tracks_2d.Index(i, 0)]);
    for (int t = 0; t < num_frames; ++t) {
      const size_t p = tracks_2d.Index(i, t);
      const float u = tracks_2d.uv[2 * p], v = tracks_2d.uv[2 * p + 1];
      // The wrong answer beside it: every frame back-projected with frame 0's camera.
      for (int still = 0; still < 2; ++still) {
        const Camera& cam = cams[still ? 0 : t];
        float* out = still ? &xyz_still[3 * p] : &xyz[3 * p];
        out[0] = out[1] = out[2] = kNaN;
        if (std::isfinite(u) && std::isfinite(v) && std::isfinite(z[t])) {
          const Eigen::Vector3d x = cam.WorldFromCam() * cam.intrinsics.Unproject(u, v, z[t]);
          for (int c = 0; c < 3; ++c) out[c] = static_cast<float>(x[c]);
        }
      }
      if (std::isnan(xyz[3 * p])) origin[p] = DepthOrigin::kNone;
    }
  }
  REQUIRE(std::memcmp(lifted.tracks.xyz.data(), xyz.data(), xyz.size() * sizeof(float)) == 0);
  REQUIRE(std::memcmp(
              lifted.tracks.xyz.data(), xyz_still.data(), xyz.size() * sizeof(float)) != 0);
  REQUIRE(lifted.origin == origin);
  REQUIRE(std::memcmp(lifted.tracks.uv.data(),
                      tracks_2d.uv.data(),
                      tracks_2d.uv.size() * sizeof(float)) == 0);
  REQUIRE(lifted.tracks.occluded == tracks_2d.occluded);
  REQUIRE(lifted.tracks.valid == tracks_2d.valid);
  long counts[4] = {0, 0, 0, 0};
  for (DepthOrigin o : origin) ++counts[static_cast<int>(o)];
  // Every kind of origin occurs, and the stats count them.
  for (long count : counts) REQUIRE(count > 0);
  REQUIRE(lifted.stats.num_interpolated == counts[1]);
  REQUIRE(lifted.stats.num_held == counts[2]);
  REQUIRE(lifted.stats.num_no_depth == counts[3]);
}

}  // namespace
}  // namespace lt3d
