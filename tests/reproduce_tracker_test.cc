// `lt3d reproduce` with the 3D tracker (builds with LibTorch): its jobs run one per core with the
// bits of a one-thread run, every tracker method lands where the tables look for it, and an
// ablation checkpoint is found in the ablations folder.
#include <filesystem>
#include <string>

#include <catch2/catch.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "tests/cli_runner.h"
#include "tests/test_util.h"

#ifdef LT3D_HAVE_TRACKER
namespace lt3d {
namespace {

namespace fs = std::filesystem;

TEST_CASE("lt3d reproduce runs the tracker's jobs side by side with the bits of a one-thread run") {
  const fs::path dir = test::ScratchDir("reproduce_tracker");
  // An "ablation" holding the shipped model itself: found, run, and scored like the tracker.
  const fs::path ablations = dir / "ablations";
  fs::create_directories(ablations / "single-appearance");
  for (const char* file : {"config.json", "track.pt"}) {
    fs::copy_file(fs::path(LT3D_MODELS_DIR) / "cpu" / file, ablations / "single-appearance" / file);
  }
  auto run = [&](int threads, const fs::path& out) {
    const auto r = test::RunLt3d(fmt::format(
        "-q -j {} reproduce --out {} --kubric-videos 2 --odyssey-videos 1 --odyssey-frames 24 --flyingthings-scenes 1 "
        "--trackers-2d oracle2d --interps bilinear --bootstrap 20 --ablations {}",
        threads, out.string(), ablations.string()));
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    return nlohmann::json::parse(ReadFileBytes(out / "results.json"));
  };
  const nlohmann::json one = run(1, dir / "one");
  const nlohmann::json two = run(2, dir / "two");
  CHECK(one["methods"] == two["methods"]);

  const nlohmann::json& m = one["methods"];
  for (const char* method : {"tracker", "chain-model", "tracker-single-appearance"}) {
    INFO(method);
    REQUIRE(m.contains(method));
    const double delta = m[method]["kubric"]["seed3d"]["delta_avg"]["mean"].get<double>();
    CHECK(delta > 0.0);
    CHECK(delta <= 1.0);
  }
  CHECK(m["tracker-single-appearance"]["kubric"]["seed3d"] == m["tracker"]["kubric"]["seed3d"]);
  CHECK(m["tracker"].contains("odyssey"));
  CHECK_FALSE(m["chain-model"].contains("odyssey"));
  CHECK(m["tracker"]["odyssey"]["odyssey_windows"].contains("delta_avg_full"));
  // Selective decoding prunes level 1 (measured 3.7 on the test videos); level 4 is never pruned.
  CHECK(m["tracker"]["kubric"]["tracker_bench"]["compression_ratio_level1"]["mean"].get<double>() > 1.5);
  CHECK(m["tracker"]["kubric"]["tracker_bench"]["compression_ratio_level4"]["mean"].get<double>() == 1.0);
  const double epe = m["tracker-stage1"]["flyingthings"]["sceneflow"]["EPE3D"]["mean"].get<double>();
  CHECK(epe > 0.0);
  CHECK(epe < 2.0);
  // The ablations without a checkpoint say where it goes and how to train it.
  const std::string table = ReadFileBytes(dir / "one" / "tables" / "ablations.md");
  CHECK(table.find("no ablation checkpoint at " + (ablations / "no-motion-prior" / "track.pt").string()) !=
        std::string::npos);
  CHECK(table.find("--no-motion-prior") != std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace lt3d
#endif
