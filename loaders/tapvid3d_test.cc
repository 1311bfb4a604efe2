#include "loaders/tapvid3d.h"

#include <algorithm>
#include <cmath>

#include <catch2/catch.hpp>
#include <opencv2/imgcodecs.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/npz.h"
#include "loaders/registry.h"
#include "synth/synth.h"
#include "synth/write_tapvid3d.h"
#include "tests/handmade_scene.h"
#include "tests/round_trip_checks.h"
#include "tests/test_util.h"

namespace lt3d {
namespace fs = std::filesystem;

namespace {

Sequence SmallKubric(uint64_t seed) {
  synth::SynthOptions options = synth::ParsePreset("kubric");
  options.seed = seed;
  options.num_frames = 6;
  options.width = 80;
  options.height = 64;
  options.num_tracks = 32;
  return synth::GenerateSequence(options);
}

std::string ErrorOf(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

// The arrays of a TAPVid-3D file, to be altered one at a time.
std::vector<std::pair<std::string, NpyArray>> ReadAll(const fs::path& path) {
  NpzReader reader(path);
  std::vector<std::pair<std::string, NpyArray>> arrays;
  for (const auto& key : reader.Keys()) arrays.emplace_back(key, reader.Read(key));
  return arrays;
}

}  // namespace

TEST_CASE("TAPVid-3D source from the file name") {
  CHECK(TapVid3dSourceFromFileName("tapvid3d_10017090168044687777_6380_000_6400_000_1_1.npz") ==
        TapVid3dSource::kDriveTrack);
  CHECK(TapVid3dSourceFromFileName("/x/Apartment_release_multiskeleton_party_seq121_71292.npz") ==
        TapVid3dSource::kAdt);
  CHECK(TapVid3dSourceFromFileName("LiteSeq_1_view_3.npz") == TapVid3dSource::kAdt);
  CHECK(TapVid3dSourceFromFileName("basketball_3.npz") == TapVid3dSource::kPStudio);
  CHECK(TapVid3dSequenceName("/d/basketball_3.npz") == "pstudio/basketball_3");
  CHECK(TapVid3dSourceName(TapVid3dSource::kDriveTrack) == "drivetrack");
}

TEST_CASE("TAPVid-3D writer and loader round-trip a synthetic sequence") {
  const Sequence seq = SmallKubric(4);
  const fs::path path = test::ScratchDir("tv3d_roundtrip") / "tapvid3d_kubric_seed4.npz";
  synth::WriteTapVid3d(seq, path);
  {
    NpzReader npz(path);
    CHECK(npz.Read("images_jpeg_bytes").dtype == DType::kBytes);
    CHECK(npz.Read("tracks_XYZ").dtype == DType::kFloat64);
    CHECK(npz.Read("visibility").dtype == DType::kBool);
  }
  const Sequence loaded = LoadTapVid3dSequence(path);
  CHECK(loaded.Validate().empty());
  CHECK(loaded.name == "drivetrack/tapvid3d_kubric_seed4");
  CHECK(loaded.source_format == "tapvid3d");
  CHECK(loaded.query_mode == QueryMode::kStrided);
  REQUIRE(loaded.NumFrames() == 6);
  CHECK(loaded.width == 80);
  test::CheckTapVid3dRoundTrip(seq, loaded, {3});
}

// A video written by hand from formats.md section 6 (not with synth/write_tapvid3d):
// tracks_XYZ in each frame's camera frame, extrinsics_w2c = cam_from_world with rotation and
// translation, one fx_fy_cx_cy, JPEG bytes zero-padded to a fixed width (|S<longest>).
namespace {
void WriteHandmadeTapVid3d(const fs::path& path, bool with_extrinsics) {
  using test::HandmadeScene;
  constexpr int T = HandmadeScene::kFrames, N = HandmadeScene::kTracks;
  std::vector<std::string> jpegs;
  for (int t = 0; t < T; ++t) {
    std::vector<uchar> bytes;
    cv::Mat bgr(HandmadeScene::kHeight, HandmadeScene::kWidth, CV_8UC3, cv::Scalar(20, 60 + 40 * t, 200));
    REQUIRE(cv::imencode(".jpg", bgr, bytes));
    jpegs.emplace_back(bytes.begin(), bytes.end());
  }
  std::vector<double> xyz, w2c;
  std::vector<uint8_t> visibility;
  for (int t = 0; t < T; ++t) {
    for (int i = 0; i < N; ++i) {
      // Track 2 is behind the camera at frame 1 (invalid); track 0 is occluded at frame 2.
      Eigen::Vector3d x = HandmadeScene::PointInCam(i, t);
      if (i == 2 && t == 1) x.z() = -x.z();
      xyz.insert(xyz.end(), {x.x(), x.y(), x.z()});
      visibility.push_back(!(i == 0 && t == 2) && !(i == 2 && t == 1));
    }
    const Eigen::Matrix4d e = HandmadeScene::CamFromWorld(t).Matrix();
    for (int r = 0; r < 4; ++r) for (int c = 0; c < 4; ++c) w2c.push_back(e(r, c));
  }
  // Queries (x, y, t): track i at frame i % 3, its pixel there.
  std::vector<double> queries;
  for (int i = 0; i < N; ++i) {
    const Eigen::Vector2d uv = HandmadeScene::Pixel(i, i % T);
    queries.insert(queries.end(), {uv.x(), uv.y(), double(i % T)});
  }
  // HandmadeScene's intrinsics at frame 0 for every frame (the format has one camera).
  const Intrinsics k = HandmadeScene::K(0);
  const std::vector<double> fx_fy_cx_cy = {k.fx, k.fy, k.cx, k.cy};
  std::vector<std::pair<std::string, NpyArray>> arrays = {
      {"images_jpeg_bytes", NpyArray::FromBytes(jpegs)},
      {"queries_xyt", NpyArray::FromDouble({N, 3}, queries.data())},
      {"tracks_XYZ", NpyArray::FromDouble({T, N, 3}, xyz.data())},
      {"visibility", NpyArray::FromBool({T, N}, visibility.data())},
      {"fx_fy_cx_cy", NpyArray::FromDouble({4}, fx_fy_cx_cy.data())}};
  if (with_extrinsics) arrays.emplace_back("extrinsics_w2c", NpyArray::FromDouble({T, 4, 4}, w2c.data()));
  WriteNpz(path, arrays, false);
}
}  // namespace

TEST_CASE("TAPVid-3D: a hand-built drivetrack video with rotating, moving cameras loads as the spec says") {
  using test::HandmadeScene;
  const fs::path path = test::ScratchDir("tv3d_handmade") / "tapvid3d_handmade_1.npz";
  WriteHandmadeTapVid3d(path, true);
  const Sequence seq = LoadTapVid3dSequence(path);
  CHECK(seq.Validate().empty());
  CHECK(seq.name == "drivetrack/tapvid3d_handmade_1");
  CHECK(seq.width == HandmadeScene::kWidth);
  CHECK(seq.height == HandmadeScene::kHeight);
  REQUIRE(seq.NumFrames() == HandmadeScene::kFrames);
  const TrackSet& gt = *seq.gt;
  REQUIRE(gt.num_tracks == HandmadeScene::kTracks);
  const Intrinsics k = HandmadeScene::K(0);
  for (int t = 0; t < HandmadeScene::kFrames; ++t) {
    INFO("frame " << t);
    const Camera& camera = seq.cameras[t];
    CHECK(camera.intrinsics.fx == k.fx);
    CHECK(camera.intrinsics.cy == k.cy);
    CHECK(camera.cam_from_world.Matrix().isApprox(HandmadeScene::CamFromWorld(t).Matrix(), 1e-12));
    for (int i = 0; i < HandmadeScene::kTracks; ++i) {
      INFO("track " << i);
      CHECK(gt.Valid(i, t) == !(i == 2 && t == 1));
      CHECK(gt.Occluded(i, t) == ((i == 0 && t == 2) || (i == 2 && t == 1)));
      if (!gt.Valid(i, t)) continue;
      // World = inverse(extrinsics_w2c) * tracks_XYZ: the scene's world point, which moves a few
      // cm a frame while the camera frame's copy of it moves by the camera's motion (tens of cm).
      CHECK((gt.Xyz(i, t).cast<double>() - HandmadeScene::PointInWorld(i, t)).norm() < 1e-5);
      CHECK((HandmadeScene::PointInCam(i, t) - HandmadeScene::PointInWorld(i, t)).norm() > 0.3);
      // uv: tracks_XYZ projected with fx_fy_cx_cy.
      const Eigen::Vector3d x_in_cam = HandmadeScene::PointInCam(i, t);
      const Eigen::Vector2d uv(k.fx * x_in_cam.x() / x_in_cam.z() + k.cx, k.fy * x_in_cam.y() / x_in_cam.z() + k.cy);
      CHECK((gt.Uv(i, t).cast<double>() - uv).norm() < 1e-4);
    }
    const cv::Vec3b rgb = seq.Frame(t).rgb.at<cv::Vec3b>(10, 10);  // RGB order
    CHECK(std::abs(rgb[0] - 200) <= 6);
    CHECK(std::abs(rgb[1] - (60 + 40 * t)) <= 6);
    CHECK(std::abs(rgb[2] - 20) <= 6);
    CHECK(seq.Frame(t).depth.empty());
  }
  for (int i = 0; i < HandmadeScene::kTracks; ++i) {
    INFO("track " << i);
    const int q = i % HandmadeScene::kFrames;
    CHECK(gt.query_frame[i] == q);
    CHECK((Eigen::Map<const Eigen::Vector2f>(&gt.query_uv[2 * i]).cast<double>() - HandmadeScene::Pixel(i, q)).norm() <
          1e-4);
    CHECK((Eigen::Map<const Eigen::Vector3f>(&gt.query_xyz[3 * i]).cast<double>() - HandmadeScene::PointInWorld(i, q))
              .norm() < 1e-5);
  }

  // Without extrinsics_w2c (ADT, Panoptic Studio) the world is each frame's camera frame.
  const fs::path pstudio = path.parent_path() / "handmade_7.npz";
  WriteHandmadeTapVid3d(pstudio, false);
  const Sequence camera_world = LoadTapVid3dSequence(pstudio);
  CHECK(camera_world.name == "pstudio/handmade_7");
  CHECK(camera_world.cameras[1].cam_from_world.Matrix().isIdentity(1e-12));
  CHECK((camera_world.gt->Xyz(3, 1).cast<double>() - HandmadeScene::PointInCam(3, 1)).norm() < 1e-5);
}

TEST_CASE("TAPVid-3D without extrinsics_w2c: the world is each frame's camera") {
  const Sequence seq = SmallKubric(5);
  const fs::path path = test::ScratchDir("tv3d_noext") / "basketball_3.npz";
  synth::TapVid3dWriteOptions options;
  options.write_extrinsics = false;
  synth::WriteTapVid3d(seq, path, options);
  const Sequence loaded = LoadTapVid3dSequence(path);
  CHECK(loaded.name == "pstudio/basketball_3");
  const TrackSet& a = *seq.gt;
  const TrackSet& b = *loaded.gt;
  for (int t = 0; t < 6; ++t) {
    CHECK(loaded.cameras[t].cam_from_world.Matrix().isIdentity(1e-12));
    for (int i = 0; i < a.num_tracks; ++i) {
      if (!b.Valid(i, t)) continue;
      const Eigen::Vector3d x_in_cam = seq.cameras[t].cam_from_world * a.Xyz(i, t).cast<double>();
      CHECK((b.Xyz(i, t).cast<double>() - x_in_cam).norm() < 1e-4);
    }
  }
}

TEST_CASE("TAPVid-3D: registry lists a folder of videos; bad files give clear errors") {
  const fs::path dir = test::ScratchDir("tv3d_errors");
  synth::WriteTapVid3d(SmallKubric(1), dir / "adt" / "LiteSeq_1.npz");
  synth::WriteTapVid3d(SmallKubric(2), dir / "pstudio" / "boxes_7.npz");
  const DataSpec spec = ParseDataSpec(dir.string());
  CHECK(spec.format == "tapvid3d");
  CHECK(ListSequences(spec) == std::vector<std::string>{"adt/LiteSeq_1", "pstudio/boxes_7"});
  CHECK(OpenSequence(spec, "pstudio/boxes_7").gt->num_tracks == 32);

  const fs::path path = dir / "adt" / "LiteSeq_1.npz";
  auto arrays = ReadAll(path);
  const auto original = arrays;

  arrays.erase(std::find_if(
      arrays.begin(), arrays.end(), [](const auto& kv) { return kv.first == "visibility"; }));
  WriteNpz(path, arrays, false);
  CHECK(ErrorOf([&] { LoadTapVid3dSequence(path); }) ==
        "TAPVid-3D video " + path.string() + " lacks key 'visibility' (expected (6,32) bool)");

  arrays = original;
  for (auto& [key, array] : arrays) {
    if (key != "images_jpeg_bytes") continue;
    std::vector<std::string> jpegs;
    for (size_t t = 0; t < array.NumElements(); ++t) jpegs.push_back(array.BytesAt(t));
    jpegs[2] = jpegs[2].substr(0, 20);
    array = NpyArray::FromBytes(jpegs);
  }
  WriteNpz(path, arrays, false);
  const Sequence loaded = LoadTapVid3dSequence(path);
  CHECK(loaded.Frame(1).rgb.cols == 80);
  CHECK(ErrorOf([&] { loaded.Frame(2); }).find("images_jpeg_bytes[2]") != std::string::npos);

  arrays = original;
  for (auto& [key, array] : arrays) {
    if (key != "queries_xyt") continue;
    std::vector<double> q = array.ToDouble();
    q[2] = 99;
    array = NpyArray::FromDouble({32, 3}, q.data());
  }
  WriteNpz(path, arrays, false);
  CHECK(ErrorOf([&] { LoadTapVid3dSequence(path); }).find("queries_xyt' row 0") !=
        std::string::npos);

  const std::string bytes = ReadFileBytes(dir / "pstudio" / "boxes_7.npz");
  WriteFileAtomic(path, bytes.substr(0, bytes.size() / 2));
  CHECK(ErrorOf([&] { LoadTapVid3dSequence(path); }).find(path.string()) != std::string::npos);
}

}  // namespace lt3d

namespace lt3d {

TEST_CASE("TAPVid-3D writer refuses changing intrinsics and leaves no file on failure") {
  const fs::path dir = test::ScratchDir("tv3d_writer_fail");
  Sequence seq = SmallKubric(8);
  seq.cameras[2].intrinsics.fx *= 1.1;
  CHECK_THROWS_AS(synth::WriteTapVid3d(seq, dir / "a.npz"), InvalidArgument);
  Sequence failing = SmallKubric(8);
  const std::shared_ptr<const FrameSource> frames = failing.frames;
  failing.frames = std::make_shared<LambdaFrames>(failing.NumFrames(), [frames](int t) {
    if (t == 4) throw IoError("frame 4 is unreadable");
    return frames->Load(t);
  });
  CHECK_THROWS_AS(synth::WriteTapVid3d(failing, dir / "a.npz"), IoError);
  CHECK(fs::is_empty(dir));
}

}  // namespace lt3d
