// A small hand-made scene for the loaders' format tests: per-frame intrinsics and camera poses
// with rotation and translation, and world points moving at constant velocities. The loader tests
// write it into a dataset's files by hand, from spec/formats.md (OpenCV's codecs for the images,
// core/npz for the container), never with synth/'s writers, so that a frame convention
// (cam_from_world against its inverse, camera against world frame) is not made the same way on
// both sides; the answers are computed here from the definitions of formats.md section 0.
#pragma once

#include <cmath>
#include <vector>

#include <Eigen/Geometry>

#include "core/geometry.h"

namespace lt3d::test {

struct HandmadeScene {
  static constexpr int kFrames = 3;
  static constexpr int kTracks = 4;
  static constexpr int kWidth = 32;
  static constexpr int kHeight = 24;

  // Frame t: fx = 40 + t, fy = 42 + t, cx = 15.5, cy = 11.5.
  static Intrinsics K(int t) { return Intrinsics{40.0 + t, 42.0 + t, 15.5, 11.5, kWidth, kHeight}; }

  // Rotation of 0.25 + 0.1 t rad about a tilted axis, translation that changes each frame.
  static Rigid3 CamFromWorld(int t) {
    const Eigen::Vector3d axis = Eigen::Vector3d(0.3, 1.0, 0.2).normalized();
    return Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(0.25 + 0.1 * t, axis)),
                  Eigen::Vector3d(0.1 * t - 0.3, -0.2 + 0.05 * t, 0.4 + 0.05 * t));
  }

  // Track i at frame t, world frame: in front of every camera, moving by a few cm a frame.
  static Eigen::Vector3d PointInWorld(int i, int t) {
    const Eigen::Vector3d start(-0.9 + 0.25 * i, -0.1 + 0.08 * i, 2.0 + 0.2 * i);
    const Eigen::Vector3d velocity(0.02 * (i % 2 == 0 ? 1 : -1), 0.03, -0.01 * i);
    return start + velocity * t;
  }

  static Eigen::Vector3d PointInCam(int i, int t) { return CamFromWorld(t) * PointInWorld(i, t); }

  // u = fx X / Z + cx, v = fy Y / Z + cy (OpenCV pixels, top-left pixel centre at (0, 0)).
  static Eigen::Vector2d Pixel(int i, int t) {
    const Eigen::Vector3d x = PointInCam(i, t);
    const Intrinsics k = K(t);
    return {k.fx * x.x() / x.z() + k.cx, k.fy * x.y() / x.z() + k.cy};
  }

  // The pixel a loader that took cam_from_world for world_from_cam would compute.
  static Eigen::Vector2d PixelWithInvertedPose(int i, int t) {
    const Eigen::Vector3d x = CamFromWorld(t).Inverse() * PointInWorld(i, t);
    const Intrinsics k = K(t);
    return {k.fx * x.x() / x.z() + k.cx, k.fy * x.y() / x.z() + k.cy};
  }
};

}  // namespace lt3d::test
