// End-to-end runs of `lt3d lift` and `lt3d eval` on a small synthetic video.
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "tests/cli_runner.h"
#include "tests/test_util.h"

namespace lt3d {
namespace {

using test::RunLt3d;

std::string Slurp(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream bytes;
  bytes << in.rdbuf();
  return bytes.str();
}

// The last line of a command's output that is not empty.
std::string LastLine(const std::string& output) {
  std::istringstream lines(output);
  std::string line, last;
  while (std::getline(lines, line)) {
    if (!line.empty()) last = line;
  }
  return last;
}

// Writes DIR/kubric_seed3.h5 once per test run.
std::filesystem::path SynthVideo(const std::filesystem::path& dir) {
  const auto run = RunLt3d(
      "--quiet synth --preset kubric --seed 3 --frames 10 --width 64 --height 64 --tracks 48 "
      "--out " +
      dir.string());
  INFO(run.output);
  REQUIRE(run.exit_code == 0);
  const auto path = dir / "kubric_seed3.h5";
  REQUIRE(std::filesystem::exists(path));
  return path;
}

TEST_CASE("lt3d lift then lt3d eval score the lifted GT tracks end to end") {
  const auto dir = test::ScratchDir("cli_eval_end_to_end");
  const auto video = SynthVideo(dir);
  const auto pred = dir / "pred" / "kubric_seed3.h5";
  const auto lift =
      RunLt3d("lift --data " + video.string() + " --interp bilinear --out " + pred.string());
  INFO(lift.output);
  REQUIRE(lift.exit_code == 0);
  CHECK(lift.output.find("gt2d+bilinear") != std::string::npos);
  CHECK(lift.output.find("lifted") != std::string::npos);
  REQUIRE(std::filesystem::exists(pred));

  const auto out = dir / "results" / "results.json";
  const auto eval =
      RunLt3d("eval --gt " + video.string() + " --pred " + pred.string() +
              " --metrics seed3d,tapvid2d,tapvid3d,novelview --bootstrap 100 --seed 1 --out " +
              out.string());
  INFO(eval.output);
  REQUIRE(eval.exit_code == 0);
  CHECK(eval.output.find("delta_avg") != std::string::npos);
  REQUIRE(std::filesystem::exists(out));
  REQUIRE(std::filesystem::exists(dir / "results" / "results_per_video.csv"));
  const auto json = nlohmann::json::parse(Slurp(out));
  for (const char* family : {"seed3d", "tapvid2d", "tapvid3d", "novelview"}) {
    INFO(family);
    CHECK(json.contains(family));
    CHECK(json["summary"].contains(family));
  }
  // Lifting keeps the GT's 2D tracks and occlusion, so the 2D scores are perfect; the 3D ones are
  // not (occluded points get interpolated depth), but visible points sit on the rendered depth.
  CHECK(json["tapvid2d"]["average_jaccard"].get<double>() == 1.0);
  CHECK(json["seed3d"]["occlusion_accuracy"].get<double>() == 1.0);
  const double delta_avg = json["seed3d"]["delta_avg"].get<double>();
  CHECK(delta_avg > 0.5);
  CHECK(delta_avg <= 1.0);
  CHECK(json["seed3d"].contains("delta_avg_occluded"));
  CHECK(json["seed3d"].contains("survival_rate"));
  CHECK(json["tapvid3d"].contains("average_jaccard"));
  CHECK(json["novelview"].contains("delta_avg_90deg"));
  CHECK(json["per_video"]["kubric_seed3"]["seed3d"]["delta_avg"].get<double>() == delta_avg);
  CHECK(json["summary"]["seed3d"]["delta_avg"]["num_videos"] == 1);

  // The GT sequence file scored as its own prediction is perfect.
  const auto self = RunLt3d("eval --gt " + video.string() + " --pred " + video.string() +
                            " --metrics seed3d --out " + (dir / "self" / "results.json").string());
  INFO(self.output);
  REQUIRE(self.exit_code == 0);
  const auto self_json = nlohmann::json::parse(Slurp(dir / "self" / "results.json"));
  CHECK(self_json["seed3d"]["delta_avg"].get<double>() == 1.0);
}

TEST_CASE("lt3d eval with a missing or malformed prediction exits 1 naming the file") {
  const auto dir = test::ScratchDir("cli_eval_bad_inputs");
  const auto video = SynthVideo(dir);
  const auto out = dir / "results" / "results.json";

  const auto missing =
      RunLt3d("eval --gt " + video.string() + " --pred " + (dir / "absent.h5").string() +
              " --metrics seed3d --out " + out.string());
  CHECK(missing.exit_code == 1);
  CHECK(LastLine(missing.output).find("absent.h5") != std::string::npos);
  CHECK(missing.output.find("lt3d: error:") == 0);
  CHECK_FALSE(std::filesystem::exists(out));

  // A prediction of the wrong shape: the same scene rendered with 5 tracks where the GT has 48.
  const auto small_dir = dir / "small";
  const auto small = RunLt3d(
      "--quiet synth --preset kubric --seed 3 --frames 10 --width 64 --height 64 --tracks 5 "
      "--out " +
      small_dir.string());
  REQUIRE(small.exit_code == 0);
  const auto wrong =
      RunLt3d("eval --gt " + video.string() + " --pred " +
              (small_dir / "kubric_seed3.h5").string() + " --metrics seed3d --out " + out.string());
  CHECK(wrong.exit_code == 1);
  const std::string line = LastLine(wrong.output);
  CHECK(line.find("kubric_seed3.h5") != std::string::npos);
  CHECK(line.find("5 tracks") != std::string::npos);
  CHECK(line.find("48") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(out));

  const auto bad_metric = RunLt3d("eval --gt " + video.string() + " --pred " + video.string() +
                                  " --metrics seed3d,ate --out " + out.string());
  CHECK(bad_metric.exit_code == 1);
  // The message quotes the unknown name; the bare text "ate" would also match "comma-separated".
  CHECK(bad_metric.output.find("unknown metric family 'ate'") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(out));

  const auto lift_missing =
      RunLt3d("lift --data " + video.string() + " --pred2d " + (dir / "none.npz").string() +
              " --out " + (dir / "lifted.h5").string());
  CHECK(lift_missing.exit_code == 1);
  CHECK(lift_missing.output.find("none.npz") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(dir / "lifted.h5"));
}

}  // namespace
}  // namespace lt3d
