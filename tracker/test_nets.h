// Small networks and clouds shared by the tracker's tests (LibTorch; tests only).
#pragma once

#include <cstdint>

#include <torch/torch.h>

#include "tracker/config.h"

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

}  // namespace lt3d::tracker::test
