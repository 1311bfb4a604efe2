#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <catch2/catch.hpp>
#include <opencv2/imgproc.hpp>

#include "baselines/dense_flow.h"
#include "baselines/external2d.h"
#include "baselines/klt.h"
#include "baselines/oracle2d.h"
#include "baselines/test_scene.h"
#include "core/error.h"
#include "core/hdf5_io.h"
#include "core/npz.h"
#include "core/parallel.h"
#include "tests/test_util.h"

namespace lt3d {
namespace {

using test::kHeight;
using test::kWidth;
using test::MakeSequence;
using test::RandomQueries;
using test::SmoothTexture;
using test::TranslatingFrames;

// Largest position error against the known translation, and how many points are occluded.
std::pair<float, int> TranslationError(const TrackSet& tracks, float dx, float dy) {
  float worst = 0;
  int occluded = 0;
  for (int i = 0; i < tracks.num_tracks; ++i) {
    const int tq = tracks.query_frame[i];
    for (int t = 0; t < tracks.num_frames; ++t) {
      const float u = tracks.query_uv[2 * i] + (t - tq) * dx;
      const float v = tracks.query_uv[2 * i + 1] + (t - tq) * dy;
      worst = std::max(worst, std::hypot(tracks.Uv(i, t).x() - u, tracks.Uv(i, t).y() - v));
      occluded += tracks.Occluded(i, t) ? 1 : 0;
    }
  }
  return {worst, occluded};
}

TEST_CASE("KLT follows a translating texture within 0.5 px, forward and backward") {
  const int num_frames = 8;
  for (const auto& [dx, dy] : std::vector<std::pair<float, float>>{{1.3f, -0.7f}, {-2.0f, 3.0f}}) {
    const Sequence seq = MakeSequence(TranslatingFrames(num_frames, dx, dy));
    const TrackSet queries = RandomQueries(40, num_frames, 5);
    const TrackSet tracks = KltTracker().Track(seq, queries);
    REQUIRE(tracks.Validate().empty());
    const auto [worst, occluded] = TranslationError(tracks, dx, dy);
    CAPTURE(dx, dy);
    CHECK(worst < 0.5f);
    CHECK(occluded == 0);
  }
}

TEST_CASE("DIS flow chaining follows a translating texture within 1 px (medium, medium-full and fine presets)") {
  const int num_frames = 8;
  const float dx = 1.3f, dy = -0.7f;
  const Sequence seq = MakeSequence(TranslatingFrames(num_frames, dx, dy));
  const TrackSet queries = RandomQueries(40, num_frames, 6);
  for (const auto& [preset, bound] : std::vector<std::pair<DisPreset, float>>{
           {DisPreset::kFine, 1.0f}, {DisPreset::kMediumFull, 1.0f}, {DisPreset::kMedium, 1.0f}, {DisPreset::kFast, 1.5f}}) {
    DisOptions options;
    options.preset = preset;
    const TrackSet tracks = DisFlowTracker(options).Track(seq, queries);
    const auto [worst, occluded] = TranslationError(tracks, dx, dy);
    CAPTURE(DisPresetName(preset));
    CHECK(worst < bound);
    CHECK(occluded == 0);
  }
}

// A FrameSource over frames in memory that counts how often each frame is read.
class CountingFrames : public FrameSource {
 public:
  explicit CountingFrames(std::vector<FrameData> frames)
      : frames_(std::move(frames)), loads_(frames_.size()) {}
  int NumFrames() const override { return static_cast<int>(frames_.size()); }
  FrameData Load(int t) const override {
    ++loads_[t];
    return frames_[t];
  }
  std::vector<int> Loads() const { return {loads_.begin(), loads_.end()}; }

 private:
  std::vector<FrameData> frames_;
  mutable std::vector<int> loads_;
};

TEST_CASE("The frame-to-frame trackers read each frame once per sweep direction") {
  const int num_frames = 8;
  for (const bool strided : {false, true}) {
    Sequence seq = MakeSequence({});
    auto counting = std::make_shared<CountingFrames>(TranslatingFrames(num_frames, 1, 0));
    seq.frames = counting;
    seq.cameras.assign(num_frames, test::TestCamera());
    TrackSet queries = RandomQueries(10, num_frames, 2);
    // 'first' mode: every query at frame 0, so no backward sweep. Strided: queries at frames 2
    // and 5 only, so the forward sweep starts at 2 and the backward sweep at 5.
    for (int i = 0; i < queries.num_tracks; ++i)
      queries.query_frame[i] = strided ? (i % 2 ? 2 : 5) : 0;
    KltTracker().Track(seq, queries);
    std::vector<int> expected(num_frames, 1);
    if (strided) expected = {1, 1, 2, 2, 2, 2, 1, 1};
    CAPTURE(strided);
    CHECK(counting->Loads() == expected);
  }
}

TEST_CASE("KLT loses a query whose patch gets covered and keeps its last position") {
  const int num_frames = 8, covered_from = 4;
  std::vector<FrameData> frames = TranslatingFrames(num_frames, 0.5f, 0.f);
  TrackSet queries(2, num_frames);
  queries.query_frame = {0, 0};
  queries.query_uv = {60, 80, 140, 80};
  for (int t = covered_from; t < num_frames; ++t) {
    const cv::Point centre(static_cast<int>(60 + 0.5f * t), 80);
    cv::rectangle(frames[t].rgb,
                  centre - cv::Point(30, 30),
                  centre + cv::Point(30, 30),
                  cv::Scalar(128, 128, 128),
                  cv::FILLED);
  }
  const TrackSet tracks = KltTracker().Track(MakeSequence(std::move(frames)), queries);
  for (int t = 0; t < num_frames; ++t) {
    CAPTURE(t);
    CHECK(tracks.Occluded(0, t) == (t >= covered_from));
    CHECK_FALSE(tracks.Occluded(1, t));
    CHECK(std::abs(tracks.Uv(1, t).x() - (140 + 0.5f * t)) < 0.5f);
  }
  for (int t = covered_from; t < num_frames; ++t) {
    CHECK(tracks.Uv(0, t) == tracks.Uv(0, covered_from - 1));
  }
}

TEST_CASE("DIS presets: names, and auto picks fine on small frames and medium-full on larger ones") {
  for (const DisPreset preset : {DisPreset::kUltrafast, DisPreset::kFast, DisPreset::kMedium, DisPreset::kMediumFull,
                                 DisPreset::kFine, DisPreset::kAuto})
    CHECK(ParseDisPreset(DisPresetName(preset)) == preset);
  CHECK_THROWS_WITH(ParseDisPreset("slow"), Catch::Contains("expected ultrafast, fast, medium, medium-full, fine or auto"));
  CHECK(ResolveDisPreset(DisPreset::kAuto, 256, 256) == DisPreset::kFine);  // kubric
  CHECK(ResolveDisPreset(DisPreset::kAuto, 316, 316) == DisPreset::kFine);  // 99,856 pixels
  CHECK(ResolveDisPreset(DisPreset::kAuto, 317, 316) == DisPreset::kMediumFull);
  CHECK(ResolveDisPreset(DisPreset::kAuto, 480, 270) == DisPreset::kMediumFull);  // pointodyssey-like
  CHECK(ResolveDisPreset(DisPreset::kAuto, 960, 540) == DisPreset::kMediumFull);  // flyingthings, lsfodyssey
  CHECK(ResolveDisPreset(DisPreset::kMedium, 64, 64) == DisPreset::kMedium);
  const cv::Ptr<cv::DISOpticalFlow> fine = MakeDisFlow(DisPreset::kFine);
  CHECK(fine->getFinestScale() == 0);
  CHECK(fine->getPatchSize() == 4);
  CHECK(fine->getPatchStride() == 1);
  CHECK(MakeDisFlow(DisPreset::kMedium)->getFinestScale() == 1);
  const cv::Ptr<cv::DISOpticalFlow> medium_full = MakeDisFlow(DisPreset::kMediumFull);
  CHECK(medium_full->getFinestScale() == 0);
  CHECK(medium_full->getPatchSize() == 8);
  CHECK(medium_full->getPatchStride() == 3);
}

TEST_CASE("DIS on upscaled small frames: the flow at the frames' size, in their pixels, and only where asked") {
  // Two frames of the translating texture, 1.3 px right and 0.7 px up between them.
  const float dx = 1.3f, dy = -0.7f;
  const std::vector<FrameData> frames = TranslatingFrames(2, dx, dy);
  cv::Mat from, to;
  cv::cvtColor(frames[0].rgb, from, cv::COLOR_RGB2GRAY);
  cv::cvtColor(frames[1].rgb, to, cv::COLOR_RGB2GRAY);
  const cv::Ptr<cv::DISOpticalFlow> dis = MakeDisFlow(DisPreset::kFine);
  // Upscale 1 is the engine's own flow, bit for bit.
  cv::Mat direct;
  dis->calc(from, to, direct);
  const cv::Mat same = DisFlow(*dis, from, to, 1.0);
  REQUIRE(same.size() == direct.size());
  CHECK(cv::norm(same, direct, cv::NORM_INF) == 0);
  for (const double upscale : {1.0, 1.5, 2.0}) {
    CAPTURE(upscale);
    const cv::Mat flow = DisFlow(*dis, from, to, upscale);
    REQUIRE(flow.type() == CV_32FC2);
    REQUIRE(flow.size() == from.size());
    // Median error over the interior (the border pixels see the texture's edge move in): within
    // 0.1 px of the translation (measured 0.022, 0.026 and 0.039 px at 1, 1.5 and 2: on a smooth
    // texture moved as a whole, the upscale gains nothing; the synthetic clips' measurements are
    // in models/cpu/README.md). The nearest wrong answers are a flow not divided by the upscale
    // (0.74 px off at 1.5, 1.48 px off at 2) and the flow of the upscaled frames sampled at
    // the wrong pixels (the translation is uniform, so only the first shows here).
    std::vector<float> errors;
    for (int y = 16; y < flow.rows - 16; ++y) {
      for (int x = 16; x < flow.cols - 16; ++x) {
        const cv::Point2f f = flow.at<cv::Point2f>(y, x);
        errors.push_back(std::hypot(f.x - dx, f.y - dy));
      }
    }
    std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
    CHECK(errors[errors.size() / 2] < 0.1f);
  }
  // Only frames of at most kDisFineMaxPixels pixels are upscaled.
  CHECK(ResolveDisUpscale(2.0, 256, 256) == 2.0);
  CHECK(ResolveDisUpscale(2.0, 316, 316) == 2.0);
  CHECK(ResolveDisUpscale(2.0, 317, 316) == 1.0);
  CHECK(ResolveDisUpscale(2.0, 480, 270) == 1.0);
  DisOptions options;
  CHECK(options.small_frame_upscale == 1.0);  // the dis baseline's default: OpenCV's DIS as it is
  options.small_frame_upscale = 0.5;
  CHECK_THAT(options.Validate(), Catch::Contains("small_frame_upscale must be in [1, 4], got 0.5"));
  options.small_frame_upscale = 5;
  CHECK_THROWS_WITH(DisFlowTracker(options), Catch::Contains("small_frame_upscale must be in [1, 4], got 5"));
}

TEST_CASE("DIS flow chaining marks points covered by a moving occluder occluded") {
  const int num_frames = 8;
  std::vector<FrameData> frames = TranslatingFrames(num_frames, 0.f, 0.f);
  // A second texture slides in from the left over a static background, 25 px per frame (its
  // right edge at 25 t), and covers (60, 80) from frame 3 on and (150, 80) from frame 7 on (the
  // edge lies on it at frame 6): forward and backward flow disagree there.
  const cv::Mat occluder = SmoothTexture(80, 80, 99);
  for (int t = 0; t < num_frames; ++t) {
    const int left = -80 + 25 * t;
    const cv::Rect dst = cv::Rect(left, 40, 80, 80) & cv::Rect(0, 0, kWidth, kHeight);
    if (dst.area() == 0) continue;
    occluder(cv::Rect(dst.x - left, 0, dst.width, 80)).copyTo(frames[t].rgb(dst));
  }
  const Sequence seq = MakeSequence(std::move(frames));
  TrackSet queries(2, num_frames);
  queries.query_frame = {0, 0};
  queries.query_uv = {60, 80, 150, 80};
  for (const DisPreset preset : {DisPreset::kFine, DisPreset::kMediumFull, DisPreset::kMedium}) {
    CAPTURE(DisPresetName(preset));
    DisOptions options;
    options.preset = preset;
    const TrackSet tracks = DisFlowTracker(options).Track(seq, queries);
    // Visible until the occluder's edge passes over it, occluded then.
    for (int t = 0; t < 3; ++t) CHECK_FALSE(tracks.Occluded(0, t));
    CHECK(tracks.Occluded(0, 3));
    for (int t = 0; t < 6; ++t) CHECK_FALSE(tracks.Occluded(1, t));
    if (preset == DisPreset::kFine) CHECK(tracks.Occluded(1, 7));
  }
}

TrackSet RandomGt(int n, int num_frames, uint64_t seed) {
  TrackSet gt(n, num_frames);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> pos(0, 150);
  std::bernoulli_distribution occ(0.2);
  for (size_t k = 0; k < gt.uv.size(); ++k) gt.uv[k] = pos(rng);
  for (auto& o : gt.occluded) o = occ(rng) ? 1 : 0;
  for (int i = 0; i < n; ++i) {
    gt.query_frame[i] = i % num_frames;
    gt.occluded[gt.Index(i, gt.query_frame[i])] = 0;
    gt.query_uv[2 * i] = gt.Uv(i, gt.query_frame[i]).x();
    gt.query_uv[2 * i + 1] = gt.Uv(i, gt.query_frame[i]).y();
  }
  return gt;
}

TEST_CASE("Oracle 2D noise has the requested sigma, GT occlusion and is deterministic per seed") {
  const int n = 200, num_frames = 50;
  const TrackSet gt = RandomGt(n, num_frames, 3);
  const Sequence seq = MakeSequence(std::vector<FrameData>(num_frames));
  for (const float sigma : {0.5f, 2.0f}) {
    Oracle2DOptions options;
    options.sigma_px = sigma;
    options.slip_probability = 0;
    options.seed = 11;
    const TrackSet tracks = Oracle2DTracker(gt, options).Track(seq, gt);
    double sum = 0, sum_sq = 0;
    long count = 0;
    for (int i = 0; i < n; ++i) {
      for (int t = 0; t < num_frames; ++t) {
        CHECK(tracks.Occluded(i, t) == gt.Occluded(i, t));
        const Eigen::Vector2f d = tracks.Uv(i, t) - gt.Uv(i, t);
        if (t == gt.query_frame[i]) {
          CHECK(d.norm() == 0.f);
          continue;
        }
        sum += d.x() + d.y();
        sum_sq += d.squaredNorm();
        count += 2;
      }
    }
    const double mean = sum / count, sd = std::sqrt(sum_sq / count - mean * mean);
    CAPTURE(sigma, mean, sd);
    CHECK(std::abs(mean) < 0.02 * sigma);
    CHECK(std::abs(sd - sigma) < 0.02 * sigma);
  }

  Oracle2DOptions options;
  options.seed = 5;
  options.slip_probability = 0.05f;
  const TrackSet a = Oracle2DTracker(gt, options).Track(seq, gt);
  SetNumThreads(1);
  const TrackSet b = Oracle2DTracker(gt, options).Track(seq, gt);
  SetNumThreads(0);
  CHECK(a.uv == b.uv);
  options.seed = 6;
  const TrackSet c = Oracle2DTracker(gt, options).Track(seq, gt);
  CHECK(a.uv != c.uv);
}

TEST_CASE("Oracle 2D slips shift a track by slip_px for slip_frames frames") {
  const int n = 100, num_frames = 60;
  TrackSet gt = RandomGt(n, num_frames, 4);
  for (int i = 0; i < n; ++i) {
    gt.query_frame[i] = 0;
    gt.query_uv[2 * i] = gt.Uv(i, 0).x();
    gt.query_uv[2 * i + 1] = gt.Uv(i, 0).y();
  }
  Oracle2DOptions options;
  options.sigma_px = 0;
  options.slip_probability = 0.02f;
  options.slip_px = 3;
  options.slip_frames = 5;
  const Sequence seq = MakeSequence(std::vector<FrameData>(num_frames));
  const TrackSet tracks = Oracle2DTracker(gt, options).Track(seq, gt);
  int slipped = 0;
  for (int i = 0; i < n; ++i) {
    int run = 0;
    for (int t = 0; t <= num_frames; ++t) {
      const float d = t < num_frames ? (tracks.Uv(i, t) - gt.Uv(i, t)).norm() : 0.f;
      if (d > 0) {
        CHECK(std::abs(d - 3.f) < 1e-3f);
        ++run;
        ++slipped;
      } else {
        // A run is a whole number of slips (back-to-back slips merge), cut only by the end.
        if (run > 0 && t < num_frames) CHECK(run % 5 == 0);
        run = 0;
      }
    }
  }
  // About p * slip_frames / (1 + p * slip_frames) of the frames: 0.02 * 5 / 1.1 = 9%.
  CHECK(slipped > 0.05 * n * num_frames);
  CHECK(slipped < 0.14 * n * num_frames);
}

void WriteTracksNpz(const std::filesystem::path& path,
                    const std::string& xy_key,
                    std::vector<size_t> xy_shape,
                    const std::vector<float>& xy,
                    const std::string& flag_key,
                    std::vector<size_t> flag_shape,
                    const std::vector<uint8_t>& flags) {
  WriteNpz(path,
           {{xy_key, NpyArray::FromFloat(std::move(xy_shape), xy.data())},
            {flag_key, NpyArray::FromBool(std::move(flag_shape), flags.data())}},
           true);
}

TEST_CASE("External 2D readers convert each coordinate convention to OpenCV pixels") {
  const auto dir = test::ScratchDir("baselines_external");
  // Two tracks over three frames; track 0 is at pixel (10, 20) + t, track 1 at (100, 50).
  const int n = 2, num_frames = 3;
  std::vector<float> pixel_nt;  // (N, T, 2)
  for (int i = 0; i < n; ++i) {
    for (int t = 0; t < num_frames; ++t) {
      pixel_nt.push_back(i == 0 ? 10.f + t : 100.f);
      pixel_nt.push_back(i == 0 ? 20.f + t : 50.f);
    }
  }
  const std::vector<uint8_t> occluded_nt = {0, 1, 0, 0, 0, 1};
  auto converted = [&](float scale_u, float scale_v, float offset) {
    std::vector<float> xy = pixel_nt;
    for (size_t k = 0; k < xy.size(); k += 2) {
      xy[k] = (xy[k] + offset) / scale_u;
      xy[k + 1] = (xy[k + 1] + offset) / scale_v;
    }
    return xy;
  };
  struct Case {
    CoordConvention coords;
    std::vector<float> xy;
  };
  const std::vector<Case> cases = {
      {CoordConvention::kPixel, pixel_nt},
      {CoordConvention::kRaster, converted(1, 1, 0.5f)},
      {CoordConvention::kNormalized, converted(kWidth, kHeight, 0.5f)},
  };
  for (const Case& c : cases) {
    CAPTURE(CoordConventionName(c.coords));
    // TAPIR layout with 'occluded'.
    const auto tapir = dir / "tapir.npz";
    WriteTracksNpz(tapir, "tracks", {2, 3, 2}, c.xy, "occluded", {2, 3}, occluded_nt);
    // TAPIR layout with 'visibles'.
    std::vector<uint8_t> visible_nt;
    for (const uint8_t o : occluded_nt) visible_nt.push_back(o ? 0 : 1);
    const auto tapir_vis = dir / "tapir_vis.npz";
    WriteTracksNpz(tapir_vis, "tracks", {2, 3, 2}, c.xy, "visibles", {2, 3}, visible_nt);
    // CoTracker layout (1, T, N, 2) / (1, T, N).
    std::vector<float> xy_tn(c.xy.size());
    std::vector<uint8_t> visible_tn(visible_nt.size());
    for (int i = 0; i < n; ++i) {
      for (int t = 0; t < num_frames; ++t) {
        xy_tn[2 * (t * n + i)] = c.xy[2 * (i * num_frames + t)];
        xy_tn[2 * (t * n + i) + 1] = c.xy[2 * (i * num_frames + t) + 1];
        visible_tn[t * n + i] = visible_nt[i * num_frames + t];
      }
    }
    const auto cotracker = dir / "cotracker.npz";
    WriteTracksNpz(
        cotracker, "pred_tracks", {1, 3, 2, 2}, xy_tn, "pred_visibility", {1, 3, 2}, visible_tn);
    for (const auto& path : {tapir, tapir_vis, cotracker}) {
      CAPTURE(path.filename().string());
      const TrackSet tracks = ReadExternalTracks2D(path, c.coords, kWidth, kHeight);
      REQUIRE(tracks.num_tracks == n);
      REQUIRE(tracks.num_frames == num_frames);
      for (size_t k = 0; k < pixel_nt.size(); ++k)
        CHECK(tracks.uv[k] == Approx(pixel_nt[k]).margin(1e-4));
      CHECK(tracks.occluded == occluded_nt);
    }
  }
}

TEST_CASE("External 2D readers take canonical prediction HDF5 files in pixels only") {
  const auto dir = test::ScratchDir("baselines_external_h5");
  Prediction prediction;
  prediction.method = "cotracker";
  prediction.tracks = TrackSet(2, 3);
  prediction.tracks.uv = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12};
  prediction.tracks.occluded = {0, 1, 0, 1, 1, 0};
  const auto path = dir / "pred.h5";
  WritePredictionHdf5(path, prediction, "video");
  const TrackSet tracks = ReadExternalTracks2D(path, CoordConvention::kPixel, kWidth, kHeight);
  CHECK(tracks.uv == prediction.tracks.uv);
  CHECK(tracks.occluded == prediction.tracks.occluded);
  CHECK_THROWS_AS(ReadExternalTracks2D(path, CoordConvention::kRaster, kWidth, kHeight),
                  InvalidArgument);
}

TEST_CASE("External 2D readers name the file, the key and the expected shape on bad input") {
  const auto dir = test::ScratchDir("baselines_external_errors");
  const auto bad_shape = dir / "x.npz";
  const std::vector<float> xy(15, 1.f);
  const std::vector<uint8_t> flags(5, 0);
  WriteTracksNpz(bad_shape, "tracks", {5, 3}, xy, "occluded", {5}, flags);
  CHECK_THROWS_WITH(ReadExternalTracks2D(bad_shape, CoordConvention::kPixel, kWidth, kHeight),
                    Catch::Contains("x.npz: 'tracks' has shape (5, 3), expected (N, T, 2)"));

  const auto bad_flags = dir / "flags.npz";
  WriteTracksNpz(
      bad_flags, "tracks", {5, 1, 2}, std::vector<float>(10, 1.f), "visibles", {1, 5}, flags);
  CHECK_THROWS_WITH(ReadExternalTracks2D(bad_flags, CoordConvention::kPixel, kWidth, kHeight),
                    Catch::Contains("'visibles' has shape (1, 5), expected (N, T) = (5, 1)"));

  const auto no_keys = dir / "other.npz";
  WriteTracksNpz(no_keys, "points", {5, 1, 2}, std::vector<float>(10, 1.f), "vis", {5, 1}, flags);
  CHECK_THROWS_WITH(ReadExternalTracks2D(no_keys, CoordConvention::kPixel, kWidth, kHeight),
                    Catch::Contains("other.npz: no 2D tracks") &&
                        Catch::Contains("'pred_tracks'") &&
                        Catch::Contains("keys present: 'points', 'vis'"));

  // Five tracks of one frame against a sequence of two queries.
  const auto good = dir / "good.npz";
  WriteTracksNpz(good, "tracks", {5, 1, 2}, std::vector<float>(10, 1.f), "occluded", {5, 1}, flags);
  const Sequence seq = MakeSequence(std::vector<FrameData>(1));
  TrackSet queries(2, 1);
  CHECK_THROWS_WITH(
      External2DTracker(good, CoordConvention::kPixel).Track(seq, queries),
      Catch::Contains("good.npz: 5 tracks, but sequence translating has 2 GT queries"));
  CHECK_THROWS_AS(
      ReadExternalTracks2D(dir / "missing.npz", CoordConvention::kPixel, kWidth, kHeight), IoError);
  CHECK_THROWS_AS(ParseCoordConvention("ndc"), InvalidArgument);
}

}  // namespace
}  // namespace lt3d
