// Test fixtures of the baselines suites: a smooth random texture translating across the image by a
// known offset per frame, seen by a fixed camera as a fronto-parallel plane, with exact GT tracks.
#pragma once

#include <cstdint>
#include <memory>
#include <random>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "core/geometry.h"
#include "core/sequence.h"
#include "core/tracks.h"

namespace lt3d::test {

constexpr int kWidth = 192, kHeight = 160;
constexpr double kFocal = 200;

// A smooth random texture (blurred uniform noise, contrast-stretched to 0..255), RGB.
inline cv::Mat SmoothTexture(int width, int height, uint64_t seed) {
  cv::Mat noise(height, width, CV_32FC1);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::UNIFORM, 0.0, 1.0);
  cv::GaussianBlur(noise, noise, cv::Size(0, 0), 2.0);
  cv::normalize(noise, noise, 0, 255, cv::NORM_MINMAX);
  cv::Mat grey, rgb;
  noise.convertTo(grey, CV_8UC1);
  cv::cvtColor(grey, rgb, cv::COLOR_GRAY2RGB);
  return rgb;
}

// Frame t shows the texture moved by t * (dx, dy) pixels; depth (when > 0) is that constant.
inline std::vector<FrameData> TranslatingFrames(int num_frames,
                                                float dx,
                                                float dy,
                                                float depth = 0) {
  const int margin = 64;
  const cv::Mat texture = SmoothTexture(kWidth + 2 * margin, kHeight + 2 * margin, 17);
  std::vector<FrameData> frames(num_frames);
  for (int t = 0; t < num_frames; ++t) {
    // WARP_INVERSE_MAP: dst(x, y) = src(x + margin - t dx, y + margin - t dy).
    const cv::Matx23f dst_to_src(1, 0, margin - t * dx, 0, 1, margin - t * dy);
    cv::warpAffine(texture,
                   frames[t].rgb,
                   dst_to_src,
                   cv::Size(kWidth, kHeight),
                   cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                   cv::BORDER_REFLECT);
    if (depth > 0) frames[t].depth = cv::Mat(kHeight, kWidth, CV_32FC1, cv::Scalar(depth));
  }
  return frames;
}

// A camera away from the world origin, so that world and camera coordinates differ.
inline Camera TestCamera() {
  Camera camera;
  camera.intrinsics =
      Intrinsics{kFocal, kFocal, (kWidth - 1) / 2.0, (kHeight - 1) / 2.0, kWidth, kHeight};
  camera.cam_from_world = LookAtCamFromWorld({1, -6, 2}, {0.5, 0, 1}, {0, 0, 1});
  return camera;
}

inline Sequence MakeSequence(std::vector<FrameData> frames) {
  Sequence seq;
  seq.name = "translating";
  seq.source_format = "test";
  seq.width = kWidth;
  seq.height = kHeight;
  seq.cameras.assign(frames.size(), TestCamera());
  seq.frames = std::make_shared<InMemoryFrames>(std::move(frames));
  return seq;
}

// n queries at random frames inside the image's central region, which stays in view of every
// frame for shifts up to about 4 px per frame over 8 frames.
inline TrackSet RandomQueries(int n, int num_frames, uint64_t seed) {
  TrackSet queries(n, num_frames);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(50, kWidth - 50), v(45, kHeight - 45);
  std::uniform_int_distribution<int> frame(0, num_frames - 1);
  for (int i = 0; i < n; ++i) {
    queries.query_frame[i] = frame(rng);
    queries.query_uv[2 * i] = u(rng);
    queries.query_uv[2 * i + 1] = v(rng);
  }
  return queries;
}

// The translating texture as a fronto-parallel plane at `depth` metres in front of TestCamera(),
// with GT tracks of RandomQueries(n): uv moves by (dx, dy) per frame, xyz is its back-projection
// (world frame), every point visible and valid except track 0, marked occluded at frame
// `occluded_frame` when that is not its query frame.
inline Sequence PlanarSequence(
    int num_frames, float dx, float dy, float depth, int n, int occluded_frame = -1) {
  Sequence seq = MakeSequence(TranslatingFrames(num_frames, dx, dy, depth));
  TrackSet gt = RandomQueries(n, num_frames, 8);
  const Camera camera = TestCamera();
  const Rigid3 world_from_cam = camera.WorldFromCam();
  for (int i = 0; i < n; ++i) {
    const int tq = gt.query_frame[i];
    for (int t = 0; t < num_frames; ++t) {
      const float u = gt.query_uv[2 * i] + (t - tq) * dx,
                  v = gt.query_uv[2 * i + 1] + (t - tq) * dy;
      gt.Uv(i, t) = Eigen::Vector2f(u, v);
      gt.Xyz(i, t) = (world_from_cam * camera.intrinsics.Unproject(u, v, depth)).cast<float>();
      if (t == tq) {
        for (int k = 0; k < 3; ++k) gt.query_xyz[3 * i + k] = gt.Xyz(i, t)[k];
      }
    }
  }
  if (occluded_frame >= 0 && gt.query_frame[0] != occluded_frame)
    gt.occluded[gt.Index(0, occluded_frame)] = 1;
  seq.gt = gt;
  return seq;
}

}  // namespace lt3d::test
