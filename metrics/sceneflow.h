// Scene-flow metrics (spec/metrics.md section 5, PointPWC / HPLFlowNet `evaluation_utils.py`):
// EPE3D, Acc3DS, Acc3DR, Outliers3D, and the 2D EPE2D / Acc2D of the flow projected to the image.
//
// Conventions: clouds as loaded by PointPWC (x and z flipped from the stored files, z > 0), metres.
// The 2D projection is u = (X*f + cx*Z)/Z, v = (Y*f + cy*Z)/Z with f = -focal (the flip); the sign
// of f does not change any 2D error. A NaN prediction fails the accuracy tests and counts as an
// outlier; the EPEs are then NaN. One sample per call; videos/samples are averaged with
// MeanOverSamples (aggregate.h).
#pragma once

#include <nlohmann/json.hpp>

#include "metrics/common.h"

namespace lt3d::metrics {

struct SceneFlowOptions {
  double focal = 1050;
  double cx = 479.5;
  double cy = 269.5;

  void Validate() const;
};

template <typename Real>
struct SceneFlowInput {
  int num_points = 0;
  const Real* pc1 = nullptr;        // [n][3]
  const Real* flow_gt = nullptr;    // [n][3]
  const Real* flow_pred = nullptr;  // [n][3]
};

struct SceneFlowResult {
  double epe3d = NaN();
  double acc3d_strict = NaN();
  double acc3d_relax = NaN();
  double outliers3d = NaN();
  double epe2d = NaN();
  double acc2d = NaN();

  // Reference names: EPE3D, Acc3DS, Acc3DR, Outliers3D, EPE2D, Acc2D.
  MetricMap Values() const;
  nlohmann::json ToJson() const;
};

template <typename Real>
SceneFlowResult ComputeSceneFlow(const SceneFlowInput<Real>& input,
                                 const SceneFlowOptions& options);

}  // namespace lt3d::metrics
