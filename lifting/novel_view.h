// Novel-view cameras for the seed paper's "rotate the camera around the z-axis" analysis
// (metrics.md section 6).
//
// For an angle theta the new camera keeps the original intrinsics; its centre is the original
// centre rotated by theta about the axis line through the look-at point (right-hand rule: counter-
// clockwise seen from the tip of the axis), and it looks at the look-at point with the axis as the
// image's up direction. So at theta = 0 the result equals the original camera whenever that camera
// itself looks at the look-at point with the same up (as LookAtCamFromWorld builds it). Angles are
// given in degrees because the paper's table is; everything else is radians and metres.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/geometry.h"

namespace lt3d {

struct NovelViewOptions {
  std::vector<double> angles_deg = {0, 15, 30, 45, 60, 75, 90};
  // Rotation axis and up direction of the new cameras (any non-zero length).
  Eigen::Vector3d axis_in_world = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d look_at_in_world = Eigen::Vector3d::Zero();

  // Empty when valid, else what is wrong.
  std::string Validate() const;
};

// One camera per angle, in the order of options.angles_deg. Throws InvalidArgument for invalid
// options, or when a new camera would look along the axis (its centre on the axis line through the
// look-at point), where "up" is undefined.
std::vector<Camera> NovelViewCameras(const Camera& original, const NovelViewOptions& options);

// For a moving camera: result[a][t] is frame t's camera rotated by angles_deg[a].
std::vector<std::vector<Camera>> NovelViewCamerasPerFrame(const std::vector<Camera>& cams,
                                                          const NovelViewOptions& options);

}  // namespace lt3d
