// `lt3d compare OLD.json NEW.json [--tolerance FILE]`: exits 1 when a metric moved beyond tolerance.
#include <cstdio>
#include <memory>

#include <fmt/format.h>

#include "apps/commands.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "reports/compare.h"

namespace lt3d::cli {
namespace {

struct CompareArgs {
  std::string old_path, new_path, tolerance, json;
};

void SetupCompare(CLI::App& app) {
  auto args = std::make_shared<CompareArgs>();
  app.add_option("old", args->old_path, "Reference results.json (e.g. reports/golden/reproduce_quick.json)")->required();
  app.add_option("new", args->new_path, "New results.json")->required();
  app.add_option("--tolerance", args->tolerance, "Tolerance file (JSON; default: 1e-9 absolute for every value)");
  app.add_option("--json", args->json, "Also write the differences to this JSON file");
  app.callback([args] {
    const reports::Tolerances tol =
        args->tolerance.empty() ? reports::Tolerances{} : reports::Tolerances::Load(args->tolerance);
    const auto result = reports::CompareResultFiles(args->old_path, args->new_path, tol);
    std::printf("%s", result.Report().c_str());
    if (!args->json.empty()) WriteFileAtomic(args->json, result.ToJson().dump(2) + "\n");
    if (result.failures > 0) {
      throw Error(fmt::format("{} values moved beyond tolerance between {} and {}", result.failures, args->old_path,
                              args->new_path));
    }
  });
}

}  // namespace

LT3D_REGISTER_COMMAND("compare", "Compare two results bundles; fail on a metric moved beyond tolerance", 80,
                      SetupCompare);

}  // namespace lt3d::cli
