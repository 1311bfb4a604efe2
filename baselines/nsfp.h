// Neural Scene Flow Prior (Li et al. 2021) as a SceneFlowEstimator: per pair, a forward MLP f and a
// backward MLP g (xyz -> 8 x (128, ReLU) -> 3, PyTorch's default Linear initialisation) are fitted
// from scratch by Adam to
//   loss = Chamfer(pc1 + f(pc1), pc2) + Chamfer(y + g(y), pc1),  y = pc1 + f(pc1),
// where Chamfer(a, b) is the mean over a of the squared distance to the nearest b point plus the
// mean over b of that to the nearest a point, each squared distance zeroed at or above
// truncate_sq_m (so outliers and occluded points do not pull). The flow of the lowest loss is
// kept. Options, stopping and determinism: baselines/neural_flow.h. Needs LibTorch.
#pragma once

#include <cstdint>
#include <string>

#include "baselines/neural_flow.h"
#include "baselines/scene_flow.h"

namespace lt3d {

class NsfpSceneFlow : public NeuralSceneFlow {
 public:
  // InvalidArgument for invalid options.
  explicit NsfpSceneFlow(NeuralFlowOptions options = {});
  std::string Name() const override { return "nsfp"; }
  PointMatrix Fit(const PointMatrix& pc1,
                  const PointMatrix& pc2,
                  uint64_t pair_key,
                  NeuralFlowStats* stats) const override;

 private:
  NeuralFlowOptions options_;
};

}  // namespace lt3d
