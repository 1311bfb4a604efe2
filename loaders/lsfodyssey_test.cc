#include "loaders/lsfodyssey.h"

#include <algorithm>
#include <cmath>
#include <fstream>

#include <catch2/catch.hpp>
#include <opencv2/videoio.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "loaders/registry.h"
#include "synth/synth.h"
#include "synth/write_lsfodyssey.h"
#include "tests/round_trip_checks.h"
#include "tests/test_util.h"

namespace lt3d {
namespace fs = std::filesystem;

namespace {

fs::path RealSequence() { return test::SharedDir() / "data/real/lsfodyssey_egobody_000005"; }

std::string ErrorOf(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

double Median(std::vector<double> values) {
  REQUIRE(!values.empty());
  std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
  return values[values.size() / 2];
}

}  // namespace

TEST_CASE("LSFOdyssey: the real egobody sequence loads with the expected shapes") {
  const Sequence seq = LoadLsfOdysseySequence(RealSequence());
  CHECK(seq.Validate().empty());
  CHECK(seq.name == "lsfodyssey_egobody_000005");
  CHECK(seq.source_format == "lsfodyssey");
  CHECK(seq.width == 960);
  CHECK(seq.height == 540);
  REQUIRE(seq.NumFrames() == 40);
  REQUIRE(seq.gt.has_value());
  CHECK(seq.gt->num_tracks == 256);
  CHECK(seq.gt->num_frames == 40);
  const FrameData first = seq.Frame(0);
  CHECK(first.rgb.type() == CV_8UC3);
  CHECK(first.rgb.size() == cv::Size(960, 540));
  CHECK(first.depth.type() == CV_32FC1);
  CHECK(first.depth.size() == cv::Size(960, 540));
  // Sequential, backward and repeated reads of the cached capture agree.
  const cv::Mat frame7 = seq.Frame(7).rgb.clone();
  CHECK(cv::norm(seq.Frame(3).rgb, first.rgb, cv::NORM_INF) > 0);
  CHECK(cv::norm(seq.Frame(7).rgb, frame7, cv::NORM_INF) == 0);
  CHECK(seq.Frame(39).rgb.cols == 960);
}

TEST_CASE("LSFOdyssey: GT track depth agrees with deps.npz at the tracks' pixels") {
  const Sequence seq = LoadLsfOdysseySequence(RealSequence());
  const TrackSet& gt = *seq.gt;
  std::vector<cv::Mat> depth(seq.NumFrames());
  for (int t = 0; t < seq.NumFrames(); ++t) depth[t] = seq.Frame(t).depth.clone();
  // |z in the camera of frame t - depth map of frame t + offset at the track's pixel of frame t|
  // over the visible valid in-image points (frames where t + offset exists).
  auto median_dz = [&](int offset) {
    std::vector<double> dz;
    for (int t = std::max(0, -offset); t < seq.NumFrames() && t + offset < seq.NumFrames(); ++t) {
      const Camera& camera = seq.cameras[t];
      for (int i = 0; i < gt.num_tracks; ++i) {
        if (!gt.Valid(i, t) || gt.Occluded(i, t)) continue;
        const int x = static_cast<int>(std::lround(gt.Uv(i, t).x()));
        const int y = static_cast<int>(std::lround(gt.Uv(i, t).y()));
        if (x < 0 || y < 0 || x >= seq.width || y >= seq.height) continue;
        const float d = depth[t + offset].at<float>(y, x);
        if (!(std::isfinite(d) && d > 0)) continue;
        // The loader lifted (x, y, z) to world; z in the camera comes back exactly.
        const double z = (camera.cam_from_world * gt.Xyz(i, t).cast<double>()).z();
        dz.push_back(std::abs(z - d));
      }
    }
    REQUIRE(dz.size() > 1000);
    return Median(dz);
  };
  // Measured on this sequence: median |dz| = 0.020 m over 9,126 visible valid in-image points
  // (signed median +0.016 m: the track points lie slightly behind the depth surface); the depth
  // map of frame t+1 gives 0.0325 m and of t-1 0.0370 m. A loader reading a neighbouring frame's
  // depth, or the tracks one frame off, turns the aligned value into one of those, so the
  // aligned median must beat both by 0.006 m (about half the smaller gap).
  const double aligned = median_dz(0);
  const double next = median_dz(1);
  const double previous = median_dz(-1);
  INFO("median |dz|: frame t " << aligned << ", t+1 " << next << ", t-1 " << previous);
  CHECK(aligned < next - 0.006);
  CHECK(aligned < previous - 0.006);
  CHECK(aligned < 0.026);  // midway between the measured 0.020 and the off-by-one 0.032
}

TEST_CASE("LSFOdyssey writer and loader round-trip a synthetic sequence") {
  synth::SynthOptions options = synth::ParsePreset("odyssey");
  options.seed = 9;
  options.num_frames = 8;
  options.width = 96;
  options.height = 64;
  options.num_tracks = 40;
  const Sequence seq = synth::GenerateSequence(options);
  const fs::path dir = test::ScratchDir("lsf_roundtrip") / "odyssey_seed9";
  synth::WriteLsfOdyssey(seq, dir);
  for (const char* file : {"track.npz", "deps.npz", "intris.npz", "rgb.mp4"}) {
    CHECK(fs::exists(dir / file));
  }
  {
    cv::VideoCapture capture((dir / "rgb.mp4").string(), cv::CAP_FFMPEG);
    const int fourcc = static_cast<int>(capture.get(cv::CAP_PROP_FOURCC));
    const std::string code = {static_cast<char>(fourcc & 255),
                              static_cast<char>((fourcc >> 8) & 255),
                              static_cast<char>((fourcc >> 16) & 255),
                              static_cast<char>((fourcc >> 24) & 255)};
    CHECK(code == "mp4v");  // the first codec of the default list works with Debian's OpenCV
  }
  const Sequence loaded = LoadLsfOdysseySequence(dir);
  CHECK(loaded.Validate().empty());
  REQUIRE(loaded.NumFrames() == 8);
  CHECK(loaded.width == 96);
  test::CheckLsfOdysseyRoundTrip(seq, loaded, {0, 6, 2});
  CHECK(ListSequences(ParseDataSpec(dir.parent_path().string())) ==
        std::vector<std::string>{"odyssey_seed9"});
}

TEST_CASE("LSFOdyssey: missing and corrupted files give errors naming the file") {
  const fs::path dir = test::ScratchDir("lsf_errors") / "seq";
  fs::create_directories(dir);
  for (const char* file : {"track.npz", "deps.npz", "intris.npz", "rgb.mp4"}) {
    fs::copy_file(RealSequence() / file, dir / file);
  }
  fs::permissions(dir, fs::perms::owner_all, fs::perm_options::add);
  for (const char* file : {"track.npz", "deps.npz", "intris.npz", "rgb.mp4"}) {
    fs::permissions(
        dir / file, fs::perms::owner_read | fs::perms::owner_write, fs::perm_options::add);
  }
  CHECK(LoadLsfOdysseySequence(dir).NumFrames() == 40);

  const std::string track = ReadFileBytes(dir / "track.npz");
  WriteFileAtomic(dir / "track.npz", track.substr(0, track.size() / 3));
  CHECK(ErrorOf([&] { LoadLsfOdysseySequence(dir); }).find("track.npz") != std::string::npos);
  WriteFileAtomic(dir / "track.npz", track);

  const std::string video = ReadFileBytes(dir / "rgb.mp4");
  WriteFileAtomic(dir / "rgb.mp4", video.substr(0, 2000));
  const std::string video_error = ErrorOf([&] { LoadLsfOdysseySequence(dir).Frame(0); });
  CHECK(video_error.find("rgb.mp4") != std::string::npos);
  WriteFileAtomic(dir / "rgb.mp4", video);

  const std::string deps = ReadFileBytes(dir / "deps.npz");
  WriteFileAtomic(dir / "deps.npz", deps.substr(0, deps.size() / 2));
  const std::string deps_error = ErrorOf([&] { LoadLsfOdysseySequence(dir).Frame(0); });
  CHECK(deps_error.find("deps.npz") != std::string::npos);
  WriteFileAtomic(dir / "deps.npz", deps);

  fs::remove(dir / "intris.npz");
  CHECK(ErrorOf([&] { LoadLsfOdysseySequence(dir); }).find("intris.npz is missing") !=
        std::string::npos);
}

}  // namespace lt3d

namespace lt3d {

TEST_CASE("LSFOdyssey writer leaves nothing behind when a frame fails") {
  const fs::path root = test::ScratchDir("lsf_writer_fail");
  synth::SynthOptions options = synth::ParsePreset("odyssey");
  options.num_frames = 5;
  options.width = 64;
  options.height = 48;
  options.num_tracks = 8;
  Sequence seq = synth::GenerateSequence(options);
  const std::shared_ptr<const FrameSource> frames = seq.frames;
  seq.frames = std::make_shared<LambdaFrames>(seq.NumFrames(), [frames](int t) {
    if (t == 3) throw IoError("frame 3 is unreadable");
    return frames->Load(t);
  });
  CHECK_THROWS_AS(synth::WriteLsfOdyssey(seq, root / "seq"), IoError);
  CHECK(fs::is_empty(root));
  synth::LsfOdysseyWriteOptions bad;
  bad.fourccs = {"mp4"};
  CHECK_THROWS_AS(synth::WriteLsfOdyssey(synth::GenerateSequence(options), root / "seq", bad),
                  InvalidArgument);
  CHECK(fs::is_empty(root));
}

}  // namespace lt3d
