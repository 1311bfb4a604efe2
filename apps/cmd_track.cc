// `lt3d track --data SPEC [--checkpoint FILE] --out PRED.h5 [--chain]`: runs the 3D tracker
// (tracker/) on one video and writes the canonical prediction HDF5 that `lt3d eval` scores.
// Compiled only into builds with the tracker (LibTorch).
#ifdef LT3D_HAVE_TRACKER

#include <cstdio>
#include <memory>

#include "apps/commands.h"
#include "baselines/dense_flow.h"
#include "core/hdf5_io.h"
#include "loaders/data_spec.h"
#include "loaders/registry.h"
#include "tracker/tracker.h"

namespace lt3d::cli {
namespace {

struct TrackArgs {
  std::string data;
  std::string sequence;
  std::string out;
  tracker::TrackOptions options;
  bool no_static_gate = false;
  bool no_flow_cue = false;
  bool no_refind = false;
  bool no_rigid_fit = false;
  std::string flow_preset = "auto";
};

void RunTrack(TrackArgs& args) {
  const Sequence sequence = OpenSequence(ParseDataSpec(args.data), args.sequence);
  args.options.progress = true;
  args.options.static_gate = !args.no_static_gate;
  args.options.flow_cue = !args.no_flow_cue;
  args.options.flow_cue_options.dis_preset = ParseDisPreset(args.flow_preset);
  if (args.no_refind) args.options.flow_cue_options.refind_min_ncc = 0;
  if (args.no_rigid_fit) args.options.flow_cue_options.rigid_radius_m = 0;
  tracker::Tracker model(args.options);
  tracker::TrackStats stats;
  const Prediction prediction = model.Track(sequence, &stats);
  Hdf5WriteOptions write_options;
  write_options.query_mode = sequence.query_mode;
  WritePredictionHdf5(args.out, prediction, sequence.name, write_options);
  std::printf("%s: %d tracks x %d frames (%s), %.2f frames/s\n", args.out.c_str(), prediction.tracks.num_tracks,
              prediction.tracks.num_frames, prediction.method.c_str(), stats.frames / stats.seconds);
}

void SetupTrack(CLI::App& app) {
  auto args = std::make_shared<TrackArgs>();
  app.add_option("--data", args->data, "Data spec of the video (e.g. synth:kubric:2000000)")->required();
  app.add_option("--sequence", args->sequence, "Video name when the spec holds several");
  app.add_option("--checkpoint", args->options.checkpoint, "A <stage>.pt of a checkpoint folder (default: models/cpu/track.pt)");
  app.add_option("--out", args->out, "Prediction HDF5")->required();
  app.add_flag("--chain", args->options.chain, "Chain the network frame to frame without memory (stage-1 baseline)");
  app.add_flag("--no-static-gate", args->no_static_gate,
               "Apply every motion the network predicts (the static gate's ablation on the same weights; no flow cue then)");
  app.add_flag("--no-flow-cue", args->no_flow_cue,
               "Move the queries the gate judges moving by the network's motion only, not by the 2D-flow cue "
               "(tracker/flow_cue.h; the cue's ablation on the same weights)");
  app.add_flag("--no-refind", args->no_refind,
               "Never put a query back at its query point where the camera sees it there and its first appearance "
               "matches (the flow cue's step 10., tracker/flow_cue.h; its ablation on the same weights)");
  app.add_flag("--no-rigid-fit", args->no_rigid_fit,
               "Move a query by its own pixel's flow, not by the rigid motion fitted to the surface around it (the flow "
               "cue's step 11., tracker/flow_cue.h; its ablation on the same weights)");
  app.add_option("--confirm-after", args->options.flow_cue_options.confirm_after_held,
                 "A query held this many steps in a row moves by the flow cue only when the next step confirms the "
                 "move (tracker/flow_cue.h; 0 turns it off, the ablation on the same weights)")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str();
  app.add_option("--flow-preset", args->flow_preset,
                 "The flow cue's DIS parameters: auto (fine on frames of at most 100,000 pixels, medium-full above), "
                 "fine, medium-full, medium, fast or ultrafast (baselines/dense_flow.h; medium is the cue before the "
                 "fourteenth session; on long 960 x 540 videos medium takes about 40% of medium-full's flow time)")
      ->capture_default_str();
  app.add_option("--flow-upscale", args->options.flow_cue_options.small_frame_upscale,
                 "The flow cue's DIS runs on frames of at most 100,000 pixels upscaled by this factor (bicubic; the flow "
                 "brought back to the frame's size), which resolves finer motion; 1, the default, computes it on the "
                 "frames themselves (baselines/dense_flow.h DisFlow; models/cpu/README.md: 2 lifts moving points, for "
                 "about 1.5 times the time)")
      ->check(CLI::Range(1.0, 4.0))
      ->capture_default_str();
  app.add_option("--flow-variational", args->options.flow_cue_options.small_frame_variational_iterations,
                 "Variational refinement iterations of the flow cue's DIS on frames of at most 100,000 pixels (0, the "
                 "default: none, which keeps a small moving object's flow its own; -1: the preset's, 5, the cue before "
                 "the eighteenth session; larger frames keep the preset's)")
      ->check(CLI::Range(-1, 1000))
      ->capture_default_str();
  app.add_option("--flow-gradient", args->options.flow_cue_options.dis_gradient_iterations,
                 "Gradient descent iterations of the flow cue's DIS patch search (-1: the preset's, 25)")
      ->check(CLI::Range(-1, 1000))
      ->capture_default_str();
  app.add_option("--device", args->options.device, "cpu, or cuda (a LibTorch build with CUDA and a visible GPU)")
      ->check(CLI::IsMember({"cpu", "cuda"}))
      ->capture_default_str();
  app.add_option("--points", args->options.num_points, "Points per frame (default: the config's)");
  app.add_option("--refine-iterations", args->options.refine_iterations,
                 "Passes of the query pipeline per frame, each from the previous pass's motion (default: the config's "
                 "refine_iterations)")
      ->check(CLI::Range(1, 8));
  app.callback([args] { RunTrack(*args); });
}

}  // namespace

LT3D_REGISTER_COMMAND("track", "Track a video's queries in 3D with the trained tracker", 95, SetupTrack);

}  // namespace lt3d::cli

#endif  // LT3D_HAVE_TRACKER
