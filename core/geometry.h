// Camera geometry with frame-explicit names (formats.md section 0): OpenCV pinhole cameras
// (x right, y down, z forward), pixel centre of the top-left pixel at (0, 0), metres.
// A pose `b_from_a` maps points expressed in frame a to frame b: x_in_b = b_from_a * x_in_a.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace lt3d {

struct Intrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  int width = 0, height = 0;

  static Intrinsics FromMatrix(const Eigen::Matrix3d& K, int width, int height);
  Eigen::Matrix3d Matrix() const;
  // Returns an empty string when valid, else what is wrong (zero focal length, no size...).
  std::string Validate() const;
  // Intrinsics of the same camera after resizing the image by (sx, sy).
  Intrinsics Scaled(double sx, double sy) const;

  Eigen::Vector2d Project(const Eigen::Vector3d& x_in_cam) const {
    return {fx * x_in_cam.x() / x_in_cam.z() + cx, fy * x_in_cam.y() / x_in_cam.z() + cy};
  }
  // The camera-frame point at planar depth z seen at pixel (u, v).
  Eigen::Vector3d Unproject(double u, double v, double z) const {
    return {(u - cx) / fx * z, (v - cy) / fy * z, z};
  }
  bool InImage(double u, double v) const {
    return u >= -0.5 && v >= -0.5 && u < width - 0.5 && v < height - 0.5;
  }
};

// A rigid transform b_from_a: rotation then translation.
struct Rigid3 {
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  Rigid3() = default;
  Rigid3(const Eigen::Quaterniond& r, const Eigen::Vector3d& t) : rotation(r.normalized()), translation(t) {}
  static Rigid3 FromMatrix(const Eigen::Matrix4d& m);
  Eigen::Matrix4d Matrix() const;
  Rigid3 Inverse() const;
  Eigen::Vector3d operator*(const Eigen::Vector3d& x) const { return rotation * x + translation; }
  Rigid3 operator*(const Rigid3& other) const {
    return Rigid3(rotation * other.rotation, rotation * other.translation + translation);
  }
};

// One frame's camera: intrinsics plus the world -> camera pose.
struct Camera {
  Intrinsics intrinsics;
  Rigid3 cam_from_world;

  Rigid3 WorldFromCam() const { return cam_from_world.Inverse(); }
  Eigen::Vector3d CentreInWorld() const { return WorldFromCam().translation; }
};

// A camera looking from `centre_in_world` at `target_in_world`, with `up_in_world` pointing up
// in the image (so image y, which points down, is -up).
Rigid3 LookAtCamFromWorld(const Eigen::Vector3d& centre_in_world,
                          const Eigen::Vector3d& target_in_world,
                          const Eigen::Vector3d& up_in_world);

}  // namespace lt3d
