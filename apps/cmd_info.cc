// `lt3d info FILE [--json]`: what a data file is and what it holds (lt3d HDF5 files, other
// HDF5, npy/npz, pfm/flo, images, EXR); see core/file_info.h.
#include <cstdio>
#include <memory>

#include <nlohmann/json.hpp>

#include "apps/commands.h"
#include "core/file_info.h"

namespace lt3d::cli {
namespace {

struct InfoArgs {
  std::string file;
  bool json = false;
};

void SetupInfo(CLI::App& app) {
  auto args = std::make_shared<InfoArgs>();
  app.add_option("file", args->file, "The file to describe (" + DescribableFormats() + ")")
      ->required();
  app.add_flag("--json", args->json, "Print the description as JSON");
  app.callback([args] {
    const FileInfo info = DescribeFile(args->file);
    const std::string text = args->json ? info.ToJson().dump(2) + "\n" : info.ToString();
    std::fputs(text.c_str(), stdout);
  });
}

}  // namespace

LT3D_REGISTER_COMMAND("info",
                      "Describe a data file: format, arrays, shapes, tracks",
                      60,
                      SetupInfo);

}  // namespace lt3d::cli
