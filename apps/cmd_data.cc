// `lt3d data list | verify NAME | convert NAME --to hdf5`: where the datasets are and whether
// they are complete, against the manifests in data_manifest/manifests/.
#include <cstdio>
#include <memory>

#include <fmt/format.h>

#include "apps/commands.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "data_manifest/manifest.h"
#include "loaders/data_spec.h"

namespace lt3d::cli {
namespace {

struct DataArgs {
  std::string root;
  std::string name;
  std::string to = "hdf5";
  std::string out;
  std::string json;
  bool checksums = false;
  bool overwrite = false;
};

void SetupData(CLI::App& app) {
  auto args = std::make_shared<DataArgs>();
  app.require_subcommand(1);
  app.add_option("--root", args->root, "Data root (default: $LT3D_DATA_ROOT, else ~/lt3d_data)");

  CLI::App* list = app.add_subcommand("list", "Which datasets are under the data root, and how complete");
  list->add_option("--json", args->json, "Also write the statuses to this JSON file");
  list->callback([args] {
    const auto root = DataRoot(args->root);
    std::printf("data root: %s\n", root.string().c_str());
    nlohmann::json all = nlohmann::json::array();
    for (const auto& status : data_manifest::ListDatasets(root)) {
      std::printf("  %-20s %-10s %s\n", status.name.c_str(), status.present ? "present" : "absent",
                  status.present ? status.Completeness().c_str() : status.root.string().c_str());
      all.push_back(status.ToJson());
    }
    if (!args->json.empty()) WriteFileAtomic(args->json, all.dump(2) + "\n");
  });

  CLI::App* verify = app.add_subcommand("verify", "Check counts, each video's files and checksums");
  verify->add_option("name", args->name, "Dataset name (see `lt3d data list`)")->required();
  verify->add_flag("--checksums", args->checksums, "Also hash the files the manifest lists");
  verify->add_option("--json", args->json, "Also write the status to this JSON file");
  verify->callback([args] {
    const auto& manifest = data_manifest::FindManifest(args->name);
    data_manifest::VerifyOptions options;
    options.check_checksums = args->checksums;
    options.show_progress = true;
    const auto status = data_manifest::CheckDataset(manifest, DataRoot(args->root), options);
    std::printf("%s", status.Report().c_str());
    if (!args->json.empty()) WriteFileAtomic(args->json, status.ToJson().dump(2) + "\n");
    if (!status.Complete()) throw Error(fmt::format("dataset {} is {}", manifest.name, status.Completeness()));
  });

  CLI::App* convert = app.add_subcommand("convert", "Convert a present dataset to canonical HDF5 files");
  convert->add_option("name", args->name, "Dataset name (see `lt3d data list`)")->required();
  convert->add_option("--to", args->to, "Target format")->check(CLI::IsMember({"hdf5"}))->capture_default_str();
  convert->add_option("--out", args->out, "Output folder (default: DATA_ROOT/lt3d_hdf5/NAME)");
  convert->add_flag("--overwrite", args->overwrite, "Rewrite videos converted before");
  convert->callback([args] {
    const auto& manifest = data_manifest::FindManifest(args->name);
    data_manifest::ConvertOptions options;
    options.out_dir = args->out;
    options.overwrite = args->overwrite;
    const auto result = data_manifest::ConvertDataset(manifest, DataRoot(args->root), options);
    std::printf("%s\n", result.Summary().c_str());
  });
}

}  // namespace

LT3D_REGISTER_COMMAND("data", "Datasets under the data root: list, verify, convert", 40, SetupData);

}  // namespace lt3d::cli
