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

// The device training and inference run on: CUDA when LibTorch has it, else the CPU.
torch::Device PickDevice();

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
void LoadModule(TrackerNet& net, const std::filesystem::path& path);

}  // namespace lt3d::tracker
