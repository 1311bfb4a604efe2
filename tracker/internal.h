// Helpers shared by the tracker's training and inference code (LibTorch; tracker/ only).
#pragma once

#include <filesystem>
#include <string>

#include <torch/torch.h>

#include "tracker/model.h"
#include "tracker/tracker.h"

namespace lt3d::tracker {

// A [N,3] float tensor copy of an Eigen point matrix.
torch::Tensor ToTensor(const PointMatrix& points);

// The device training and inference run on: "cpu" or "cuda" (InvalidArgument when this LibTorch
// build has no CUDA or no GPU is visible, or for any other name).
torch::Device PickDevice(const std::string& name);

// Prepares the calling thread for LibTorch work on the CPU: OpenBLAS on this thread
// (SingleThreadedBlas), `threads` intra-op threads (0: leave the count as it is), and denormal
// floats flushed to zero (the setting is per thread). Measured: without the flush, stage-1 training
// slowed from 1.2 to 0.33 samples/s over its first thousand steps as values drifted into the
// denormal range; flushed, the same run gave the same logged losses at 1.1-1.25 samples/s.
void SetUpCpuThread(int threads);

// config.json of a checkpoint folder.
TrackerConfig ReadFolderConfig(const std::filesystem::path& dir);

// torch::save / torch::load through a temporary file, with errors naming the file.
void SaveModule(const TrackerNet& net, const std::filesystem::path& path);
// allow_missing_gate: a checkpoint written without the static gate (a stage-1 checkpoint, or one
// trained before the gate existed) loads into a net that has one, whose gate keeps its initial
// weights; for stage-2 initialisation and chaining, which never use the gate.
void LoadModule(TrackerNet& net, const std::filesystem::path& path, bool allow_missing_gate = false);

}  // namespace lt3d::tracker
