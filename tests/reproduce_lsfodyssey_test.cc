// `lt3d reproduce --suite lsfodyssey --root DIR`: the LSFOdyssey test videos under the data root
// (here ones the LSFOdyssey writer made, and the real sample) fill the 3D LSFOdyssey table; a
// missing or incomplete data root fails before any work, naming what is missing.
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

const char kSmall[] = " --trackers-2d oracle2d --interps bilinear --methods-3d static,chain-gt --no-tracker --bootstrap 20";

// One synthetic PointOdyssey-like video written as an LSFOdyssey folder root/lsfodyssey/test/<stem>/.
void AddVideo(const fs::path& dir, int seed, const std::string& stem) {
  const fs::path written = dir / ("lsf" + std::to_string(seed));
  const auto r = test::RunLt3d("-q synth --preset odyssey --seed " + std::to_string(seed) +
                               " --frames 10 --width 160 --height 96 --tracks 48 --format lsfodyssey --out " +
                               written.string());
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const fs::path target = dir / "root" / "lsfodyssey" / "test" / stem;
  fs::create_directories(target.parent_path());
  fs::rename(fs::directory_iterator(written)->path(), target);
}

double Mean(const nlohmann::json& results, const std::string& method, const std::string& metric) {
  return results["methods"][method]["lsfodyssey"]["seed3d"][metric]["mean"].get<double>();
}

TEST_CASE("lt3d reproduce --suite lsfodyssey fills the 3D LSFOdyssey table from the test videos under the data root") {
  const fs::path dir = test::ScratchDir("reproduce_lsfodyssey");
  AddVideo(dir, 2000000, "000000");
  AddVideo(dir, 2000001, "000001");
  const std::string suite = "-q reproduce --suite lsfodyssey --root " + (dir / "root").string();

  const auto run = test::RunLt3d(suite + " --out " + (dir / "out").string() + kSmall);
  INFO(run.output);
  REQUIRE(run.exit_code == 0);
  const auto results = nlohmann::json::parse(ReadFileBytes(dir / "out" / "results.json"));
  CHECK(results["methods"]["static"]["lsfodyssey"]["seed3d"]["delta_avg"]["num_videos"] == 2);
  CHECK(fs::exists(dir / "out" / "data" / "real" / "lsfodyssey" / "test" / "000001.h5"));
  // On the moving points, the oracle's 2D tracks lifted with the videos' own depth land far
  // closer than the queries held still (the wrong answer of a method that ignores the video;
  // measured 39.5 against 25.9 here), and the chained GT scene flow (noise added) beats held still
  // over all points (90.2 against 64.6).
  const double held = Mean(results, "static", "delta_avg");
  CHECK(Mean(results, "oracle2d+bilinear", "delta_avg_moving") > Mean(results, "static", "delta_avg_moving") + 0.1);
  CHECK(Mean(results, "chain-gt", "delta_avg") > held + 0.1);
  // Held still is exact on the static points, so their δ is 1 there.
  CHECK(Mean(results, "static", "delta_avg_static") == Approx(1.0).margin(1e-12));
  const std::string table = ReadFileBytes(dir / "out" / "tables" / "lsfodyssey3d.md");
  CHECK(table.find("Data: real LSFOdyssey test split under " + (dir / "root" / "lsfodyssey" / "test").string() +
                   " (2 videos)") != std::string::npos);
  CHECK(table.find("| queries held still |") != std::string::npos);
  CHECK(table.find("| Oracle 2D + noise + bilinear depth |") != std::string::npos);
  CHECK(table.find("| SpatialTracker (external 3D) |") != std::string::npos);
  CHECK(table.find("| lt3d tracker (the paper's method + static gate + 2D-flow cue) |") != std::string::npos);
  CHECK(table.find("| lt3d tracker without the 2D-flow cue |") != std::string::npos);

  // An incomplete video fails before any work, naming the folder and the file it lacks.
  fs::remove(dir / "root" / "lsfodyssey" / "test" / "000001" / "deps.npz");
  const auto incomplete = test::RunLt3d(suite + " --out " + (dir / "incomplete").string() + kSmall);
  CHECK(incomplete.exit_code == 1);
  CHECK(incomplete.output.find((dir / "root" / "lsfodyssey" / "test" / "000001").string() + " lacks deps.npz") !=
        std::string::npos);
  CHECK_FALSE(fs::exists(dir / "incomplete" / "results.json"));
  CHECK_FALSE(fs::exists(dir / "incomplete" / "data" / "real" / "lsfodyssey" / "test" / "000000.h5"));

  // No LSFOdyssey folder under the data root.
  const auto missing = test::RunLt3d("-q reproduce --suite lsfodyssey --root " + (dir / "nothing").string() + " --out " +
                                     (dir / "missing").string() + kSmall);
  CHECK(missing.exit_code == 1);
  CHECK(missing.output.find((dir / "nothing" / "lsfodyssey" / "test").string() + " not found (expected test/<video>/") !=
        std::string::npos);
  fs::remove_all(dir);
}

TEST_CASE("lt3d reproduce --suite lsfodyssey accepts the real LSFOdyssey sample") {
  const fs::path dir = test::ScratchDir("reproduce_lsfodyssey_real");
  // The sample is linked in place (shared/ is read-only and not copied).
  fs::create_directories(dir / "root" / "lsfodyssey" / "test");
  fs::create_directory_symlink(test::SharedDir() / "data" / "real" / "lsfodyssey_egobody_000005",
                               dir / "root" / "lsfodyssey" / "test" / "egobody_000005");
  const auto run = test::RunLt3d("-q reproduce --suite lsfodyssey --root " + (dir / "root").string() + " --out " +
                                 (dir / "out").string() + " --trackers-2d oracle2d --interps nearest --methods-3d static "
                                 "--no-tracker --bootstrap 0");
  INFO(run.output);
  REQUIRE(run.exit_code == 0);
  const auto results = nlohmann::json::parse(ReadFileBytes(dir / "out" / "results.json"));
  CHECK(results["methods"]["static"]["lsfodyssey"]["seed3d"]["delta_avg"]["num_videos"] == 1);
  CHECK(results["data"][0]["name"] == "test/egobody_000005");
  CHECK(results["data"][0]["num_frames"] == 40);
  CHECK(results["data"][0]["num_tracks_or_pairs"] == 256);
  // On the sample's moving points, nearest-depth lifting of the GT 2D tracks (noise added) lands
  // far closer than the queries held still (measured 64.8 against 8.3); over all points the two
  // are close (66.0 against 64.7: most of the sample's points are static), so that is not checked.
  CHECK(Mean(results, "oracle2d+nearest", "delta_avg_moving") > Mean(results, "static", "delta_avg_moving") + 0.3);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace lt3d
