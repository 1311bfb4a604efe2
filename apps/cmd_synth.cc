// `lt3d synth --preset P --seed S [--format F] --out DIR`: renders a synthetic scene (synth/) and
// writes it in any format lt3d reads (synth/write_format.h: layouts, and which presets a format
// holds); prints what was written and the data spec that loads it.
#include <cstdio>
#include <memory>

#include <fmt/format.h>

#include "apps/commands.h"
#include "core/progress.h"
#include "synth/options.h"
#include "synth/write_format.h"

namespace lt3d::cli {
namespace {

struct SynthArgs {
  std::string preset = "kubric";
  uint64_t seed = 0;
  std::string format = "hdf5";
  std::string out;
  int frames = 0;
  int width = 0;
  int height = 0;
  int tracks = -1;
};

void RunSynth(const SynthArgs& args) {
  synth::SynthWriteOptions options;
  options.format = args.format;
  options.scene = synth::ParsePreset(args.preset);
  options.scene.seed = args.seed;
  if (args.frames > 0) options.scene.num_frames = args.frames;
  if (args.width > 0) options.scene.width = args.width;
  if (args.height > 0) options.scene.height = args.height;
  if (args.tracks >= 0) options.scene.num_tracks = args.tracks;
  options.out_dir = args.out;
  options.show_progress = !IsQuiet();
  const synth::SynthWriteResult result = synth::WriteSynthFormat(options);
  std::printf("%s", result.Summary().c_str());
}

std::string FormatsHelp() {
  std::string text = "Formats (--format):\n";
  for (const auto& format : synth::SynthFormats()) {
    text += fmt::format("  {:<17} {}\n", format.name, format.layout);
  }
  return text + "NAME is <preset>_seed<seed>; an existing output of that name is replaced.";
}

void SetupSynth(CLI::App& app) {
  auto args = std::make_shared<SynthArgs>();
  app.add_option("--preset", args->preset, "Scene style")
      ->check(CLI::IsMember(synth::PresetNames()))
      ->capture_default_str();
  app.add_option("--seed", args->seed, "Random seed (same seed, same bits)")->capture_default_str();
  app.add_option("--format", args->format, "Dataset format to write (see below)")
      ->check(CLI::IsMember(synth::SynthFormatNames()))
      ->capture_default_str();
  app.add_option("--out", args->out, "Output folder")->required();
  app.add_option("--frames", args->frames, "Number of frames (default: the preset's)");
  app.add_option("--width", args->width, "Image width (default: the preset's)");
  app.add_option("--height", args->height, "Image height (default: the preset's)");
  app.add_option("--tracks", args->tracks, "Number of GT tracks (default: the preset's)");
  app.footer(FormatsHelp());
  app.callback([args] { RunSynth(*args); });
}

}  // namespace

LT3D_REGISTER_COMMAND("synth",
                      "Render a seeded synthetic scene (kubric, odyssey, flyingthings) in any "
                      "dataset format",
                      20,
                      SetupSynth);

}  // namespace lt3d::cli
