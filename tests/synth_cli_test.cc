// End-to-end runs of `lt3d synth --format F` for every format: the binary writes the scene, the
// data spec it prints is loaded through the loader registry (the path every command's --data
// takes) and by `lt3d lift`, and what comes back is checked against the generator's ground
// truth at the format's precision (tests/round_trip_checks.h, shared with the writers' tests).
#include <algorithm>
#include <filesystem>
#include <functional>
#include <sstream>
#include <string>

#include <fmt/format.h>
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/sequence.h"
#include "loaders/data_spec.h"
#include "loaders/registry.h"
#include "synth/options.h"
#include "synth/scene.h"
#include "synth/synth.h"
#include "synth/write_format.h"
#include "tests/cli_runner.h"
#include "tests/round_trip_checks.h"
#include "tests/test_util.h"

namespace lt3d {
namespace {

namespace fs = std::filesystem;
using test::RunLt3d;

// The scene `lt3d synth` renders for these options (the CLI applies them to the preset).
synth::SynthOptions Scene(
    const std::string& preset, uint64_t seed, int frames, int width, int height, int tracks) {
  synth::SynthOptions options = synth::ParsePreset(preset);
  options.seed = seed;
  if (frames > 0) options.num_frames = frames;
  if (width > 0) options.width = width;
  if (height > 0) options.height = height;
  if (tracks >= 0) options.num_tracks = tracks;
  return options;
}

std::string SynthArgs(const synth::SynthOptions& o,
                      const std::string& format,
                      const fs::path& out) {
  return fmt::format(
      "synth --preset {} --seed {} --frames {} --width {} --height {} --tracks {} --format {} "
      "--out {}",
      o.preset,
      o.seed,
      o.num_frames,
      o.width,
      o.height,
      o.num_tracks,
      format,
      out.string());
}

// Runs `lt3d synth` and returns the data spec it printed, checking that it names `expected`.
std::string RunSynth(const synth::SynthOptions& scene,
                     const std::string& format,
                     const fs::path& out,
                     const fs::path& expected) {
  const auto run = RunLt3d("--quiet " + SynthArgs(scene, format, out));
  INFO(run.output);
  REQUIRE(run.exit_code == 0);
  std::istringstream lines(run.output);
  std::string line, spec;
  while (std::getline(lines, line)) {
    if (line.rfind("data spec: ", 0) == 0) spec = line.substr(11);
  }
  CHECK(spec == format + ":" + expected.string());
  REQUIRE(fs::exists(expected));
  // The format is also recognised from the path alone.
  CHECK(GuessFormat(expected) == format);
  return spec;
}

// A video format end to end: `lt3d synth` writes `scene` as `format` into a fresh folder (its
// output named `output_name`), the printed spec is opened through the registry and checked by
// `check`, and `lt3d lift` (or `lt3d eval`, for a format without depth) reads the same spec.
void CheckVideoFormat(const std::string& format,
                      const synth::SynthOptions& scene,
                      const std::string& output_name,
                      const std::function<void(const Sequence&, const fs::path&)>& check) {
  const fs::path dir = test::ScratchDir("cli_synth_" + format);
  const fs::path output = dir / output_name;
  const std::string spec = RunSynth(scene, format, dir, output);
  const Sequence loaded = OpenSequence(ParseDataSpec(spec));
  // A canonical HDF5 file records where its data came from: the generator.
  CHECK(loaded.source_format == (format == "hdf5" ? "synth" : format));
  check(loaded, output);
  if (!loaded.Frame(0).depth.empty()) {
    const fs::path pred = dir / "lifted.h5";
    const auto lift =
        RunLt3d("--quiet lift --data " + spec + " --interp nearest --out " + pred.string());
    INFO(lift.output);
    CHECK(lift.exit_code == 0);
    CHECK(fs::exists(pred));
  } else {
    // Nothing to lift without depth (TAPVid-3D): the file scored as its own prediction.
    const fs::path results = dir / "self" / "results.json";
    const auto eval = RunLt3d("--quiet eval --gt " + spec + " --pred " + output.string() +
                              " --metrics tapvid3d --out " + results.string());
    INFO(eval.output);
    REQUIRE(eval.exit_code == 0);
    const auto json = nlohmann::json::parse(ReadFileBytes(results));
    CHECK(json["tapvid3d"]["average_jaccard"].get<double>() == 1.0);
  }
}

TEST_CASE("synth --help lists every format") {
  const auto help = RunLt3d("synth --help");
  REQUIRE(help.exit_code == 0);
  for (const std::string& format : synth::SynthFormatNames()) {
    INFO(format);
    CHECK(help.output.find("  " + format + " ") != std::string::npos);
  }
}

TEST_CASE("synth --format pointodyssey round-trips through the PointOdyssey loader") {
  const synth::SynthOptions scene = Scene("odyssey", 5, 6, 96, 64, 48);
  CheckVideoFormat("pointodyssey", scene, "odyssey_seed5", [&](const Sequence& loaded, auto&) {
    test::CheckPointOdysseyRoundTrip(synth::GenerateSequence(scene), loaded, {0, 5});
  });
}

TEST_CASE("synth --format lsfodyssey round-trips through the LSFOdyssey loader") {
  const synth::SynthOptions scene = Scene("odyssey", 9, 8, 96, 64, 40);
  CheckVideoFormat("lsfodyssey", scene, "odyssey_seed9", [&](const Sequence& loaded, auto&) {
    test::CheckLsfOdysseyRoundTrip(synth::GenerateSequence(scene), loaded, {0, 6});
  });
}

TEST_CASE("synth --format tapvid3d round-trips through the TAPVid-3D loader") {
  const synth::SynthOptions scene = Scene("kubric", 4, 6, 80, 64, 32);
  CheckVideoFormat(
      "tapvid3d", scene, "tapvid3d_kubric_seed4.npz", [&](const Sequence& loaded, auto&) {
        CHECK(loaded.name == "drivetrack/tapvid3d_kubric_seed4");
        test::CheckTapVid3dRoundTrip(synth::GenerateSequence(scene), loaded, {3});
      });
}

TEST_CASE("synth --format kubric round-trips through the Kubric loader") {
  const synth::SynthOptions scene = Scene("kubric", 3, 12, 128, 128, 64);
  CheckVideoFormat(
      "kubric", scene, "kubric_seed3", [&](const Sequence& loaded, const fs::path& output) {
        test::CheckKubricRoundTrip(synth::SynthScene(scene), loaded, output, {0, 11});
      });
}

TEST_CASE("synth --format hdf5 round-trips losslessly through the HDF5 reader") {
  const synth::SynthOptions scene = Scene("kubric", 2, 4, 48, 48, 16);
  CheckVideoFormat("hdf5", scene, "kubric_seed2.h5", [&](const Sequence& loaded, auto&) {
    const Sequence gt = synth::GenerateSequence(scene);
    REQUIRE(loaded.NumFrames() == gt.NumFrames());
    for (int t = 0; t < gt.NumFrames(); ++t) {
      CHECK((loaded.cameras[t].cam_from_world.Matrix() - gt.cameras[t].cam_from_world.Matrix())
                .cwiseAbs()
                .maxCoeff() < 1e-12);
      const FrameData a = gt.Frame(t), b = loaded.Frame(t);
      CHECK(cv::norm(a.rgb, b.rgb, cv::NORM_INF) == 0);
      CHECK(cv::norm(a.depth, b.depth, cv::NORM_INF) == 0);
      CHECK(cv::norm(a.mask, b.mask, cv::NORM_INF) == 0);
    }
    REQUIRE(loaded.gt.has_value());
    CHECK(loaded.gt->xyz == gt.gt->xyz);
    CHECK(loaded.gt->uv == gt.gt->uv);
    CHECK(loaded.gt->occluded == gt.gt->occluded);
    CHECK(loaded.gt->valid == gt.gt->valid);
    CHECK(loaded.gt->query_frame == gt.gt->query_frame);
  });
}

TEST_CASE("synth --format flyingthings round-trips through the FlyingThings3D release loader") {
  const fs::path dir = test::ScratchDir("cli_synth_flyingthings");
  const synth::SynthOptions scene = Scene("flyingthings", 5, 3, 0, 0, -1);
  const std::string spec = RunSynth(scene, "flyingthings", dir, dir / "flyingthings_seed5");
  // The registry's conversion keeps points nearer than 35 m, as HPLFlowNet does.
  test::CheckFlyingThingsRoundTrip(
      synth::SynthScene(scene), OpenSceneFlowPairs(ParseDataSpec(spec)), 35.0);
}

TEST_CASE("synth --format flyingthings-hpl round-trips through the HPLFlowNet loader") {
  const fs::path dir = test::ScratchDir("cli_synth_flyingthings_hpl");
  const synth::SynthOptions scene = Scene("flyingthings", 5, 3, 0, 0, -1);
  const std::string spec = RunSynth(scene, "flyingthings-hpl", dir, dir / "flyingthings_seed5");
  test::CheckFlyingThingsHplRoundTrip(synth::GenerateSceneFlowPairs(scene),
                                      OpenSceneFlowPairs(ParseDataSpec(spec)));
}

TEST_CASE("synth refuses a format the scene does not fit, with one line and no output") {
  const fs::path dir = test::ScratchDir("cli_synth_refused");
  struct Case {
    synth::SynthOptions scene;
    std::string format;
    std::string says;
  };
  const Case cases[] = {
      {Scene("kubric", 1, 3, 64, 64, 8), "flyingthings", "FlyingThings3D release camera"},
      {Scene("flyingthings", 1, 1, 0, 0, -1), "flyingthings-hpl", "at least 2 frames"},
      {Scene("odyssey", 1, 3, 64, 64, 0), "pointodyssey", "needs at least 1"},
  };
  for (const Case& c : cases) {
    const fs::path out = dir / c.format;
    const auto run = RunLt3d(SynthArgs(c.scene, c.format, out));
    INFO(run.output);
    CHECK(run.exit_code == 1);
    CHECK(run.output.rfind("lt3d: error: synth: ", 0) == 0);
    CHECK(run.output.find(c.says) != std::string::npos);
    CHECK(std::count(run.output.begin(), run.output.end(), '\n') == 1);
    CHECK_FALSE(fs::exists(out));
  }
  CHECK(RunLt3d("synth --format nosuch --out " + (dir / "x").string()).exit_code == 2);
}

}  // namespace
}  // namespace lt3d
