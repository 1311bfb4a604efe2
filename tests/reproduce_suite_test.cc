// `lt3d reproduce --suite synthetic,pointodyssey --root DIR`: a real dataset under the data root
// (here one the PointOdyssey writer made) takes its role's tables in place of the synthetic videos.
#include <filesystem>
#include <string>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "tests/cli_runner.h"
#include "tests/test_util.h"

namespace lt3d {
namespace {

namespace fs = std::filesystem;

const char kSmall[] =
    " --kubric-videos 1 --flyingthings-scenes 0 --trackers-2d oracle2d --interps bilinear --methods-3d chain-gt"
    " --no-tracker --bootstrap 20";

TEST_CASE("lt3d reproduce --suite pointodyssey scores the real dataset in the odyssey role") {
  const fs::path dir = test::ScratchDir("reproduce_suite");
  const fs::path root = dir / "root";
  const auto synth = test::RunLt3d("-q synth --preset odyssey --seed 7 --frames 30 --width 160 --height 96 --tracks 64 "
                                   "--format pointodyssey --out " + (root / "point_odyssey" / "test").string());
  INFO(synth.output);
  REQUIRE(synth.exit_code == 0);
  const fs::path out = dir / "out";
  const auto run = test::RunLt3d("-q reproduce --suite synthetic,pointodyssey --root " + root.string() + " --out " +
                                 out.string() + kSmall);
  INFO(run.output);
  REQUIRE(run.exit_code == 0);
  const auto results = nlohmann::json::parse(ReadFileBytes(out / "results.json"));
  const auto& odyssey = results["methods"]["chain-gt"]["odyssey"]["seed3d"]["delta_avg"];
  CHECK(odyssey["num_videos"] == 1);
  CHECK(odyssey["mean"].get<double>() > 0.5);  // GT flow + noise chained: close to the GT
  CHECK(results["methods"]["chain-gt"]["kubric"]["seed3d"]["delta_avg"]["num_videos"] == 1);  // synthetic kept
  CHECK_FALSE(fs::exists(out / "data" / "odyssey"));  // no synthetic odyssey video was made
  const std::string csv = ReadFileBytes(out / "results_per_video.csv");
  CHECK(csv.find("chain-gt,odyssey,test/odyssey_seed7,seed3d,delta_avg,") != std::string::npos);
  const std::string table = ReadFileBytes(out / "tables" / "odyssey3d.md");
  CHECK(table.find("Data: real pointodyssey (test split under " + (root / "point_odyssey").string() + ") (1 videos)") !=
        std::string::npos);
  fs::remove_all(dir);
}

TEST_CASE("lt3d reproduce --suite refuses unknown and absent datasets with one line") {
  const fs::path dir = test::ScratchDir("reproduce_suite_bad");
  fs::create_directories(dir / "empty_root");
  const auto unknown = test::RunLt3d("-q reproduce --suite davis --out " + (dir / "a").string() + kSmall);
  CHECK(unknown.exit_code == 1);
  CHECK(unknown.output.find("--suite davis: not one of synthetic, kubric, pointodyssey, tapvid3d") != std::string::npos);
  const auto no_tapvid3d = test::RunLt3d("-q reproduce --suite tapvid3d --root " + (dir / "empty_root").string() +
                                         " --out " + (dir / "c").string() + kSmall);
  CHECK(no_tapvid3d.exit_code == 1);
  CHECK(no_tapvid3d.output.find("reproduce --suite tapvid3d: " + (dir / "empty_root" / "tapvid3d" / "minival").string() +
                                " not found") != std::string::npos);
  const auto bad_split = test::RunLt3d("-q reproduce --suite tapvid3d --tapvid3d-split val --out " + (dir / "c").string() + kSmall);
  CHECK(bad_split.exit_code == 1);
  CHECK(bad_split.output.find("--tapvid3d-split val: expected minival or full_eval") != std::string::npos);
  CHECK_FALSE(fs::exists(dir / "c" / "results.json"));
  const auto absent = test::RunLt3d("-q reproduce --suite pointodyssey --root " + (dir / "empty_root").string() +
                                    " --out " + (dir / "b").string() + kSmall);
  CHECK(absent.exit_code == 1);
  CHECK(absent.output.find("--suite pointodyssey: not found under the data root " + (dir / "empty_root").string()) !=
        std::string::npos);
  CHECK_FALSE(fs::exists(dir / "b" / "results.json"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace lt3d
