// `lt3d reproduce --external NAME=DIR`: externally computed 2D predictions are lifted like the
// built-in 2D trackers, fill the paper's rows of their tracker, and bad folders fail before any
// work with one line naming the folder and what was expected.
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

std::string Args(const fs::path& out) {
  return "-q reproduce --out " + out.string() +
         " --kubric-videos 2 --odyssey-videos 0 --flyingthings-scenes 1 --trackers-2d oracle2d --interps bilinear,nearest"
         " --methods-3d chain-gt --no-tracker --bootstrap 20";
}

TEST_CASE("lt3d reproduce lifts external 2D predictions and fills the paper's rows of their tracker") {
  const fs::path dir = test::ScratchDir("reproduce_external");
  const auto plain = test::RunLt3d(Args(dir / "plain"));
  INFO(plain.output);
  REQUIRE(plain.exit_code == 0);
  const auto before = nlohmann::json::parse(ReadFileBytes(dir / "plain" / "results.json"));

  // The oracle's lifted predictions (lt3d .h5, one per video) given as CoTracker's: lifting their
  // 2D tracks again must give the oracle's numbers exactly.
  const fs::path oracle = dir / "plain" / "predictions" / "oracle2d+bilinear" / "kubric";
  const auto with = test::RunLt3d(Args(dir / "with") + " --external cotracker=" + oracle.string());
  INFO(with.output);
  REQUIRE(with.exit_code == 0);
  const auto after = nlohmann::json::parse(ReadFileBytes(dir / "with" / "results.json"));
  REQUIRE(after["methods"].contains("cotracker+bilinear"));
  REQUIRE(after["methods"].contains("cotracker+nearest"));
  CHECK(after["methods"]["cotracker+bilinear"]["kubric"]["seed3d"] == before["methods"]["oracle2d+bilinear"]["kubric"]["seed3d"]);
  CHECK(after["methods"]["cotracker+nearest"]["kubric"]["seed3d"] == before["methods"]["oracle2d+nearest"]["kubric"]["seed3d"]);
  CHECK(after["methods"]["oracle2d+bilinear"] == before["methods"]["oracle2d+bilinear"]);
  const std::string table = ReadFileBytes(dir / "with" / "tables" / "kubric3d.md");
  const auto row = [&](const std::string& label) {
    const auto at = table.find("| " + label + " |");
    REQUIRE(at != std::string::npos);
    return table.substr(at, table.find('\n', at) - at);
  };
  CHECK(row("CoTracker, lifted (bilinear)").find("not given") == std::string::npos);
  CHECK(row("TAPIR, lifted (bilinear)").find("external predictions not given (lt3d reproduce --external tapir=DIR") !=
        std::string::npos);
  fs::remove_all(dir);
}

TEST_CASE("lt3d reproduce --external refuses folders that do not match the suite") {
  const fs::path dir = test::ScratchDir("reproduce_external_bad");
  fs::create_directories(dir / "empty");
  fs::create_directories(dir / "partial");
  WriteFileAtomic(dir / "partial" / "kubric_seed2000000.npz", "not read: the check comes first");
  struct Case {
    std::string external;
    std::string message;
  };
  for (const Case& c : {Case{"cotracker", "expected NAME=DIR or NAME=DIR:COORDS"},
                        Case{"klt=" + (dir / "empty").string(), "external name 'klt' is the name of a built-in method"},
                        Case{"cotracker=" + (dir / "absent").string(), "is not a folder"},
                        Case{"cotracker=" + (dir / "empty").string(), "holds no file of this suite's videos"},
                        Case{"cotracker=" + (dir / "partial").string(),
                             "has files for 1 of the 2 kubric videos (kubric_seed2000001.npz or .h5 is missing)"}}) {
    INFO(c.external);
    const auto r = test::RunLt3d(Args(dir / "out") + " --external " + c.external);
    CHECK(r.exit_code == 1);
    CHECK(r.output.find("lt3d: error:") != std::string::npos);
    CHECK(r.output.find(c.message) != std::string::npos);
    CHECK_FALSE(fs::exists(dir / "out" / "predictions" / "cotracker+bilinear"));
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace lt3d
