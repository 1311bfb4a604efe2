#include "lifting/projection.h"

#include <cmath>
#include <random>

#include <catch2/catch.hpp>

#include "core/error.h"

namespace lt3d {
namespace {

Camera MakeCamera(const Eigen::Vector3d& centre_in_world, const Eigen::Vector3d& target_in_world) {
  Camera cam;
  cam.intrinsics.fx = 500;
  cam.intrinsics.fy = 520;
  cam.intrinsics.cx = 319.5;
  cam.intrinsics.cy = 239.5;
  cam.intrinsics.width = 640;
  cam.intrinsics.height = 480;
  cam.cam_from_world =
      LookAtCamFromWorld(centre_in_world, target_in_world, Eigen::Vector3d::UnitZ());
  return cam;
}

TEST_CASE("BackProjectTracks follows x_in_cam = z K^-1 [u v 1] and world_from_cam") {
  Camera cam = MakeCamera({0, 0, 0}, {1, 0, 0});
  cam.cam_from_world = Rigid3();  // identity: camera frame = world frame
  TrackSet tracks(1, 1);
  tracks.uv = {419.5f, 187.5f};
  const std::vector<float> xyz = BackProjectTracks(tracks, {2.0f}, {cam});
  CHECK(xyz[0] == Approx(100.0 / 500 * 2));
  CHECK(xyz[1] == Approx(-52.0 / 520 * 2));
  CHECK(xyz[2] == 2.0f);
  // A translated camera: world = cam + centre.
  cam.cam_from_world = Rigid3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(-1, -2, -3));
  const std::vector<float> moved = BackProjectTracks(tracks, {2.0f}, {cam});
  CHECK(moved[0] == Approx(0.4 + 1));
  CHECK(moved[1] == Approx(-0.2 + 2));
  CHECK(moved[2] == Approx(5.0));
  // In the camera frame the pose does not matter.
  const std::vector<float> in_cam = BackProjectTracksInCamera(tracks, {2.0f}, {cam});
  CHECK(in_cam == xyz);
}

TEST_CASE("back-projection and projection round-trip on random cameras") {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> pos(-5, 5), pix(0, 639), depth(0.5, 30);
  const int n = 50, t_count = 6;
  std::vector<Camera> cams;
  for (int t = 0; t < t_count; ++t) {
    cams.push_back(MakeCamera({pos(rng), pos(rng), pos(rng)}, {pos(rng), pos(rng), pos(rng) + 20}));
  }
  TrackSet tracks(n, t_count);
  std::vector<float> z(static_cast<size_t>(n) * t_count);
  for (size_t p = 0; p < z.size(); ++p) {
    tracks.uv[2 * p] = static_cast<float>(pix(rng));
    tracks.uv[2 * p + 1] = static_cast<float>(pix(rng) * 0.75);
    z[p] = static_cast<float>(depth(rng));
  }
  tracks.xyz = BackProjectTracks(tracks, z, cams);
  const std::vector<float> xyz_in_cam = BackProjectTracksInCamera(tracks, z, cams);
  const ProjectionResult proj = ProjectTracks(tracks, cams);
  REQUIRE(proj.num_tracks == n);
  REQUIRE(proj.num_frames == t_count);
  for (size_t p = 0; p < z.size(); ++p) {
    CHECK_FALSE(proj.behind[p]);
    CHECK(proj.uv[2 * p] == Approx(tracks.uv[2 * p]).margin(2e-3));
    CHECK(proj.uv[2 * p + 1] == Approx(tracks.uv[2 * p + 1]).margin(2e-3));
    CHECK(proj.z_in_cam[p] == Approx(z[p]).epsilon(1e-5));
    // The world point seen from its camera is the camera-frame point.
    const size_t t = p % t_count;
    const Eigen::Vector3d seen =
        cams[t].cam_from_world *
        Eigen::Vector3d(tracks.xyz[3 * p], tracks.xyz[3 * p + 1], tracks.xyz[3 * p + 2]);
    for (int c = 0; c < 3; ++c) CHECK(seen[c] == Approx(xyz_in_cam[3 * p + c]).margin(1e-4));
  }
}

TEST_CASE("ProjectTracks flags points behind the camera and leaves them without a pixel") {
  Camera cam = MakeCamera({0, 0, 0}, {1, 0, 0});  // looking along world +x
  TrackSet tracks(3, 1);
  tracks.xyz = {4, 0, 0, -4, 1, 0, NAN, 0, 0};
  const ProjectionResult proj = ProjectTracks(tracks, {cam});
  CHECK_FALSE(proj.behind[0]);
  CHECK(proj.uv[0] == Approx(319.5));
  CHECK(proj.uv[1] == Approx(239.5));
  CHECK(proj.behind[1]);
  CHECK(proj.z_in_cam[1] == Approx(-4));
  CHECK(std::isnan(proj.uv[2]));
  CHECK(std::isnan(proj.uv[3]));
  // A non-finite point is neither in front nor behind: it has no projection at all.
  CHECK_FALSE(proj.behind[2]);
  CHECK(std::isnan(proj.uv[4]));
  CHECK(std::isnan(proj.z_in_cam[2]));
}

TEST_CASE("projection helpers need one camera per frame") {
  TrackSet tracks(2, 3);
  const Camera cam = MakeCamera({0, 0, 0}, {1, 0, 0});
  CHECK_THROWS_AS(ProjectTracks(tracks, {cam, cam}), InvalidArgument);
  CHECK_THROWS_AS(BackProjectTracks(tracks, std::vector<float>(6, 1.0f), {cam}), InvalidArgument);
  CHECK_THROWS_AS(BackProjectTracks(tracks, std::vector<float>(5, 1.0f), {cam, cam, cam}),
                  InvalidArgument);
}

}  // namespace
}  // namespace lt3d
