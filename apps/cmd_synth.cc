// `lt3d synth --preset P --seed S --out DIR`: renders a synthetic scene (synth/) and writes it as
// DIR/<name>.h5 (a canonical HDF5 sequence with GT tracks); the flyingthings preset also writes
// its scene-flow pairs as DIR/<name>_sceneflow.h5.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <system_error>

#include <fmt/format.h>

#include "apps/commands.h"
#include "core/error.h"
#include "core/hdf5_io.h"
#include "core/progress.h"
#include "synth/options.h"
#include "synth/synth.h"

namespace lt3d::cli {
namespace {

struct SynthArgs {
  std::string preset = "kubric";
  uint64_t seed = 0;
  std::string out;
  int frames = 0;
  int width = 0;
  int height = 0;
  int tracks = -1;
};

void RunSynth(const SynthArgs& args) {
  synth::SynthOptions options = synth::ParsePreset(args.preset);
  options.seed = args.seed;
  if (args.frames > 0) options.num_frames = args.frames;
  if (args.width > 0) options.width = args.width;
  if (args.height > 0) options.height = args.height;
  if (args.tracks >= 0) options.num_tracks = args.tracks;
  const std::string why = options.Validate();
  LT3D_CHECK_INPUT(why.empty(), InvalidArgument, "synth options: {}", why);

  const std::filesystem::path out_dir(args.out);
  std::error_code error;
  std::filesystem::create_directories(out_dir, error);
  LT3D_CHECK_INPUT(
      !error, IoError, "cannot create output folder '{}': {}", args.out, error.message());

  Hdf5WriteOptions write_options;
  if (!IsQuiet()) write_options.progress_label = "synth " + options.SequenceName();
  const Sequence seq = synth::GenerateSequence(options);
  const auto seq_path = out_dir / (seq.name + ".h5");
  WriteSequenceHdf5(seq_path, seq, write_options);
  std::printf("%s: %d frames %dx%d, %d GT tracks (%s queries)\n",
              seq_path.string().c_str(),
              seq.NumFrames(),
              seq.width,
              seq.height,
              seq.gt->num_tracks,
              QueryModeName(seq.query_mode).c_str());
  if (options.preset == "flyingthings" && options.num_frames >= 2) {
    const auto pairs = synth::GenerateSceneFlowPairs(options);
    const auto flow_path = out_dir / (seq.name + "_sceneflow.h5");
    WriteSceneFlowPairsHdf5(flow_path, pairs, write_options);
    std::printf("%s: %zu scene-flow pairs of %ld points\n",
                flow_path.string().c_str(),
                pairs.size(),
                pairs.empty() ? 0L : static_cast<long>(pairs.front().pc1.rows()));
  }
}

void SetupSynth(CLI::App& app) {
  auto args = std::make_shared<SynthArgs>();
  app.add_option("--preset", args->preset, "Scene style")
      ->check(CLI::IsMember(synth::PresetNames()))
      ->capture_default_str();
  app.add_option("--seed", args->seed, "Random seed (same seed, same bits)")->capture_default_str();
  app.add_option("--out", args->out, "Output folder")->required();
  app.add_option("--frames", args->frames, "Number of frames (default: the preset's)");
  app.add_option("--width", args->width, "Image width (default: the preset's)");
  app.add_option("--height", args->height, "Image height (default: the preset's)");
  app.add_option("--tracks", args->tracks, "Number of GT tracks (default: the preset's)");
  app.callback([args] { RunSynth(*args); });
}

}  // namespace

LT3D_REGISTER_COMMAND("synth",
                      "Render a seeded synthetic scene (kubric, odyssey, flyingthings) to HDF5",
                      20,
                      SetupSynth);

}  // namespace lt3d::cli
