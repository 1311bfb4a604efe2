// `lt3d train --stage sceneflow|track --config cpu|paper|FILE.json --out DIR [--resume]
// [--steps N] [--seed S] [--dist-timeout S]`: trains one stage of the 3D tracker on synthetic
// scenes (tracker/); data-parallel over the processes that torchrun-style variables or srun
// describe (tracker/distributed.h). Compiled only into builds with the tracker (LibTorch).
#ifdef LT3D_HAVE_TRACKER

#include <cstdio>
#include <memory>

#include "apps/commands.h"
#include "tracker/tracker.h"

namespace lt3d::cli {
namespace {

struct TrainArgs {
  tracker::TrainOptions options;
  std::string config = "cpu";
};

void RunTrain(TrainArgs& args) {
  args.options.config = tracker::TrackerConfig::Load(args.config);
  args.options.distributed = tracker::ReadDistributedEnv();
  const tracker::TrainSummary summary = tracker::Train(args.options);
  if (summary.rank != 0) return;
  std::printf("%s: %d steps in %.0f s, last loss %.4f, validation error %.4f m\n", summary.checkpoint.string().c_str(),
              summary.steps, summary.seconds, summary.last_loss, summary.val_error_m);
}

void SetupTrain(CLI::App& app) {
  auto args = std::make_shared<TrainArgs>();
  app.add_option("--stage", args->options.stage, "sceneflow (stage 1) or track (stage 2)")
      ->check(CLI::IsMember({"sceneflow", "track"}))
      ->capture_default_str();
  app.add_option("--config", args->config, "cpu, paper or a config JSON file (stage 1; stage 2 reads DIR/config.json)")
      ->capture_default_str();
  app.add_option("--out", args->options.out_dir, "Checkpoint folder")->required();
  app.add_option("--init", args->options.init,
                 "Stage track: the stage-1 checkpoint to start from (default OUT/sceneflow.pt); ablations go to a new --out")
      ->check(CLI::ExistingFile);
  app.add_flag("--resume", args->options.resume, "Continue from DIR/<stage>.pt and its optimiser state");
  app.add_option("--steps", args->options.steps, "Optimiser steps (default: the config's)");
  app.add_option("--device", args->options.device, "cpu, or cuda (a LibTorch build with CUDA and a visible GPU)")
      ->check(CLI::IsMember({"cpu", "cuda"}))
      ->capture_default_str();
  app.add_option("--dist-timeout", args->options.dist_timeout_s,
                 "Distributed training: seconds a rank waits for the others (rendezvous, each collective) before "
                 "it fails")
      ->capture_default_str();
  app.add_option("--seed", args->options.seed, "Initialisation and data seed")->capture_default_str();
  app.add_option("--val-scenes", args->options.val_scenes, "Validation scenes at the end")->capture_default_str();
  app.add_option("--log-every", args->options.log_every, "Steps per progress line")->capture_default_str();
  app.add_option("--scene-pool", args->options.scene_pool,
                 "Train on the first N scenes only (a diagnostic of fitting vs generalising; 0 = a new scene every "
                 "samples_per_scene samples)")
      ->capture_default_str();
  app.add_flag("--single-appearance", args->options.ablations.single_appearance, "Ablation: only the current appearance");
  app.add_flag("--no-motion-prior", args->options.ablations.no_motion_prior, "Ablation: no motion prior");
  app.add_flag("--no-smooth", args->options.ablations.no_smoothness, "Ablation: no smoothness loss");
  app.add_flag("--no-static-gate", args->options.ablations.no_static_gate,
               "Ablation (beyond the paper): no static gate in stage 2 (models/cpu/README.md)");
  app.add_flag("--full-decoding", args->options.ablations.full_decoding, "Decode every point (no selective decoding)");
  app.callback([args] { RunTrain(*args); });
}

}  // namespace

LT3D_REGISTER_COMMAND("train", "Train the 3D tracker (stage sceneflow, then track) on synthetic scenes", 90, SetupTrain);

}  // namespace lt3d::cli

#endif  // LT3D_HAVE_TRACKER
