// `lt3d baseline` end to end: the listing, the checks made before a video is read, and baselines
// on the real LSFOdyssey sample (shared/data/real/lsfodyssey_egobody_000005) scored by
// `lt3d eval`.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "core/npz.h"
#include "tests/cli_runner.h"
#include "tests/test_util.h"

namespace lt3d {
namespace {

using test::RunLt3d;

std::filesystem::path RealSampleDir() {
  return test::SharedDir() / "data/real/lsfodyssey_egobody_000005";
}

std::string RealSampleSpec() { return "lsfodyssey:" + RealSampleDir().string(); }

nlohmann::json ReadJson(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::ostringstream text;
  text << in.rdbuf();
  return nlohmann::json::parse(text.str());
}

// `lt3d eval` of `pred` against the real sample; the parsed results.json.
nlohmann::json EvalRealSample(const std::filesystem::path& pred, const std::string& metrics) {
  const auto out = pred.parent_path() / (pred.stem().string() + "_results.json");
  const auto eval = RunLt3d("-q eval --gt " + RealSampleSpec() + " --pred " + pred.string() +
                            " --metrics " + metrics + " --bootstrap 0 --out " + out.string());
  INFO(eval.output);
  REQUIRE(eval.exit_code == 0);
  return ReadJson(out);
}

TEST_CASE("lt3d baseline --list names every baseline, chain-model included") {
  const auto list = RunLt3d("baseline --list");
  INFO(list.output);
  REQUIRE(list.exit_code == 0);
  for (const char* name : {"klt",
                           "dis",
                           "oracle2d",
                           "external",
                           "static",
                           "chain-gt",
                           "chain-nsfp",
                           "chain-fastnsf",
                           "chain-model"}) {
    INFO(name);
    CHECK(list.output.find("  " + std::string(name) + " ") != std::string::npos);
  }
#ifdef LT3D_HAVE_TRACKER
  CHECK(list.output.find("not in this build") == std::string::npos);
#else
  CHECK(list.output.find("chain-model needs a LibTorch build") != std::string::npos);
#endif
}

TEST_CASE("lt3d baseline rejects bad options and unrunnable baselines before reading the video") {
  const auto dir = test::ScratchDir("cli_baseline_bad_options");
  const auto out = dir / "pred.h5";
  // A data spec that does not exist: the option checks must come first.
  const std::string tail =
      " --data lsfodyssey:" + (dir / "absent").string() + " --out " + out.string();

  const auto patience = RunLt3d("baseline chain-nsfp --patience 0" + tail);
  CHECK(patience.exit_code == 1);
  CHECK(patience.output.find("lt3d: error:") == 0);
#ifdef LT3D_HAVE_TRACKER
  CHECK(patience.output.find("patience must be >= 1, got 0") != std::string::npos);
  const auto rate = RunLt3d("baseline chain-fastnsf --learning-rate -1" + tail);
  CHECK(rate.exit_code == 1);
  CHECK(rate.output.find("learning_rate must be > 0") != std::string::npos);
#else
  CHECK(patience.output.find("chain-nsfp needs a LibTorch build") != std::string::npos);
  const auto model = RunLt3d("baseline chain-model" + tail);
  CHECK(model.exit_code == 1);
  CHECK(model.output.find("lt3d: error: chain-model needs a LibTorch build") == 0);
#endif
  const auto points = RunLt3d("baseline chain-gt --max-points -5" + tail);
  CHECK(points.exit_code == 1);
  CHECK(points.output.find("max_points must be >= 0, got -5") != std::string::npos);
  const auto unknown = RunLt3d("baseline raft" + tail);
  CHECK(unknown.exit_code == 1);
  CHECK(unknown.output.find("chain-model") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(out));
}

TEST_CASE("lt3d baseline oracle2d and external on the real sample are scored by lt3d eval") {
  const auto dir = test::ScratchDir("cli_baseline_real_sample");

  // oracle2d without noise, lifted with nearest depth: visible points sit on the GT depth; the
  // lifting alone costs 3D accuracy at depth edges (measured delta_avg 0.67, all 40 frames).
  const auto oracle_pred = dir / "oracle2d.h5";
  const auto oracle =
      RunLt3d("-q baseline oracle2d --sigma 0 --slip-probability 0 --interp nearest --data " +
              RealSampleSpec() + " --out " + oracle_pred.string());
  INFO(oracle.output);
  REQUIRE(oracle.exit_code == 0);
  const nlohmann::json oracle_json = EvalRealSample(oracle_pred, "seed3d,tapvid2d");
  CHECK(oracle_json["tapvid2d"]["average_jaccard"].get<double>() == 1.0);
  CHECK(oracle_json["seed3d"]["occlusion_accuracy"].get<double>() == 1.0);
  CHECK(oracle_json["seed3d"]["delta_avg"].get<double>() > 0.5);

  // An external tracker's output, CoTracker layout in normalized coordinates: the GT 2D tracks
  // (track.npz) plus seeded 0.5 px noise, every point visible.
  const NpyArray track_g =
      NpzReader(RealSampleDir() / "track.npz").ReadExpect("track_g", {-1, -1, 5});
  const size_t num_frames = track_g.shape[0], num_tracks = track_g.shape[1];
  const std::vector<float> g = track_g.ToFloat();
  std::vector<float> tracks(num_frames * num_tracks * 2);
  std::vector<uint8_t> visible(num_frames * num_tracks, 1);
  std::mt19937 rng(5);
  std::normal_distribution<float> noise(0.f, 0.5f);
  for (size_t k = 0; k < num_frames * num_tracks; ++k) {
    tracks[2 * k] = (g[5 * k] + noise(rng) + 0.5f) / 960.f;
    tracks[2 * k + 1] = (g[5 * k + 1] + noise(rng) + 0.5f) / 540.f;
  }
  const auto npz = dir / "cotracker.npz";
  WriteNpz(npz,
           {{"pred_tracks", NpyArray::FromFloat({1, num_frames, num_tracks, 2}, tracks.data())},
            {"pred_visibility", NpyArray::FromBool({1, num_frames, num_tracks}, visible.data())}},
           true);
  const auto external_pred = dir / "external.h5";
  const auto external =
      RunLt3d("-q baseline external --pred2d " + npz.string() + " --coords normalized --data " +
              RealSampleSpec() + " --out " + external_pred.string());
  INFO(external.output);
  REQUIRE(external.exit_code == 0);
  // 0.5 px at 960x540 is at most 0.24 px in TAP-Vid's 256x256 units, so nearly every visible
  // point is within the 1 px threshold (measured: all; 3D delta_avg 0.60, bilinear); a wrong
  // coordinate convention moves them all by >= 0.5 px.
  const nlohmann::json external_json = EvalRealSample(external_pred, "seed3d,tapvid2d");
  CHECK(external_json["tapvid2d"]["average_pts_within_thresh"].get<double>() > 0.95);
  CHECK(external_json["seed3d"]["delta_avg"].get<double>() > 0.5);
}

}  // namespace
}  // namespace lt3d
