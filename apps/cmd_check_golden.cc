// `lt3d check-golden FILE.json... [--tolerance X]`: recompute golden metric vectors
// (shared/data/golden, see metrics/golden.h), print every mismatch and one `N passed, M failed`
// line (cases); exits 1 when any case fails.
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "apps/commands.h"
#include "core/error.h"
#include "metrics/golden.h"

namespace lt3d::cli {
namespace {

struct CheckGoldenArgs {
  std::vector<std::string> files;
  double tolerance = 1e-6;
};

void SetupCheckGolden(CLI::App& app) {
  auto args = std::make_shared<CheckGoldenArgs>();
  app.add_option("files", args->files, "Golden JSON files ({source, seed, cases: [...]})")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--tolerance", args->tolerance, "Absolute tolerance per value")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.callback([args] {
    int passed = 0, failed = 0;
    for (const std::string& file : args->files) {
      const metrics::GoldenReport report = metrics::RunGoldenFile(file, args->tolerance);
      for (const auto& c : report.cases) {
        for (const auto& m : c.mismatches)
          std::printf("%s: %s\n", file.c_str(), m.ToString().c_str());
      }
      passed += report.NumPassed();
      failed += report.NumFailed();
    }
    std::printf("%d passed, %d failed\n", passed, failed);
    std::fflush(stdout);
    if (failed > 0) throw Error(fmt::format("{} golden case(s) failed", failed));
  });
}

}  // namespace

LT3D_REGISTER_COMMAND("check-golden",
                      "Check the metrics against golden vectors (shared/data/golden)",
                      80,
                      SetupCheckGolden);

}  // namespace lt3d::cli
