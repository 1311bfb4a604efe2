#include "lifting/novel_view.h"

#include <cmath>

#include <Eigen/Geometry>
#include <catch2/catch.hpp>

#include "core/error.h"

namespace lt3d {
namespace {

Camera LookAtCamera(const Eigen::Vector3d& centre_in_world,
                    const Eigen::Vector3d& look_at_in_world,
                    const Eigen::Vector3d& up_in_world) {
  Camera cam;
  cam.intrinsics.fx = cam.intrinsics.fy = 256;
  cam.intrinsics.cx = 127.5;
  cam.intrinsics.cy = 99.5;
  cam.intrinsics.width = 256;
  cam.intrinsics.height = 200;
  cam.cam_from_world = LookAtCamFromWorld(centre_in_world, look_at_in_world, up_in_world);
  return cam;
}

void CheckSameCamera(const Camera& a, const Camera& b) {
  CHECK(a.intrinsics.fx == b.intrinsics.fx);
  CHECK(a.intrinsics.cy == b.intrinsics.cy);
  CHECK(a.intrinsics.width == b.intrinsics.width);
  CHECK((a.cam_from_world.Matrix() - b.cam_from_world.Matrix()).norm() < 1e-12);
}

TEST_CASE("novel view at 0 degrees reproduces a look-at camera") {
  const Camera original = LookAtCamera({3, 0, 1}, {0, 0, 0}, Eigen::Vector3d::UnitZ());
  NovelViewOptions options;
  options.angles_deg = {0};
  const std::vector<Camera> cams = NovelViewCameras(original, options);
  REQUIRE(cams.size() == 1);
  CheckSameCamera(cams[0], original);
}

TEST_CASE("novel view at 90 degrees moves the centre a quarter turn about z") {
  const Camera original = LookAtCamera({3, 0, 1}, {0, 0, 0}, Eigen::Vector3d::UnitZ());
  NovelViewOptions options;  // the paper's angles 0, 15, ..., 90
  const std::vector<Camera> cams = NovelViewCameras(original, options);
  REQUIRE(cams.size() == 7);
  const Camera& quarter = cams.back();
  CHECK((quarter.CentreInWorld() - Eigen::Vector3d(0, 3, 1)).norm() < 1e-12);
  // The look-at point stays at the principal point, in front of the camera.
  const Eigen::Vector3d look_at_in_cam = quarter.cam_from_world * Eigen::Vector3d::Zero();
  CHECK(look_at_in_cam.z() == Approx(std::sqrt(10.0)));
  const Eigen::Vector2d uv = quarter.intrinsics.Project(look_at_in_cam);
  CHECK(uv.x() == Approx(127.5));
  CHECK(uv.y() == Approx(99.5));
  // World +z points up in the image (image y is down).
  const Eigen::Vector3d up_in_cam = quarter.cam_from_world.rotation * Eigen::Vector3d::UnitZ();
  CHECK(up_in_cam.y() < 0);
  CHECK(std::abs(up_in_cam.x()) < 1e-12);
  // 45 degrees lies halfway; every centre keeps its height and distance to the axis.
  CHECK((cams[3].CentreInWorld() - Eigen::Vector3d(3 / std::sqrt(2.0), 3 / std::sqrt(2.0), 1))
            .norm() < 1e-12);
}

TEST_CASE("a scene rotated with the camera projects to the same pixels") {
  const Eigen::Vector3d look_at(1, -2, 0.5);
  const Camera original = LookAtCamera({4, 1, 2}, look_at, Eigen::Vector3d::UnitZ());
  NovelViewOptions options;
  options.look_at_in_world = look_at;
  options.angles_deg = {-30, 37.5, 180};
  const std::vector<Camera> cams = NovelViewCameras(original, options);
  const Eigen::Vector3d x_in_world(1.5, -1.0, 0.2);
  const Eigen::Vector2d uv = original.intrinsics.Project(original.cam_from_world * x_in_world);
  for (size_t a = 0; a < cams.size(); ++a) {
    const Eigen::AngleAxisd rotation(options.angles_deg[a] * M_PI / 180, Eigen::Vector3d::UnitZ());
    const Eigen::Vector3d rotated_in_world = look_at + rotation * (x_in_world - look_at);
    const Eigen::Vector2d uv_new =
        cams[a].intrinsics.Project(cams[a].cam_from_world * rotated_in_world);
    CHECK((uv_new - uv).norm() < 1e-9);
  }
}

TEST_CASE("novel view about another axis and up direction") {
  // Axis world x (length 2: only the direction counts), camera on the -y side looking at origin.
  const Camera original = LookAtCamera({0, -2, 0}, {0, 0, 0}, Eigen::Vector3d::UnitX());
  NovelViewOptions options;
  options.axis_in_world = Eigen::Vector3d(2, 0, 0);
  options.angles_deg = {0, 90};
  const std::vector<Camera> cams = NovelViewCameras(original, options);
  CheckSameCamera(cams[0], original);
  // A right-hand quarter turn about +x takes -y to -z.
  CHECK((cams[1].CentreInWorld() - Eigen::Vector3d(0, 0, -2)).norm() < 1e-12);
}

TEST_CASE("novel view per frame rotates each frame's camera") {
  std::vector<Camera> frames;
  for (int t = 0; t < 4; ++t) {
    frames.push_back(LookAtCamera({3, 0.5 * t, 1}, {0, 0, 0}, Eigen::Vector3d::UnitZ()));
  }
  NovelViewOptions options;
  options.angles_deg = {0, 60};
  const std::vector<std::vector<Camera>> per_angle = NovelViewCamerasPerFrame(frames, options);
  REQUIRE(per_angle.size() == 2);
  for (size_t a = 0; a < 2; ++a) {
    REQUIRE(per_angle[a].size() == frames.size());
    for (size_t t = 0; t < frames.size(); ++t) {
      CheckSameCamera(per_angle[a][t], NovelViewCameras(frames[t], options)[a]);
    }
  }
  for (size_t t = 0; t < frames.size(); ++t) CheckSameCamera(per_angle[0][t], frames[t]);
}

TEST_CASE("novel view rejects bad options and a centre on the axis") {
  const Camera original = LookAtCamera({3, 0, 1}, {0, 0, 0}, Eigen::Vector3d::UnitZ());
  NovelViewOptions options;
  options.axis_in_world = Eigen::Vector3d::Zero();
  CHECK_THROWS_AS(NovelViewCameras(original, options), InvalidArgument);
  options = NovelViewOptions();
  options.angles_deg = {0, NAN};
  CHECK_THROWS_AS(NovelViewCameras(original, options), InvalidArgument);
  options = NovelViewOptions();
  options.look_at_in_world = Eigen::Vector3d(3, 0, -5);  // straight below the centre
  CHECK_THROWS_WITH(NovelViewCameras(original, options), Catch::Contains("rotation axis"));
}

}  // namespace
}  // namespace lt3d
