// Small networks and clouds shared by the tracker's tests (LibTorch; tests only).
#pragma once

#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <torch/torch.h>

#include "core/atomic_file.h"
#include "tracker/config.h"
#include "tracker/internal.h"
#include "tracker/tracker.h"

namespace lt3d::tracker::test {

// A config small enough for a unit test: 3 levels of 8-32 channels, k = 8, 16-d queries.
inline TrackerConfig SmallConfig() {
  TrackerConfig config;
  config.num_points = 300;
  config.voxel_base = 0.15;
  config.channels = {8, 16, 32};
  config.k = 8;
  config.query_dim = 16;
  config.cost_dim = 8;
  config.pcf_heads = 2;
  return config;
}

// n points uniform in [-1, 1]^3, from the global generator seeded with `seed`.
inline torch::Tensor Cloud(int n, uint64_t seed) {
  torch::manual_seed(seed);
  return torch::rand({n, 3}) * 2.0 - 1.0;
}

// Training options of a few seconds: a 2-level net on 200 points of 48x48 scenes, no validation,
// a log entry every step, no intermediate checkpoint.
inline TrainOptions TinyOptions(const std::filesystem::path& dir, const std::string& stage, int steps) {
  TrainOptions options;
  options.stage = stage;
  options.out_dir = dir;
  options.steps = steps;
  options.val_scenes = 0;
  options.log_every = 1;
  options.checkpoint_every = 1000;
  TrackerConfig& c = options.config;
  c.num_points = 200;
  c.voxel_base = 0.3;
  c.channels = {8, 16};
  c.k = 6;
  c.query_dim = 16;
  c.cost_dim = 8;
  c.pcf_heads = 2;
  c.train_width = 48;
  c.train_height = 48;
  c.clip_frames = 3;
  c.train_queries = 12;
  c.sceneflow_points = 24;
  c.samples_per_scene = 2;
  return options;
}

// A path under the temporary folder, unique to this process, removed if it exists.
inline std::filesystem::path Scratch(const std::string& name) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("lt3d_train_test_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  return dir;
}

// The parameters of a checkpoint written by Train().
inline std::vector<torch::Tensor> Weights(const std::filesystem::path& checkpoint) {
  TrackerNet net(ReadFolderConfig(checkpoint.parent_path()));
  LoadModule(net, checkpoint);
  return net->parameters();
}

inline nlohmann::json ReadJson(const std::filesystem::path& path) { return nlohmann::json::parse(ReadFileBytes(path)); }

}  // namespace lt3d::tracker::test
