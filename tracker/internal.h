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

// config.json of a checkpoint folder.
TrackerConfig ReadFolderConfig(const std::filesystem::path& dir);

// torch::save / torch::load through a temporary file, with errors naming the file.
void SaveModule(const TrackerNet& net, const std::filesystem::path& path);
void LoadModule(TrackerNet& net, const std::filesystem::path& path);

}  // namespace lt3d::tracker
