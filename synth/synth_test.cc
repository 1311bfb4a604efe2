#include "synth/synth.h"

#include <cmath>
#include <cstring>
#include <set>
#include <vector>

#include <catch2/catch.hpp>

#include "core/error.h"
#include "core/hdf5_io.h"
#include "core/parallel.h"
#include "synth/scene.h"
#include "tests/test_util.h"

namespace lt3d::synth {
namespace {

bool SameBits(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  return std::memcmp(a.data, b.data, a.total() * a.elemSize()) == 0;
}

template <typename T>
bool SameBits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

bool SameTracks(const TrackSet& a, const TrackSet& b) {
  return a.num_tracks == b.num_tracks && a.num_frames == b.num_frames && SameBits(a.xyz, b.xyz) &&
         SameBits(a.uv, b.uv) && SameBits(a.occluded, b.occluded) && SameBits(a.valid, b.valid) &&
         SameBits(a.query_frame, b.query_frame) && SameBits(a.query_xyz, b.query_xyz) &&
         SameBits(a.query_uv, b.query_uv);
}

SynthOptions SmallOdyssey(uint64_t seed) {
  SynthOptions options = ParsePreset("odyssey");
  options.seed = seed;
  options.num_frames = 60;
  options.width = 160;
  options.height = 90;
  options.num_tracks = 64;
  return options;
}

SynthOptions SmallFlyingThings(uint64_t seed) {
  SynthOptions options = ParsePreset("flyingthings");
  options.seed = seed;
  options.num_frames = 3;
  options.width = 160;
  options.height = 90;
  options.flow_points = 2000;
  return options;
}

TEST_CASE("synth: presets and data specs") {
  for (const std::string& name : PresetNames()) {
    const SynthOptions options = ParsePreset(name);
    CHECK(options.preset == name);
    CHECK(options.Validate().empty());
  }
  const SynthOptions kubric = ParsePreset("kubric");
  CHECK(kubric.num_frames == 24);
  CHECK(kubric.width == 256);
  CHECK(kubric.height == 256);
  CHECK(kubric.num_tracks == 256);
  CHECK(kubric.query_mode == QueryMode::kStrided);
  const SynthOptions odyssey = ParsePreset("odyssey");
  CHECK(odyssey.num_frames == 300);
  CHECK(odyssey.query_mode == QueryMode::kFirst);
  CHECK(ParsePreset("flyingthings").flow_points == 8192);

  CHECK(OptionsForSpec("kubric:7").seed == 7);
  CHECK(OptionsForSpec("kubric:7").SequenceName() == "kubric_seed7");
  CHECK(OptionsForSpec("synth:odyssey:3").preset == "odyssey");
  CHECK(OptionsForSpec("synth:odyssey:3").seed == 3);
  CHECK(OptionsForSpec("flyingthings").seed == 0);
  CHECK_THROWS_AS(ParsePreset("movi"), InvalidArgument);
  CHECK_THROWS_AS(OptionsForSpec("kubric:x"), InvalidArgument);
  CHECK_THROWS_AS(OptionsForSpec("kubric:-1"), InvalidArgument);
  CHECK_THROWS_AS(OptionsForSpec("kubric:7:1"), InvalidArgument);
}

TEST_CASE("synth: Validate names the bad option") {
  SynthOptions options;
  options.width = 4;
  CHECK(options.Validate().find("image size") != std::string::npos);
  options = SynthOptions();
  options.max_objects = 2;
  CHECK(options.Validate().find("object count") != std::string::npos);
  options = SynthOptions();
  options.object_track_fraction = 1.5;
  CHECK(options.Validate().find("object_track_fraction") != std::string::npos);
  CHECK_THROWS_AS(GenerateSequence(options), InvalidArgument);
}

TEST_CASE("synth: a kubric sequence is consistent and its queries are strided and visible") {
  const Sequence seq = GenerateSequence(ParsePreset("kubric"));
  CHECK(seq.Validate().empty());
  CHECK(seq.name == "kubric_seed0");
  CHECK(seq.source_format == "synth");
  CHECK(seq.NumFrames() == 24);
  CHECK(seq.query_mode == QueryMode::kStrided);
  REQUIRE(seq.gt.has_value());
  const TrackSet& gt = *seq.gt;
  CHECK(gt.num_tracks == 256);
  std::set<int> query_frames;
  for (int i = 0; i < gt.num_tracks; ++i) {
    const int t = gt.query_frame[i];
    REQUIRE(t >= 0);
    query_frames.insert(t);
    CHECK(gt.Valid(i, t));
    CHECK_FALSE(gt.Occluded(i, t));
    CHECK(gt.query_uv[2 * i] == gt.Uv(i, t).x());
    CHECK(gt.query_xyz[3 * i + 2] == gt.Xyz(i, t).z());
  }
  CHECK(query_frames.size() > 12);
  const FrameData frame = seq.Frame(3);
  CHECK(frame.rgb.type() == CV_8UC3);
  CHECK(frame.depth.type() == CV_32FC1);
  CHECK(frame.mask.type() == CV_32SC1);
  CHECK(frame.normals.type() == CV_32FC3);
  CHECK(frame.rgb.cols == 256);
}

TEST_CASE("synth: an odyssey sequence queries every track at frame 0") {
  const Sequence seq = GenerateSequence(SmallOdyssey(2));
  CHECK(seq.Validate().empty());
  CHECK(seq.query_mode == QueryMode::kFirst);
  const TrackSet& gt = *seq.gt;
  for (int i = 0; i < gt.num_tracks; ++i) {
    CHECK(gt.query_frame[i] == 0);
    CHECK(gt.Valid(i, 0));
    CHECK_FALSE(gt.Occluded(i, 0));
  }
}

TEST_CASE("synth: GT tracks agree with the rendered depth, masks and cameras") {
  const SynthOptions options = SmallOdyssey(4);
  const SynthScene scene(options);
  std::vector<SurfacePoint> points;
  const TrackSet gt = GenerateTracks(scene, &points);
  int on_objects = 0;
  for (const SurfacePoint& p : points) on_objects += p.instance > 0 ? 1 : 0;
  CHECK(on_objects >= gt.num_tracks / 5);
  int visible = 0, occluded_in_frame = 0, invalid = 0;
  for (int t = 0; t < gt.num_frames; ++t) {
    const FrameData frame = scene.Render(t);
    const Camera& camera = scene.Cameras()[t];
    for (int i = 0; i < gt.num_tracks; ++i) {
      const Eigen::Vector3d x_in_cam = camera.cam_from_world * gt.Xyz(i, t).cast<double>();
      const double z = x_in_cam.z();
      if (z > 0) {
        const Eigen::Vector2d uv = camera.intrinsics.Project(x_in_cam);
        CHECK((uv - gt.Uv(i, t).cast<double>()).norm() < 1e-3);
        CHECK(gt.Valid(i, t) == camera.intrinsics.InImage(uv.x(), uv.y()));
      } else {
        CHECK_FALSE(gt.Valid(i, t));
      }
      if (!gt.Valid(i, t)) {
        CHECK(gt.Occluded(i, t));
        ++invalid;
        continue;
      }
      const int u = static_cast<int>(std::floor(gt.Uv(i, t).x() + 0.5));
      const int v = static_cast<int>(std::floor(gt.Uv(i, t).y() + 0.5));
      const double depth = frame.depth.at<float>(v, u);
      const bool depth_matches = std::abs(depth - z) <= 0.01 * z;
      const bool mask_matches = frame.mask.at<int32_t>(v, u) == points[i].instance;
      if (gt.Occluded(i, t)) {
        CHECK_FALSE((depth_matches && mask_matches));
        ++occluded_in_frame;
      } else {
        CHECK(depth_matches);
        CHECK(mask_matches);
        ++visible;
      }
    }
  }
  // The scene is busy enough to exercise every case.
  CHECK(visible > 0);
  CHECK(occluded_in_frame > 0);
  CHECK(invalid > 0);
}

TEST_CASE("synth: frames and tracks are bit-identical on 1 and 2 threads") {
  SynthOptions options = ParsePreset("kubric");
  options.seed = 11;
  SetNumThreads(1);
  const Sequence one = GenerateSequence(options);
  const auto pairs_one = GenerateSceneFlowPairs(SmallFlyingThings(11));
  SetNumThreads(2);
  const Sequence two = GenerateSequence(options);
  const auto pairs_two = GenerateSceneFlowPairs(SmallFlyingThings(11));
  SetNumThreads(0);
  CHECK(SameTracks(*one.gt, *two.gt));
  for (int t = 0; t < one.NumFrames(); ++t) {
    const FrameData a = one.Frame(t), b = two.Frame(t);
    CHECK(SameBits(a.rgb, b.rgb));
    CHECK(SameBits(a.depth, b.depth));
    CHECK(SameBits(a.mask, b.mask));
    CHECK(SameBits(a.normals, b.normals));
    CHECK(one.cameras[t].cam_from_world.Matrix() == two.cameras[t].cam_from_world.Matrix());
  }
  REQUIRE(pairs_one.size() == pairs_two.size());
  for (size_t p = 0; p < pairs_one.size(); ++p) {
    CHECK(pairs_one[p].pc1 == pairs_two[p].pc1);
    CHECK(pairs_one[p].pc2 == pairs_two[p].pc2);
    CHECK(pairs_one[p].flow == pairs_two[p].flow);
    CHECK(pairs_one[p].rgb1 == pairs_two[p].rgb1);
  }
}

TEST_CASE("synth: the frame source renders on demand and is safe to call from threads") {
  SynthOptions options = SmallOdyssey(9);
  options.num_frames = 16;
  const Sequence seq = GenerateSequence(options);
  std::vector<FrameData> parallel(seq.NumFrames());
  ParallelFor(
      0, seq.NumFrames(), [&](std::ptrdiff_t t) { parallel[t] = seq.Frame(static_cast<int>(t)); });
  for (int t = 0; t < seq.NumFrames(); ++t) {
    const FrameData sequential = seq.Frame(t);
    CHECK(SameBits(sequential.rgb, parallel[t].rgb));
    CHECK(SameBits(sequential.depth, parallel[t].depth));
  }
}

TEST_CASE("synth: scene flow of a frozen scene is the camera motion") {
  SynthOptions options = SmallFlyingThings(5);
  options.motion_scale = 0;
  options.flow_drop_occluded = false;
  const SynthScene scene(options);
  const auto pairs = GenerateSceneFlowPairs(options);
  REQUIRE(pairs.size() == 2);
  for (size_t t = 0; t < pairs.size(); ++t) {
    const SceneFlowPair& pair = pairs[t];
    CHECK(pair.name == "flyingthings_seed5/000" + std::to_string(t));
    REQUIRE(pair.pc1.rows() == 2000);
    REQUIRE(pair.pc2.rows() == 2000);
    REQUIRE(pair.flow.rows() == 2000);
    REQUIRE(pair.valid.size() == 2000);
    const Rigid3 next_from_cam =
        scene.Cameras()[t + 1].cam_from_world * scene.Cameras()[t].WorldFromCam();
    for (Eigen::Index i = 0; i < pair.pc1.rows(); ++i) {
      const Eigen::Vector3d pc1 = pair.pc1.row(i).transpose().cast<double>();
      const Eigen::Vector3d moved = pc1 + pair.flow.row(i).transpose().cast<double>();
      CHECK((moved - next_from_cam * pc1).norm() < 1e-5 * pc1.z());
    }
  }
}

TEST_CASE("synth: scene flow lands on the next frame's surface where valid") {
  const SynthOptions options = SmallFlyingThings(6);
  const SynthScene scene(options);
  const auto pairs = GenerateSceneFlowPairs(options);
  REQUIRE(pairs.size() == 2);
  for (size_t t = 0; t < pairs.size(); ++t) {
    const SceneFlowPair& pair = pairs[t];
    const Camera& camera = scene.Cameras()[t];
    const Camera& next = scene.Cameras()[t + 1];
    CHECK(pair.intrinsics.fx == camera.intrinsics.fx);
    const FrameData frame = scene.Render(static_cast<int>(t));
    const FrameData frame_next = scene.Render(static_cast<int>(t) + 1);
    const Rigid3 next_from_cam = next.cam_from_world * camera.WorldFromCam();
    int dynamic = 0;
    for (Eigen::Index i = 0; i < pair.pc1.rows(); ++i) {
      REQUIRE(pair.valid[i] == 1);  // flow_drop_occluded keeps visible points only
      const Eigen::Vector3d pc1 = pair.pc1.row(i).transpose().cast<double>();
      // pc1 is a pixel of frame t back-projected with its depth.
      const Eigen::Vector2d uv = camera.intrinsics.Project(pc1);
      CHECK(std::abs(uv.x() - std::round(uv.x())) < 1e-3);
      CHECK(frame.depth.at<float>(static_cast<int>(std::round(uv.y())),
                                  static_cast<int>(std::round(uv.x()))) ==
            Approx(pc1.z()).epsilon(1e-6));
      const Eigen::Vector3d moved = pc1 + pair.flow.row(i).transpose().cast<double>();
      const Eigen::Vector2d uv_next = next.intrinsics.Project(moved);
      REQUIRE(next.intrinsics.InImage(uv_next.x(), uv_next.y()));
      const float depth_next =
          frame_next.depth.at<float>(static_cast<int>(std::floor(uv_next.y() + 0.5)),
                                     static_cast<int>(std::floor(uv_next.x() + 0.5)));
      CHECK(std::abs(depth_next - moved.z()) <= 0.01 * moved.z());
      if ((moved - next_from_cam * pc1).norm() > 0.01) ++dynamic;
    }
    CHECK(dynamic > 0);
    for (Eigen::Index i = 0; i < pair.pc2.rows(); ++i) {
      const Eigen::Vector2d uv =
          next.intrinsics.Project(pair.pc2.row(i).transpose().cast<double>());
      CHECK(next.intrinsics.InImage(uv.x(), uv.y()));
    }
  }
}

TEST_CASE("synth: scene flow with all points keeps every pixel") {
  SynthOptions options = SmallFlyingThings(7);
  options.num_frames = 2;
  options.flow_points = 0;
  options.flow_drop_occluded = false;
  const auto pairs = GenerateSceneFlowPairs(options);
  REQUIRE(pairs.size() == 1);
  CHECK(pairs[0].pc1.rows() == 160 * 90);
  CHECK(pairs[0].pc2.rows() == 160 * 90);
  int invalid = 0;
  for (uint8_t v : pairs[0].valid) invalid += v == 0 ? 1 : 0;
  CHECK(invalid > 0);  // some surface points are hidden or leave the frame
  CHECK(invalid < 160 * 90 / 2);
  options.num_frames = 1;
  CHECK_THROWS_AS(GenerateSceneFlowPairs(options), InvalidArgument);
}

TEST_CASE("synth: a 4,000-frame sequence is cheap to create and renders any frame on demand") {
  SynthOptions options = ParsePreset("odyssey");
  options.num_frames = 4000;
  options.width = 64;
  options.height = 36;
  options.num_tracks = 8;
  const Sequence seq = GenerateSequence(options);
  CHECK(seq.Validate().empty());
  CHECK(seq.NumFrames() == 4000);
  const FrameData last = seq.Frame(3999);
  CHECK(last.rgb.cols == 64);
  // Objects keep moving all video long (they hop, swing and spin).
  const SynthScene scene(options);
  for (int k = 0; k < scene.NumObjects(); ++k) {
    const Eigen::Vector3d a = scene.State(k, 3990).world_from_object.translation;
    const Eigen::Vector3d b = scene.State(k, 3999).world_from_object.translation;
    CHECK((a - b).norm() > 1e-3);
  }
}

TEST_CASE("synth: a sequence and its scene flow survive the HDF5 round trip") {
  const auto dir = test::ScratchDir("synth_hdf5");
  SynthOptions options = SmallFlyingThings(3);
  const Sequence seq = GenerateSequence(options);
  WriteSequenceHdf5(dir / "seq.h5", seq);
  const Sequence back = ReadSequenceHdf5(dir / "seq.h5");
  CHECK(back.name == seq.name);
  REQUIRE(back.NumFrames() == seq.NumFrames());
  CHECK(SameTracks(*back.gt, *seq.gt));
  for (int t = 0; t < seq.NumFrames(); ++t) {
    const FrameData a = seq.Frame(t), b = back.Frame(t);
    CHECK(SameBits(a.rgb, b.rgb));
    CHECK(SameBits(a.depth, b.depth));
    CHECK(SameBits(a.mask, b.mask));
  }
  const auto pairs = GenerateSceneFlowPairs(options);
  WriteSceneFlowPairsHdf5(dir / "flow.h5", pairs);
  const auto pairs_back = ReadSceneFlowPairsHdf5(dir / "flow.h5");
  REQUIRE(pairs_back.size() == pairs.size());
  CHECK(pairs_back[0].pc1 == pairs[0].pc1);
  CHECK(pairs_back[0].flow == pairs[0].flow);
}

}  // namespace
}  // namespace lt3d::synth
