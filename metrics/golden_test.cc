// Every golden metric vector in shared/data/golden/ must be reproduced to 1e-6.
#include <filesystem>

#include <catch2/catch.hpp>

#include "metrics/golden.h"
#include "tests/test_util.h"

namespace lt3d::metrics {
namespace {

void CheckGoldenFile(const std::filesystem::path& path) {
  const GoldenReport report = RunGoldenFile(path.string());
  INFO(path.string() << ": " << report.Summary());
  for (const auto& c : report.cases) {
    for (const auto& m : c.mismatches) UNSCOPED_INFO(m.ToString());
  }
  CHECK(!report.cases.empty());
  CHECK(report.NumValuesChecked() > 0);
  CHECK(report.NumFailed() == 0);
}

std::filesystem::path GoldenDir() { return test::SharedDir() / "data" / "golden"; }

TEST_CASE("golden: every case of every file in shared/data/golden", "[golden]") {
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(GoldenDir())) {
    if (entry.path().extension() != ".json") continue;
    ++files;
    CheckGoldenFile(entry.path());
  }
  CHECK(files >= 2);
}

TEST_CASE("golden: tapvid_official.json", "[golden]") {
  CheckGoldenFile(GoldenDir() / "tapvid_official.json");
}

TEST_CASE("golden: reference_formulas.json", "[golden]") {
  CheckGoldenFile(GoldenDir() / "reference_formulas.json");
}

}  // namespace
}  // namespace lt3d::metrics
