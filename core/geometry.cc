#include "core/geometry.h"

#include <string>

#include <fmt/format.h>

#include "core/error.h"

namespace lt3d {

Intrinsics Intrinsics::FromMatrix(const Eigen::Matrix3d& K, int width, int height) {
  Intrinsics in;
  in.fx = K(0, 0);
  in.fy = K(1, 1);
  in.cx = K(0, 2);
  in.cy = K(1, 2);
  in.width = width;
  in.height = height;
  return in;
}

Eigen::Matrix3d Intrinsics::Matrix() const {
  Eigen::Matrix3d K;
  K << fx, 0, cx, 0, fy, cy, 0, 0, 1;
  return K;
}

std::string Intrinsics::Validate() const {
  if (!(std::isfinite(fx) && std::isfinite(fy) && fx > 0 && fy > 0)) {
    return fmt::format("focal lengths must be finite and positive (fx={}, fy={})", fx, fy);
  }
  if (!(std::isfinite(cx) && std::isfinite(cy))) return "principal point must be finite";
  if (width <= 0 || height <= 0) {
    return fmt::format("image size must be positive ({}x{})", width, height);
  }
  return "";
}

Intrinsics Intrinsics::Scaled(double sx, double sy) const {
  // Pixel centres move with the OpenCV convention: u' = (u + 0.5) * s - 0.5.
  Intrinsics out = *this;
  out.fx = fx * sx;
  out.fy = fy * sy;
  out.cx = (cx + 0.5) * sx - 0.5;
  out.cy = (cy + 0.5) * sy - 0.5;
  out.width = static_cast<int>(std::lround(width * sx));
  out.height = static_cast<int>(std::lround(height * sy));
  return out;
}

Rigid3 Rigid3::FromMatrix(const Eigen::Matrix4d& m) {
  Eigen::Matrix3d r = m.topLeftCorner<3, 3>();
  return Rigid3(Eigen::Quaterniond(r), m.topRightCorner<3, 1>());
}

Eigen::Matrix4d Rigid3::Matrix() const {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = rotation.toRotationMatrix();
  m.topRightCorner<3, 1>() = translation;
  return m;
}

Rigid3 Rigid3::Inverse() const {
  Eigen::Quaterniond inv = rotation.conjugate();
  return Rigid3(inv, -(inv * translation));
}

Rigid3 LookAtCamFromWorld(const Eigen::Vector3d& centre_in_world,
                          const Eigen::Vector3d& target_in_world,
                          const Eigen::Vector3d& up_in_world) {
  Eigen::Vector3d z = (target_in_world - centre_in_world).normalized();
  Eigen::Vector3d x = z.cross(up_in_world);
  LT3D_ASSERT_MSG(x.norm() > 1e-9, "look-at direction is parallel to the up axis");
  x.normalize();
  Eigen::Vector3d y = z.cross(x);  // points down in the image
  Eigen::Matrix3d world_from_cam_rot;
  world_from_cam_rot.col(0) = x;
  world_from_cam_rot.col(1) = y;
  world_from_cam_rot.col(2) = z;
  Rigid3 world_from_cam(Eigen::Quaterniond(world_from_cam_rot), centre_in_world);
  return world_from_cam.Inverse();
}

}  // namespace lt3d
