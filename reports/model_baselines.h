// The baselines built on the 3D tracker (tracker/), which baselines/ cannot depend on: this layer
// sits above both and adds them to the baseline registry (baselines/registry.h).
//
//   chain-model  the tracker's stage-1 scene-flow network chained frame to frame, without memory
//                or motion prior (the paper's "scene flow chaining" row; tracker::TrackOptions
//                chain). Checkpoint: BaselineOptions::checkpoint, default the shipped
//                models/cpu/sceneflow.pt (its config.json is read from the same folder).
//                Queries are the GT queries; the network predicts no occlusion in this mode, so
//                every point is reported visible.
#pragma once

#include <filesystem>

namespace lt3d::reports {

// The stage-1 checkpoint chain-model uses when none is given: sceneflow.pt beside the tracker's
// shipped track.pt (tracker::DefaultCheckpoint()). Empty in builds without the tracker.
std::filesystem::path DefaultChainModelCheckpoint();

// Registers chain-model: runnable in builds with the tracker (LibTorch), else listed with the
// reason "chain-model needs a LibTorch build (...)". Idempotent; call before listing or running
// baselines.
void RegisterModelBaselines();

}  // namespace lt3d::reports
