// `lt3d reproduce`: the README's main job.
#include <cstdio>

#include "apps/commands.h"
#include "core/error.h"
#include "reports/reproduce.h"

namespace lt3d::cli {
namespace {

void SetupReproduce(CLI::App& app) {
  auto options = std::make_shared<reports::ReproduceOptions>();
  auto out = std::make_shared<std::string>("results");
  app.add_option("--out", *out, "Output folder (data cache, results, report)")->capture_default_str();
  app.add_option("--suite", options->suites,
                 "Data: synthetic, and/or real datasets under the data root that take their role's tables: kubric "
                 "(validation split), pointodyssey (test split), tapvid3d (the TAPVid-3D table), lsfodyssey (its test split: the 3D "
                 "LSFOdyssey table)")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--tapvid3d-split", options->tapvid3d_split, "--suite tapvid3d: minival or full_eval")
      ->capture_default_str();
  app.add_option("--tapvid3d-scaling", options->tapvid3d_scaling,
                 "Scaling of predictions in the TAPVid-3D metrics: median (official), none, mean, per_trajectory, "
                 "median_on_queries, reproduce_2d")
      ->capture_default_str();
  app.add_option("--depth", options->depth_dir,
                 "--suite tapvid3d: depth per video, <source>/<video>.npy (or .npz, key depth) of (T,H,W) metres, for "
                 "the methods that need depth");
  app.add_option("--root", options->data_root, "Data root of the real datasets (default $LT3D_DATA_ROOT, else ~/lt3d_data)");
  app.add_flag("--quick", options->quick, "Reduced suite for CI (a few minutes)");
  app.add_flag("--force", options->force, "Recompute cached outputs");
  app.add_option("--kubric-videos", options->suite.kubric_videos, "Synthetic Kubric test videos")
      ->capture_default_str();
  app.add_option("--odyssey-videos", options->suite.odyssey_videos, "Synthetic long videos")
      ->capture_default_str();
  app.add_option("--odyssey-frames", options->suite.odyssey_frames, "Frames per long video")
      ->capture_default_str();
  app.add_option("--flyingthings-scenes", options->suite.flyingthings_scenes, "Synthetic scene-flow scenes")
      ->capture_default_str();
  app.add_option("--trackers-2d", options->trackers_2d, "2D trackers lifted to 3D")->delimiter(',')->capture_default_str();
  app.add_option("--interps", options->interps, "Depth sampling of 2D tracks")->delimiter(',')->capture_default_str();
  app.add_option("--methods-3d", options->methods_3d, "3D methods")->delimiter(',')->capture_default_str();
  auto external = std::make_shared<std::vector<std::string>>();
  app.add_option("--external", *external,
                 "External 2D predictions, lifted like the 2D trackers: NAME=DIR[:pixel|raster|normalized], DIR holding "
                 "<video>.npz or <video>.h5 per video (tapir, cotracker, pips fill the paper's rows); repeatable");
  auto external_3d = std::make_shared<std::vector<std::string>>();
  app.add_option("--external-3d", *external_3d,
                 "External 3D predictions, scored without lifting: NAME=DIR[:camera|world], DIR holding <video>.npz "
                 "(TAPVid-3D layout: tracks_XYZ (T,N,3), visibility (T,N); camera frame by default) or <video>.h5 per "
                 "video (spatialtracker, delta, tapip3d, scenetracker, cotracker3 fill their rows; docs/external.md); "
                 "repeatable");
  app.add_option("--checkpoint", options->checkpoint, "Tracker checkpoint (default: the shipped models/cpu/track.pt)");
  app.add_flag("--retrain", options->retrain, "Retrain the cpu tracker model into OUT/model and use it");
  app.add_flag("--no-tracker{false}", options->run_tracker,
               "Leave out the 3D tracker, its stage 1 (chained and per pair) and its ablations");
  app.add_option("--ablations", options->ablations_dir,
                 "Folder of the ablation checkpoints (default: ablations/ beside the checkpoint)");
  app.add_flag("--sceneflow", options->run_sceneflow, "Also fit NSFP/FastNSF to the flyingthings pairs (slow on CPU)");
  app.add_option("--sceneflow-estimators", options->sceneflow_estimators, "Neural scene-flow estimators")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--sceneflow-iterations", options->sceneflow_iterations, "Iterations per pair (quick: at most 100)")
      ->capture_default_str();
  app.add_option("--bootstrap", options->bootstrap_resamples, "Bootstrap resamples for the 95% intervals")
      ->capture_default_str();
  app.add_option("--seed", options->seed, "Seed of the bootstrap")->capture_default_str();
  auto shard = std::make_shared<std::string>();
  app.add_option("--shard", *shard,
                 "Run shard K of N (K/N, 0 <= K < N, or auto: a Slurm job array's task) of the (method, video) jobs "
                 "into --out, a folder the shards share; scores nothing (then --merge)");
  auto merge = std::make_shared<bool>(false);
  app.add_flag("--merge", *merge,
               "Score the shards' jobs in --out and write the results, tables and report (fails naming the missing "
               "jobs and their shards)");
  app.callback([options, out, external, external_3d, shard, merge]() {
    options->out_dir = *out;
    for (const auto& text : *external) options->external.push_back(reports::ExternalPredictions::Parse(text));
    for (const auto& text : *external_3d) {
      options->external_3d.push_back(reports::External3dPredictions::Parse(text));
    }
    if (!shard->empty() && *merge) throw InvalidArgument("reproduce: give --shard K/N or --merge, not both");
    if (!shard->empty()) {
      const auto result = reports::RunReproduceShard(*options, reports::ShardSpec::Parse(*shard));
      std::printf("%s", result.Summary().c_str());
      return;
    }
    const auto result = *merge ? reports::MergeReproduce(*options) : reports::RunReproduce(*options);
    std::printf("%s", result.Summary().c_str());
  });
}

}  // namespace

LT3D_REGISTER_COMMAND("reproduce", "Run the benchmark end to end (the README's main job)", 0, SetupReproduce);

}  // namespace lt3d::cli
