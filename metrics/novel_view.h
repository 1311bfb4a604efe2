// Novel-view analysis (spec/metrics.md section 6; the seed paper's "rotate the camera around the
// z-axis" table): 3D tracks seen from cameras rotated about a world axis, scored by 2D delta_avg.
//
// For each angle, frame t's new camera has the original intrinsics, its centre is frame t's
// original centre rotated by the angle about `up_in_world` through the look-at point, and it looks
// at that point with `up_in_world` up (core LookAtCamFromWorld). GT and predicted world-frame xyz
// are projected into it; pts_within is measured in 256x256 units (x * 256/W, y * 256/H) over the
// query-mode mask AND valid AND visible in the original view. A point whose GT or prediction is
// behind the new camera (z <= 0), or NaN, is a miss.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "core/geometry.h"
#include "core/tracks.h"
#include "metrics/common.h"

namespace lt3d::metrics {

struct NovelViewOptions {
  std::vector<double> angles_deg = {0, 15, 30, 45, 60, 75, 90};
  Eigen::Vector3d look_at_in_world = Eigen::Vector3d::Zero();
  Eigen::Vector3d up_in_world = Eigen::Vector3d::UnitZ();
  QueryMode query_mode = QueryMode::kFirst;

  void Validate() const;
};

struct NovelViewAngleResult {
  double angle_deg = 0;
  int64_t visible = 0;  // scored points (the denominator)
  std::array<int64_t, kNumThresholds> within{};
  std::array<double, kNumThresholds> pts_within{};
  double delta_avg = NaN();
};

struct NovelViewResult {
  std::vector<NovelViewAngleResult> angles;

  // delta_avg_<a>deg and pts_within_<x>_<a>deg for each angle a (rounded to an integer).
  MetricMap Values() const;
  nlohmann::json ToJson() const;
};

// Frame camera `original` moved to the rotated position, looking at `look_at_in_world`. Throws
// InvalidArgument when the view direction is parallel to the up axis.
Camera RotatedLookAtCamera(const Camera& original,
                           double angle_rad,
                           const Eigen::Vector3d& look_at_in_world,
                           const Eigen::Vector3d& up_in_world);

// `cameras`: one per frame, or one for every frame (static camera). GT supplies occluded, valid
// and query_frame; xyz of both in the world frame.
NovelViewResult ComputeNovelView(const TrackSet& gt,
                                 const TrackSet& pred,
                                 const std::vector<Camera>& cameras,
                                 const NovelViewOptions& options);

}  // namespace lt3d::metrics
