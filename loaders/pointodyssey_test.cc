#include "loaders/pointodyssey.h"

#include <cmath>
#include <fstream>

#include <catch2/catch.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/npz.h"
#include "loaders/registry.h"
#include "synth/synth.h"
#include "synth/write_pointodyssey.h"
#include "tests/round_trip_checks.h"
#include "tests/test_util.h"

namespace lt3d {
namespace fs = std::filesystem;

namespace {

Sequence SmallOdyssey(uint64_t seed) {
  synth::SynthOptions options = synth::ParsePreset("odyssey");
  options.seed = seed;
  options.num_frames = 6;
  options.width = 96;
  options.height = 64;
  options.num_tracks = 48;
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

void Truncate(const fs::path& path, size_t keep) {
  const std::string bytes = ReadFileBytes(path);
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      .write(bytes.data(), std::min(keep, bytes.size()));
}

}  // namespace

TEST_CASE(
    "PointOdyssey writer and loader round-trip a synthetic sequence to the format's precision") {
  const Sequence seq = SmallOdyssey(5);
  const fs::path dir = test::ScratchDir("po_roundtrip") / "test" / "odyssey_seed5";
  synth::WritePointOdyssey(seq, dir);
  REQUIRE(fs::exists(dir / "anno.npz"));
  CHECK(NpzReader(dir / "anno.npz").Read("trajs_3d").dtype == DType::kFloat16);
  CHECK(NpzReader(dir / "info.npz").Read("trajs_3d").ToInt64() == std::vector<int64_t>{6, 48, 3});

  const Sequence loaded = LoadPointOdysseySequence(dir);
  CHECK(loaded.Validate().empty());
  CHECK(loaded.name == "test/odyssey_seed5");
  CHECK(loaded.source_format == "pointodyssey");
  CHECK(loaded.width == 96);
  CHECK(loaded.height == 64);
  REQUIRE(loaded.NumFrames() == 6);
  test::CheckPointOdysseyRoundTrip(seq, loaded, {0, 5, 2});
  CHECK(loaded.query_mode == QueryMode::kFirst);
}

TEST_CASE("PointOdyssey v1.0 annotations.npz: valid = vis < 2, visible = vis == 1") {
  const Sequence seq = SmallOdyssey(2);
  const fs::path dir = test::ScratchDir("po_v10") / "seq";
  synth::PointOdysseyWriteOptions options;
  options.version_1_0 = true;
  options.float16 = false;
  synth::WritePointOdyssey(seq, dir, options);
  REQUIRE(fs::exists(dir / "annotations.npz"));
  REQUIRE(!fs::exists(dir / "anno.npz"));
  const Sequence loaded = LoadPointOdysseySequence(dir);
  CHECK(loaded.name == "seq");
  const TrackSet& a = *seq.gt;
  const TrackSet& b = *loaded.gt;
  int invalid = 0, occluded = 0;
  for (int i = 0; i < a.num_tracks; ++i) {
    for (int t = 0; t < a.num_frames; ++t) {
      CHECK(b.Valid(i, t) == a.Valid(i, t));
      CHECK(b.Occluded(i, t) == (a.Occluded(i, t) || !a.Valid(i, t)));
      CHECK(b.Xyz(i, t) == a.Xyz(i, t));  // float32 is exact
      invalid += !a.Valid(i, t);
      occluded += a.Valid(i, t) && a.Occluded(i, t);
    }
  }
  // The synthetic scene has both kinds, so both branches of the decoding were exercised.
  CHECK(invalid + occluded > 0);
}

TEST_CASE("PointOdyssey: inf/nan points are invalid, dtypes bool/uint8/float64 are accepted") {
  const Sequence seq = SmallOdyssey(3);
  const fs::path dir = test::ScratchDir("po_inf") / "seq";
  synth::WritePointOdyssey(seq, dir);
  const int S = 6, N = 48;
  std::vector<double> trajs_2d(S * N * 2, 10.0), trajs_3d(S * N * 3, 1.0);
  trajs_2d[2 * (1 * N + 4)] = INFINITY;  // frame 1, track 4
  trajs_3d[3 * (2 * N + 7) + 2] = NAN;   // frame 2, track 7
  std::vector<uint8_t> ones(S * N, 1);
  std::vector<double> K(S * 9, 0.0), E(S * 16, 0.0);
  for (int t = 0; t < S; ++t) {
    K[9 * t] = K[9 * t + 4] = 50;
    K[9 * t + 2] = 48;
    K[9 * t + 5] = 32;
    K[9 * t + 8] = 1;
    for (int k = 0; k < 4; ++k) E[16 * t + 5 * k] = 1;
  }
  WriteNpz(dir / "anno.npz",
           {{"trajs_2d", NpyArray::FromDouble({6, 48, 2}, trajs_2d.data())},
            {"trajs_3d", NpyArray::FromDouble({6, 48, 3}, trajs_3d.data())},
            {"visibs", NpyArray::FromUInt8({6, 48}, ones.data())},
            {"valids", NpyArray::FromBool({6, 48}, ones.data())},
            {"intrinsics", NpyArray::FromDouble({6, 3, 3}, K.data())},
            {"extrinsics", NpyArray::FromDouble({6, 4, 4}, E.data())}},
           false);
  const Sequence loaded = LoadPointOdysseySequence(dir);
  const TrackSet& gt = *loaded.gt;
  CHECK_FALSE(gt.Valid(4, 1));
  CHECK(gt.Occluded(4, 1));
  CHECK_FALSE(gt.Valid(7, 2));
  CHECK(gt.Valid(4, 0));
  CHECK(gt.Valid(7, 1));
  CHECK(std::isfinite(gt.Xyz(7, 2).x()));
  CHECK(loaded.cameras[0].intrinsics.fx == 50);
}

TEST_CASE("PointOdyssey: frames are decoded lazily, one per Load") {
  const fs::path dir = test::ScratchDir("po_lazy") / "seq";
  synth::WritePointOdyssey(SmallOdyssey(4), dir);
  const Sequence loaded = LoadPointOdysseySequence(dir);
  // A frame file removed after opening only fails when that frame is asked for.
  fs::remove(dir / "rgbs" / "rgb_00003.jpg");
  CHECK(loaded.Frame(2).rgb.cols == 96);
  const std::string message = ErrorOf([&] { loaded.Frame(3); });
  CHECK(message.find("rgb_00003.jpg") != std::string::npos);
}

TEST_CASE("PointOdyssey: missing keys, bad shapes and truncated files give clear errors") {
  const fs::path root = test::ScratchDir("po_errors");
  const fs::path dir = root / "test" / "seq";
  synth::WritePointOdyssey(SmallOdyssey(1), dir);
  const fs::path anno = dir / "anno.npz";
  const std::string good = ReadFileBytes(anno);

  {
    NpzReader reader(anno);
    std::vector<std::pair<std::string, NpyArray>> arrays;
    for (const auto& key : reader.Keys()) {
      if (key != "trajs_3d") arrays.emplace_back(key, reader.Read(key));
    }
    WriteNpz(root / "anno_missing.npz", arrays, true);
  }
  fs::copy_file(root / "anno_missing.npz", anno, fs::copy_options::overwrite_existing);
  CHECK(ErrorOf([&] { LoadPointOdysseySequence(dir); }) ==
        "PointOdyssey sequence test/seq: anno.npz lacks key 'trajs_3d' (expected (6,48,3) like "
        "trajs_2d)");

  {
    std::vector<float> wrong(6 * 48 * 2, 0.f);
    NpzReader reader(root / "anno_missing.npz");
    std::vector<std::pair<std::string, NpyArray>> arrays;
    for (const auto& key : reader.Keys()) arrays.emplace_back(key, reader.Read(key));
    arrays.emplace_back("trajs_3d", NpyArray::FromFloat({6, 48, 2}, wrong.data()));
    WriteNpz(anno, arrays, true);
  }
  const std::string shape_error = ErrorOf([&] { LoadPointOdysseySequence(dir); });
  CHECK(shape_error.find("'trajs_3d' has shape (6, 48, 2)") != std::string::npos);

  WriteFileAtomic(anno, good);
  Truncate(anno, good.size() / 2);
  const std::string truncated = ErrorOf([&] { LoadPointOdysseySequence(dir); });
  CHECK(truncated.find("anno.npz") != std::string::npos);

  WriteFileAtomic(anno, good);
  Truncate(dir / "rgbs" / "rgb_00001.jpg", 40);
  const Sequence loaded = LoadPointOdysseySequence(dir);
  CHECK(ErrorOf([&] { loaded.Frame(1); }).find("rgb_00001.jpg") != std::string::npos);
  Truncate(dir / "depths" / "depth_00002.png", 30);
  CHECK(ErrorOf([&] { loaded.Frame(2); }).find("depth_00002.png") != std::string::npos);

  fs::remove(dir / "rgbs" / "rgb_00005.jpg");
  CHECK(ErrorOf([&] { LoadPointOdysseySequence(dir); }).find("rgb_00005.jpg") != std::string::npos);
}

TEST_CASE("PointOdyssey: ListSequences covers a sequence, a split and the root") {
  const fs::path root = test::ScratchDir("po_list");
  synth::WritePointOdyssey(SmallOdyssey(1), root / "test" / "a");
  synth::WritePointOdyssey(SmallOdyssey(2), root / "test" / "b");
  synth::WritePointOdyssey(SmallOdyssey(3), root / "train" / "c");

  const DataSpec root_spec = ParseDataSpec(root.string());
  CHECK(root_spec.format == "pointodyssey");
  CHECK(ListSequences(root_spec) == std::vector<std::string>{"test/a", "test/b", "train/c"});
  CHECK(ListSequences(ParseDataSpec("pointodyssey:" + (root / "test").string())) ==
        std::vector<std::string>{"test/a", "test/b"});
  const DataSpec one = ParseDataSpec((root / "train" / "c").string());
  CHECK(ListSequences(one) == std::vector<std::string>{"train/c"});
  CHECK(PointOdysseySequenceName(root / "train" / "c" / "") == "train/c");
  CHECK(PointOdysseySequenceName(root / "train" / "c" / "..") == "train");
  CHECK(OpenSequence(one).name == "train/c");
  CHECK(OpenSequence(root_spec, "test/b").name == "test/b");
  CHECK(OpenSequence(root_spec, "c").name == "train/c");
  CHECK_THROWS_AS(OpenSequence(root_spec), InvalidArgument);
  CHECK_THROWS_AS(OpenSequence(root_spec, "nope"), InvalidArgument);
  CHECK_THROWS_AS(OpenSceneFlowPairs(root_spec), InvalidArgument);
}

}  // namespace lt3d

namespace lt3d {

TEST_CASE("PointOdyssey writer leaves nothing behind when a frame fails or the input is bad") {
  const fs::path root = test::ScratchDir("po_writer_fail");
  Sequence seq = SmallOdyssey(6);
  const std::shared_ptr<const FrameSource> frames = seq.frames;
  seq.frames = std::make_shared<LambdaFrames>(seq.NumFrames(), [frames](int t) {
    if (t == 3) throw IoError("frame 3 is unreadable");
    return frames->Load(t);
  });
  CHECK_THROWS_AS(synth::WritePointOdyssey(seq, root / "test" / "seq"), IoError);
  CHECK(fs::is_empty(root / "test"));

  Sequence no_gt = SmallOdyssey(6);
  no_gt.gt.reset();
  CHECK_THROWS_AS(synth::WritePointOdyssey(no_gt, root / "test" / "seq"), InvalidArgument);
  CHECK(fs::is_empty(root / "test"));

  // A second write replaces the first one whole.
  synth::WritePointOdyssey(SmallOdyssey(6), root / "test" / "seq");
  synth::WritePointOdyssey(SmallOdyssey(7), root / "test" / "seq");
  CHECK(LoadPointOdysseySequence(root / "test" / "seq").gt->xyz.size() == 48 * 6 * 3);
  CHECK(std::distance(fs::directory_iterator(root / "test"), fs::directory_iterator()) == 1);
}

}  // namespace lt3d

namespace lt3d {

TEST_CASE("PointOdyssey writer converts the real LSFOdyssey sequence losslessly up to the format") {
  const Sequence real = OpenSequence(ParseDataSpec(
      "lsfodyssey:" + (test::SharedDir() / "data/real/lsfodyssey_egobody_000005").string()));
  const fs::path dir = test::ScratchDir("po_from_lsf") / "test" / "egobody_000005";
  synth::WritePointOdyssey(real, dir);
  const Sequence loaded = LoadPointOdysseySequence(dir);
  REQUIRE(loaded.NumFrames() == 40);
  CHECK(loaded.width == 960);
  const TrackSet& a = *real.gt;
  const TrackSet& b = *loaded.gt;
  REQUIRE(b.num_tracks == 256);
  for (int i = 0; i < a.num_tracks; ++i) {
    for (int t = 0; t < a.num_frames; ++t) {
      CHECK(b.Valid(i, t) == a.Valid(i, t));
      if (!a.Valid(i, t)) continue;
      for (int k = 0; k < 3; ++k) CHECK(test::WithinHalf(a.Xyz(i, t)[k], b.Xyz(i, t)[k]));
    }
  }
  const FrameData original = real.Frame(20);
  const FrameData frame = loaded.Frame(20);
  cv::Mat valid = original.depth > 0;
  cv::Mat err;
  cv::absdiff(original.depth, frame.depth, err);
  double max_err = 0;
  cv::minMaxLoc(err, nullptr, &max_err, nullptr, nullptr, valid);
  CHECK(max_err < 0.016);
}

}  // namespace lt3d
