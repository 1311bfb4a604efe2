// `lt3d baseline NAME --data SPEC --out PRED.h5`: runs a baseline (baselines/registry.h, plus the
// tracker-backed ones of reports/model_baselines.h) on one video and writes its prediction as a
// canonical prediction HDF5; `lt3d baseline --list` lists the baselines.
#include <cstdio>
#include <memory>
#include <string>

#include <fmt/format.h>

#include "apps/commands.h"
#include "baselines/registry.h"
#include "core/error.h"
#include "core/hdf5_io.h"
#include "lifting/depth_sampling.h"
#include "loaders/data_spec.h"
#include "loaders/registry.h"
#include "reports/model_baselines.h"

namespace lt3d::cli {
namespace {

struct BaselineArgs {
  std::string name;
  bool list = false;
  std::string data;
  std::string root;
  std::string sequence;
  std::string out;
  std::string interp = "bilinear";
  float max_depth_m = 0;
  std::string pred2d;
  std::string coords = "pixel";
  std::string dis_preset = "auto";
  double dis_upscale = DisOptions{}.small_frame_upscale;
  int dis_variational = DisOptions{}.variational_iterations;
  int dis_gradient = DisOptions{}.gradient_iterations;
  float sigma_px = Oracle2DOptions{}.sigma_px;
  float slip_probability = Oracle2DOptions{}.slip_probability;
  float flow_sigma_m = OracleFlowOptions{}.sigma_m;
  uint64_t seed = 0;
  // chain-nsfp, chain-fastnsf: the flags given override the estimator's own defaults
  // (DefaultNeuralFlowOptions); its seed is `seed`.
  int iterations = 0, patience = 0, max_points = 0;
  float learning_rate = 0;
  const CLI::Option* iterations_flag = nullptr;
  const CLI::Option* patience_flag = nullptr;
  const CLI::Option* max_points_flag = nullptr;
  const CLI::Option* learning_rate_flag = nullptr;
  std::string checkpoint;
};

void RunBaselineCommand(const BaselineArgs& args) {
  reports::RegisterModelBaselines();
  if (args.list) {
    for (const BaselineInfo& info : Baselines()) {
      std::printf("  %-14s %s\n", info.name.c_str(), info.description.c_str());
      if (!info.unavailable.empty())
        std::printf("  %-14s (not in this build: %s)\n", "", info.unavailable.c_str());
    }
    return;
  }
  if (args.name.empty()) throw CLI::RequiredError("NAME (or --list)");
  if (args.data.empty()) throw CLI::RequiredError("--data");
  if (args.out.empty()) throw CLI::RequiredError("--out");
  const BaselineInfo info = FindBaseline(args.name);
  // Before the video is read: these fail in a second instead of after loading it.
  if (!info.unavailable.empty()) throw InvalidArgument(info.unavailable);
  if (info.needs_pred2d && args.pred2d.empty())
    throw CLI::RequiredError("--pred2d (for " + info.name + ")");

  BaselineOptions options;
  options.lift.sampling.interp = ParseInterp(args.interp);
  if (args.max_depth_m > 0) {
    options.lift.sampling.max_depth_m = args.max_depth_m;
    options.chain.cloud.max_depth_m = args.max_depth_m;
  }
  options.pred2d = args.pred2d;
  options.coords = ParseCoordConvention(args.coords);
  options.dis.preset = ParseDisPreset(args.dis_preset);
  options.dis.small_frame_upscale = args.dis_upscale;
  options.dis.variational_iterations = args.dis_variational;
  options.dis.gradient_iterations = args.dis_gradient;
  options.oracle2d.sigma_px = args.sigma_px;
  options.oracle2d.slip_probability = args.slip_probability;
  options.oracle2d.seed = args.seed;
  options.oracle_flow.sigma_m = args.flow_sigma_m;
  options.oracle_flow.seed = args.seed;
  for (NeuralFlowOptions* neural : {&options.nsfp, &options.fastnsf}) {
    if (args.iterations_flag->count()) neural->max_iterations = args.iterations;
    if (args.patience_flag->count()) neural->patience = args.patience;
    if (args.max_points_flag->count()) neural->max_points = args.max_points;
    if (args.learning_rate_flag->count()) neural->learning_rate = args.learning_rate;
    neural->seed = args.seed;
  }
  options.checkpoint = args.checkpoint;
  options.show_progress = true;
  const std::string why = options.Validate();
  if (!why.empty()) throw InvalidArgument("baseline " + args.name + ": " + why);

  const Sequence seq = OpenSequence(ParseDataSpec(args.data, args.root), args.sequence);
  const BaselineResult result = RunBaseline(args.name, seq, options);
  Hdf5WriteOptions write_options;
  write_options.query_mode = seq.query_mode;
  WritePredictionHdf5(args.out, result.prediction, seq.name, write_options);
  std::printf("%s\nwrote %s\n", result.Summary().c_str(), args.out.c_str());
}

void SetupBaseline(CLI::App& app) {
  auto args = std::make_shared<BaselineArgs>();
  app.add_option("name", args->name, "Baseline (see --list)");
  app.add_flag("--list", args->list, "List the baselines and exit");
  app.add_option("--data",
                 args->data,
                 "Data spec of the video, e.g. synth:kubric:7 or pointodyssey:test/ani11");
  app.add_option("--root",
                 args->root,
                 "Data root for relative specs (default: $LT3D_DATA_ROOT, else ~/lt3d_data)");
  app.add_option("--sequence", args->sequence, "Which video, when the spec names several");
  app.add_option("--out", args->out, "Prediction HDF5 to write");
  app.add_option(
         "--interp", args->interp, "Depth sampling of the lifting: bilinear, nearest or edge-aware")
      ->capture_default_str();
  app.add_option(
      "--max-depth", args->max_depth_m, "Ignore depth beyond this many metres (0 = no limit)");
  app.add_option(
      "--pred2d",
      args->pred2d,
      "external: 2D tracks, tapvid2d:FILE (.npz from TAPIR/CoTracker), hdf5:FILE (lt3d .h5) or a "
      "bare FILE (layout detected)");
  app.add_option(
         "--coords", args->coords, "external: .npz coordinates: pixel, raster or normalized")
      ->capture_default_str();
  app.add_option("--dis-preset", args->dis_preset, "dis: auto (fine on frames of at most 100,000 pixels, medium-full above), fine (OpenCV's "
                 "medium at full resolution with 4 x 4 patches), medium-full (OpenCV's medium at full resolution), medium, "
                 "fast or ultrafast (baselines/dense_flow.h)")
      ->capture_default_str();
  app.add_option("--dis-upscale", args->dis_upscale,
                 "dis: compute the flow of frames of at most 100,000 pixels on the frames upscaled by this factor "
                 "(bicubic), as the tracker's flow cue can (lt3d track --flow-upscale; baselines/dense_flow.h DisFlow); "
                 "1 is OpenCV's DIS on "
                 "the frames themselves")
      ->check(CLI::Range(1.0, 4.0))
      ->capture_default_str();
  app.add_option("--dis-variational", args->dis_variational,
                 "dis: DIS's variational refinement iterations (0: none, as the tracker's flow cue on frames of at "
                 "most 100,000 pixels; -1: the "
                 "preset's, 5)")
      ->check(CLI::Range(-1, 1000))
      ->capture_default_str();
  app.add_option("--dis-gradient", args->dis_gradient,
                 "dis: gradient descent iterations of DIS's patch search (-1: the preset's, 25)")
      ->check(CLI::Range(-1, 1000))
      ->capture_default_str();
  app.add_option("--sigma", args->sigma_px, "oracle2d: Gaussian jitter in pixels")
      ->capture_default_str();
  app.add_option(
         "--slip-probability", args->slip_probability, "oracle2d: slip chance per track and frame")
      ->capture_default_str();
  app.add_option("--flow-sigma", args->flow_sigma_m, "chain-gt: flow noise in metres per axis")
      ->capture_default_str();
  // Each estimator's default in the help text, from the code that sets it.
  const NeuralFlowOptions nsfp = DefaultNeuralFlowOptions("nsfp");
  const NeuralFlowOptions fastnsf = DefaultNeuralFlowOptions("fastnsf");
  const auto defaults = [](const auto& a, const auto& b) {
    return fmt::format(" (default: chain-nsfp {}, chain-fastnsf {})", a, b);
  };
  args->iterations_flag =
      app.add_option("--iterations",
                     args->iterations,
                     "chain-nsfp/chain-fastnsf: at most this many Adam steps per frame pair" +
                         defaults(nsfp.max_iterations, fastnsf.max_iterations));
  args->patience_flag = app.add_option(
      "--patience",
      args->patience,
      fmt::format("chain-nsfp/chain-fastnsf: stop after this many steps without a loss "
                  "improvement of min_delta (chain-nsfp {}, chain-fastnsf {})",
                  nsfp.min_delta,
                  fastnsf.min_delta) +
          defaults(nsfp.patience, fastnsf.patience));
  args->max_points_flag =
      app.add_option("--max-points",
                     args->max_points,
                     "chain-nsfp/chain-fastnsf: points per cloud in the loss (0 = all)" +
                         defaults(nsfp.max_points, fastnsf.max_points));
  args->learning_rate_flag =
      app.add_option("--learning-rate",
                     args->learning_rate,
                     "chain-nsfp/chain-fastnsf: Adam learning rate" +
                         defaults(nsfp.learning_rate, fastnsf.learning_rate));
  app.add_option("--checkpoint",
                 args->checkpoint,
                 "chain-model: a tracker checkpoint <stage>.pt (default: models/cpu/sceneflow.pt)");
  app.add_option("--seed", args->seed, "Seed of the oracles' noise and the neural fits' weights")
      ->capture_default_str();
  app.callback([args] { RunBaselineCommand(*args); });
}

}  // namespace

LT3D_REGISTER_COMMAND("baseline",
                      "Run a baseline (2D tracker + lifting, scene-flow chaining) on a video",
                      50,
                      SetupBaseline);

}  // namespace lt3d::cli
