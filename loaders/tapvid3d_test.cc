#include "loaders/tapvid3d.h"

#include <algorithm>
#include <cmath>

#include <catch2/catch.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/npz.h"
#include "loaders/registry.h"
#include "synth/synth.h"
#include "synth/write_tapvid3d.h"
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
