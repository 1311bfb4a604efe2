#include "core/geometry.h"

#include <random>

#include <catch2/catch.hpp>

#include "core/tracks.h"

namespace lt3d {
namespace {

TEST_CASE("intrinsics round trip through the 3x3 matrix and project/unproject") {
  Intrinsics in{500, 480, 320.5, 240.25, 640, 480};
  Intrinsics back = Intrinsics::FromMatrix(in.Matrix(), 640, 480);
  CHECK(back.fx == in.fx);
  CHECK(back.cy == in.cy);
  CHECK(in.Validate().empty());
  Eigen::Vector3d x = in.Unproject(100.0, 50.0, 3.0);
  Eigen::Vector2d uv = in.Project(x);
  CHECK(uv.x() == Approx(100.0));
  CHECK(uv.y() == Approx(50.0));
  Intrinsics zero = in;
  zero.fx = 0;
  CHECK_FALSE(zero.Validate().empty());
}

TEST_CASE("rigid transforms compose and invert") {
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0, 1);
  for (int k = 0; k < 50; ++k) {
    Rigid3 b_from_a(Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)), {n(rng), n(rng), n(rng)});
    Eigen::Vector3d x_in_a(n(rng), n(rng), n(rng));
    Eigen::Vector3d x_in_b = b_from_a * x_in_a;
    CHECK((b_from_a.Inverse() * x_in_b - x_in_a).norm() < 1e-9);
    Rigid3 m = Rigid3::FromMatrix(b_from_a.Matrix());
    CHECK((m * x_in_a - x_in_b).norm() < 1e-9);
  }
}

TEST_CASE("look-at cameras see their target on the optical axis with up pointing up") {
  Eigen::Vector3d centre(3, -4, 2), target(0, 0, 0.5), up(0, 0, 1);
  Rigid3 cam_from_world = LookAtCamFromWorld(centre, target, up);
  Eigen::Vector3d t_in_cam = cam_from_world * target;
  CHECK(std::abs(t_in_cam.x()) < 1e-9);
  CHECK(std::abs(t_in_cam.y()) < 1e-9);
  CHECK(t_in_cam.z() > 0);
  Eigen::Vector3d above_in_cam = cam_from_world * (target + up);
  CHECK(above_in_cam.y() < 0);  // image y points down
}

TEST_CASE("track windows re-choose queries outside the window") {
  TrackSet tracks(2, 5);
  tracks.query_frame = {0, 3};
  for (int t = 0; t < 5; ++t) tracks.occluded[tracks.Index(0, t)] = t < 2;
  TrackSet w = tracks.Window(1, 4);
  CHECK(w.num_frames == 3);
  CHECK(w.query_frame[0] == 1);  // first visible frame 2 -> index 1 in the window
  CHECK(w.Validate().empty());
}

}  // namespace
}  // namespace lt3d
