#include "lifting/novel_view.h"

#include <cmath>

#include <fmt/format.h>
#include <Eigen/Geometry>

#include "core/error.h"

namespace lt3d {

std::string NovelViewOptions::Validate() const {
  if (!axis_in_world.allFinite() || axis_in_world.norm() < 1e-12) {
    return "axis_in_world must be finite and non-zero";
  }
  if (!look_at_in_world.allFinite()) return "look_at_in_world must be finite";
  for (double angle : angles_deg) {
    if (!std::isfinite(angle)) return fmt::format("angle {} deg is not finite", angle);
  }
  return "";
}

std::vector<Camera> NovelViewCameras(const Camera& original, const NovelViewOptions& options) {
  const std::string why = options.Validate();
  LT3D_CHECK_INPUT(why.empty(), InvalidArgument, "novel view options: {}", why);
  const Eigen::Vector3d axis = options.axis_in_world.normalized();
  const Eigen::Vector3d& look_at = options.look_at_in_world;
  const Eigen::Vector3d centre_from_look_at = original.CentreInWorld() - look_at;
  // The rotation keeps the angle between the view direction and the axis, so one check covers
  // every angle. Relative tolerance: LookAtCamFromWorld needs a usable cross product.
  LT3D_CHECK_INPUT(centre_from_look_at.cross(axis).norm() > 1e-9 * centre_from_look_at.norm(),
                   InvalidArgument,
                   "novel view: the camera centre lies on the rotation axis through the look-at "
                   "point, so the view direction is parallel to the up axis");
  std::vector<Camera> cams;
  cams.reserve(options.angles_deg.size());
  for (double angle_deg : options.angles_deg) {
    const Eigen::AngleAxisd rotation(angle_deg * M_PI / 180.0, axis);
    const Eigen::Vector3d centre_in_world = look_at + rotation * centre_from_look_at;
    Camera cam;
    cam.intrinsics = original.intrinsics;
    cam.cam_from_world = LookAtCamFromWorld(centre_in_world, look_at, axis);
    cams.push_back(cam);
  }
  return cams;
}

std::vector<std::vector<Camera>> NovelViewCamerasPerFrame(const std::vector<Camera>& cams,
                                                          const NovelViewOptions& options) {
  std::vector<std::vector<Camera>> per_angle(options.angles_deg.size(),
                                             std::vector<Camera>(cams.size()));
  for (size_t t = 0; t < cams.size(); ++t) {
    const std::vector<Camera> rotated = NovelViewCameras(cams[t], options);
    for (size_t a = 0; a < rotated.size(); ++a) per_angle[a][t] = rotated[a];
  }
  return per_angle;
}

}  // namespace lt3d
