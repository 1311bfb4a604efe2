#include "loaders/tapvid2d.h"

#include <catch2/catch.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/image_io.h"
#include "core/npz.h"
#include "loaders/registry.h"
#include "tests/test_util.h"

namespace lt3d {
namespace fs = std::filesystem;

namespace {

constexpr int kT = 4, kH = 24, kW = 32, kN = 3;

std::vector<uint8_t> Video() {
  std::vector<uint8_t> video(kT * kH * kW * 3);
  for (size_t k = 0; k < video.size(); ++k) video[k] = static_cast<uint8_t>((k * 7) % 251);
  return video;
}

// points (n,T,2) normalised raster coordinates; track i at frame t is at pixel centre
// (i + t, 2 i) in OpenCV terms, i.e. raster ((i + t + 0.5) / W, (2 i + 0.5) / H).
void WriteSample(const fs::path& path, bool jpeg, const std::vector<uint8_t>& occluded) {
  std::vector<float> points(kN * kT * 2);
  for (int i = 0; i < kN; ++i) {
    for (int t = 0; t < kT; ++t) {
      points[2 * (i * kT + t)] = (i + t + 0.5f) / kW;
      points[2 * (i * kT + t) + 1] = (2 * i + 0.5f) / kH;
    }
  }
  std::vector<std::pair<std::string, NpyArray>> arrays;
  const std::vector<uint8_t> video = Video();
  if (jpeg) {
    std::vector<std::string> frames;
    for (int t = 0; t < kT; ++t) {
      cv::Mat rgb(kH, kW, CV_8UC3, const_cast<uint8_t*>(video.data()) + t * kH * kW * 3);
      frames.push_back(EncodeJpeg(rgb, 95));
    }
    arrays.emplace_back("video", NpyArray::FromBytes(frames));
  } else {
    arrays.emplace_back("video", NpyArray::FromUInt8({kT, kH, kW, 3}, video.data()));
  }
  arrays.emplace_back("points", NpyArray::FromFloat({kN, kT, 2}, points.data()));
  arrays.emplace_back("occluded", NpyArray::FromBool({kN, kT}, occluded.data()));
  WriteNpz(path, arrays, true);
}

}  // namespace

TEST_CASE("TAP-Vid 2D npz: raster coordinates become OpenCV pixels, frames slice lazily") {
  const fs::path dir = test::ScratchDir("tv2d");
  const std::vector<uint8_t> occluded = {1, 0, 0, 1, 0, 0, 0, 0, 1, 1, 1, 1};
  WriteSample(dir / "bear.npz", false, occluded);
  const Sequence seq = LoadTapVid2dSequence(dir / "bear.npz");
  CHECK(seq.Validate().empty());
  CHECK(seq.name == "bear");
  CHECK(seq.source_format == "tapvid2d");
  CHECK(seq.width == kW);
  CHECK(seq.height == kH);
  REQUIRE(seq.NumFrames() == kT);
  const TrackSet& gt = *seq.gt;
  REQUIRE(gt.num_tracks == kN);
  for (int i = 0; i < kN; ++i) {
    for (int t = 0; t < kT; ++t) {
      CHECK(gt.Uv(i, t).x() == Approx(i + t).margin(1e-5));
      CHECK(gt.Uv(i, t).y() == Approx(2 * i).margin(1e-5));
      CHECK(gt.Occluded(i, t) == (occluded[i * kT + t] != 0));
    }
  }
  CHECK(gt.query_frame == std::vector<int32_t>{1, 0, -1});
  CHECK(seq.query_mode == QueryMode::kFirst);
  const std::vector<uint8_t> video = Video();
  const cv::Mat frame2 = seq.Frame(2).rgb;
  cv::Mat expected(kH, kW, CV_8UC3, const_cast<uint8_t*>(video.data()) + 2 * kH * kW * 3);
  CHECK(cv::norm(frame2, expected, cv::NORM_INF) == 0);

  WriteSample(dir / "jpeg" / "cows.npz", true, occluded);
  const DataSpec spec = ParseDataSpec((dir / "jpeg").string());
  CHECK(spec.format == "tapvid2d");
  CHECK(ListSequences(spec) == std::vector<std::string>{"cows"});
  const Sequence from_jpeg = OpenSequence(spec);
  CHECK(cv::norm(from_jpeg.Frame(2).rgb, expected, cv::NORM_L1) / expected.total() / 3 < 12);
}

TEST_CASE("TAP-Vid 2D npz: missing keys and wrong shapes name the file and the key") {
  const fs::path dir = test::ScratchDir("tv2d_errors");
  const std::vector<uint8_t> video = Video();
  std::vector<float> points(kN * kT * 2, 0.5f);
  WriteNpz(dir / "a.npz",
           {{"video", NpyArray::FromUInt8({kT, kH, kW, 3}, video.data())},
            {"points", NpyArray::FromFloat({kN, kT, 2}, points.data())}},
           false);
  try {
    LoadTapVid2dSequence(dir / "a.npz");
    FAIL("expected FormatError");
  } catch (const FormatError& e) {
    const std::string message = e.what();
    CHECK(message.find("a.npz") != std::string::npos);
    CHECK(message.find("'occluded'") != std::string::npos);
  }
  std::vector<uint8_t> occluded(kN * (kT + 1), 0);
  WriteNpz(dir / "b.npz",
           {{"video", NpyArray::FromUInt8({kT, kH, kW, 3}, video.data())},
            {"points", NpyArray::FromFloat({kN, kT, 2}, points.data())},
            {"occluded", NpyArray::FromBool({kN, kT + 1}, occluded.data())}},
           false);
  CHECK_THROWS_AS(LoadTapVid2dSequence(dir / "b.npz"), FormatError);
  WriteNpz(dir / "c.npz",
           {{"video", NpyArray::FromFloat({kN, kT, 2}, points.data())},
            {"points", NpyArray::FromFloat({kN, kT, 2}, points.data())},
            {"occluded", NpyArray::FromBool({kN, kT}, occluded.data())}},
           false);
  CHECK_THROWS_AS(LoadTapVid2dSequence(dir / "c.npz"), FormatError);

  WriteSample(dir / "d.npz", false, std::vector<uint8_t>(kN * kT, 0));
  const std::string bytes = ReadFileBytes(dir / "d.npz");
  WriteFileAtomic(dir / "d.npz", bytes.substr(0, bytes.size() - 100));
  try {
    LoadTapVid2dSequence(dir / "d.npz");
    FAIL("expected an error");
  } catch (const Error& e) {
    CHECK(std::string(e.what()).find("d.npz") != std::string::npos);
  }
}

}  // namespace lt3d
