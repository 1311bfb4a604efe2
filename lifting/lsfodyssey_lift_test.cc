// Lifting the real LSFOdyssey sample (shared/data/real/lsfodyssey_egobody_000005, formats.md
// section 2) with its GT 2D tracks, GT depth and GT cameras: the baselines' best case, where every
// depth error comes from the sampling rule itself.
#include <cmath>
#include <cstring>
#include <memory>

#include <catch2/catch.hpp>

#include "core/npz.h"
#include "lifting/lift.h"
#include "tests/test_util.h"

namespace lt3d {
namespace {

struct Sample {
  Sequence seq;
  TrackSet tracks_2d;
  std::vector<float> gt_z;  // N*T camera-frame depth from track_g
};

// Test-local reader (the project's LSFOdyssey loader lives in loaders/): cameras from
// intris/extris, frames decoded one at a time from the float16 depth array.
Sample ReadSample() {
  const auto dir = test::SharedDir() / "data/real/lsfodyssey_egobody_000005";
  const NpyArray track_g = NpzReader(dir / "track.npz").ReadExpect("track_g", {-1, -1, 5});
  auto deps = std::make_shared<NpyArray>(
      NpzReader(dir / "deps.npz").ReadExpect("deps", {-1, 1, -1, -1}).ToCOrder());
  const NpzReader intris(dir / "intris.npz");
  const std::vector<double> ks = intris.ReadExpect("intris", {1, -1, 3, 3}).ToDouble();
  const std::vector<double> cam_from_worlds = intris.ReadExpect("extris", {1, -1, 4, 4}).ToDouble();
  REQUIRE(deps->dtype == DType::kFloat16);

  const int num_frames = static_cast<int>(track_g.shape[0]);
  const int num_tracks = static_cast<int>(track_g.shape[1]);
  const int height = static_cast<int>(deps->shape[2]), width = static_cast<int>(deps->shape[3]);
  REQUIRE(static_cast<int>(deps->shape[0]) == num_frames);
  REQUIRE(ks.size() == 9u * num_frames);

  Sample sample;
  sample.seq.name = "lsfodyssey_egobody_000005";
  sample.seq.source_format = "lsfodyssey";
  sample.seq.width = width;
  sample.seq.height = height;
  for (int t = 0; t < num_frames; ++t) {
    const Eigen::Matrix3d K =
        Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(&ks[9 * t]);
    const Eigen::Matrix4d cam_from_world =
        Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(&cam_from_worlds[16 * t]);
    Camera cam;
    cam.intrinsics = Intrinsics::FromMatrix(K, width, height);
    cam.cam_from_world = Rigid3::FromMatrix(cam_from_world);
    sample.seq.cameras.push_back(cam);
  }
  sample.seq.frames = std::make_shared<LambdaFrames>(num_frames, [deps, width, height](int t) {
    FrameData frame;
    frame.depth.create(height, width, CV_32FC1);
    const size_t offset = static_cast<size_t>(t) * width * height;
    for (int y = 0; y < height; ++y) {
      float* row = frame.depth.ptr<float>(y);
      for (int x = 0; x < width; ++x) {
        uint16_t half;
        std::memcpy(&half, &deps->data[2 * (offset + static_cast<size_t>(y) * width + x)], 2);
        row[x] = HalfToFloat(half);
      }
    }
    return frame;
  });
  REQUIRE(sample.seq.Validate().empty());

  const std::vector<float> g = track_g.ToFloat();
  sample.tracks_2d = TrackSet(num_tracks, num_frames);
  sample.gt_z.resize(static_cast<size_t>(num_tracks) * num_frames);
  for (int t = 0; t < num_frames; ++t) {
    for (int i = 0; i < num_tracks; ++i) {
      const float* e = &g[5 * (static_cast<size_t>(t) * num_tracks + i)];
      const size_t p = sample.tracks_2d.Index(i, t);
      sample.tracks_2d.uv[2 * p] = e[0];
      sample.tracks_2d.uv[2 * p + 1] = e[1];
      sample.gt_z[p] = e[2];
      sample.tracks_2d.occluded[p] = e[3] < 0.5f;
      sample.tracks_2d.valid[p] = e[4] > 0.5f;
    }
  }
  sample.tracks_2d.SetQueriesToFirstVisible();
  return sample;
}

struct DepthErrors {
  long num_points = 0;  // visible, valid
  long num_off = 0;     // lifted depth more than 50 cm from GT, or none
  double Share() const { return static_cast<double>(num_off) / num_points; }
};

DepthErrors Measure(const Sample& sample, const LiftOptions& options) {
  const LiftResult result = LiftTracks(sample.seq, sample.tracks_2d, options);
  DepthErrors errors;
  for (size_t p = 0; p < sample.gt_z.size(); ++p) {
    if (sample.tracks_2d.occluded[p] || !sample.tracks_2d.valid[p]) continue;
    ++errors.num_points;
    if (!(std::abs(result.z_in_cam[p] - sample.gt_z[p]) <= 0.5f)) ++errors.num_off;
  }
  return errors;
}

// Measured on this sample (9126 visible valid points of 256 tracks x 40 frames), default options:
// bilinear 833 off (9.13%), nearest 277 (3.04%), edge-aware 27 (0.30%; the same for edge_ratio
// 1.02 to 1.2). protocols.md reports about 9% vs 3% for bilinear vs nearest. Shifting the pixels by
// +-0.5 px makes both modes worse (bilinear 9.7-9.8%, nearest 3.2-3.8%), consistent with the
// sample's pixels following the OpenCV centre convention.
TEST_CASE("real LSFOdyssey sample: bilinear lifting puts far more points 50 cm off than nearest") {
  const Sample sample = ReadSample();
  LiftOptions options;
  options.sampling.interp = Interp::kBilinear;
  const DepthErrors bilinear = Measure(sample, options);
  options.sampling.interp = Interp::kNearest;
  const DepthErrors nearest = Measure(sample, options);
  options.sampling.interp = Interp::kEdgeAware;
  const DepthErrors edge_aware = Measure(sample, options);
  CAPTURE(bilinear.num_off, nearest.num_off, edge_aware.num_off, bilinear.num_points);
  REQUIRE(bilinear.num_points == 9126);
  // Blending across object boundaries: the paper's point, by a clear margin.
  CHECK(bilinear.Share() > 2 * nearest.Share());
  CHECK(bilinear.Share() > 0.07);
  CHECK(bilinear.Share() < 0.11);
  CHECK(nearest.Share() > 0.02);
  CHECK(nearest.Share() < 0.04);
  // Following the track's own surface recovers most of what nearest still gets wrong.
  CHECK(edge_aware.Share() < 0.5 * nearest.Share());
}

}  // namespace
}  // namespace lt3d
