#include "lifting/projection.h"

#include <cmath>
#include <limits>

#include "core/error.h"
#include "core/parallel.h"

namespace lt3d {

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

void CheckCameras(const TrackSet& tracks, const std::vector<Camera>& cams) {
  const std::string why = tracks.Validate();
  LT3D_CHECK_INPUT(why.empty(), InvalidArgument, "tracks: {}", why);
  LT3D_CHECK_INPUT(static_cast<int>(cams.size()) == tracks.num_frames,
                   InvalidArgument,
                   "{} cameras for tracks of {} frames (expected one camera per frame)",
                   cams.size(),
                   tracks.num_frames);
}

std::vector<float> BackProject(const TrackSet& tracks_2d,
                               const std::vector<float>& z_in_cam,
                               const std::vector<Camera>& cams,
                               bool to_world) {
  CheckCameras(tracks_2d, cams);
  const size_t num_points = static_cast<size_t>(tracks_2d.num_tracks) * tracks_2d.num_frames;
  LT3D_CHECK_INPUT(z_in_cam.size() == num_points,
                   InvalidArgument,
                   "{} depths for {} track points",
                   z_in_cam.size(),
                   num_points);
  std::vector<Rigid3> world_from_cams;
  world_from_cams.reserve(cams.size());
  for (const Camera& cam : cams)
    world_from_cams.push_back(to_world ? cam.WorldFromCam() : Rigid3());

  std::vector<float> xyz(3 * num_points, kNaN);
  ParallelFor(0, tracks_2d.num_tracks, [&](std::ptrdiff_t i) {
    for (int t = 0; t < tracks_2d.num_frames; ++t) {
      const size_t p = tracks_2d.Index(static_cast<int>(i), t);
      const double u = tracks_2d.uv[2 * p], v = tracks_2d.uv[2 * p + 1], z = z_in_cam[p];
      if (!(std::isfinite(u) && std::isfinite(v) && std::isfinite(z))) continue;
      const Eigen::Vector3d x_in_cam = cams[t].intrinsics.Unproject(u, v, z);
      const Eigen::Vector3d x_out = to_world ? world_from_cams[t] * x_in_cam : x_in_cam;
      for (int c = 0; c < 3; ++c) xyz[3 * p + c] = static_cast<float>(x_out[c]);
    }
  });
  return xyz;
}

}  // namespace

std::vector<float> BackProjectTracks(const TrackSet& tracks_2d,
                                     const std::vector<float>& z_in_cam,
                                     const std::vector<Camera>& cams) {
  return BackProject(tracks_2d, z_in_cam, cams, /*to_world=*/true);
}

std::vector<float> BackProjectTracksInCamera(const TrackSet& tracks_2d,
                                             const std::vector<float>& z_in_cam,
                                             const std::vector<Camera>& cams) {
  return BackProject(tracks_2d, z_in_cam, cams, /*to_world=*/false);
}

ProjectionResult ProjectTracks(const TrackSet& tracks_world, const std::vector<Camera>& cams) {
  CheckCameras(tracks_world, cams);
  const size_t num_points = static_cast<size_t>(tracks_world.num_tracks) * tracks_world.num_frames;
  ProjectionResult result;
  result.num_tracks = tracks_world.num_tracks;
  result.num_frames = tracks_world.num_frames;
  result.uv.assign(2 * num_points, kNaN);
  result.behind.assign(num_points, 0);
  result.z_in_cam.assign(num_points, kNaN);
  ParallelFor(0, tracks_world.num_tracks, [&](std::ptrdiff_t i) {
    for (int t = 0; t < tracks_world.num_frames; ++t) {
      const size_t p = tracks_world.Index(static_cast<int>(i), t);
      const Eigen::Vector3d x_in_world = tracks_world.Xyz(static_cast<int>(i), t).cast<double>();
      if (!x_in_world.allFinite()) continue;
      const Eigen::Vector3d x_in_cam = cams[t].cam_from_world * x_in_world;
      result.z_in_cam[p] = static_cast<float>(x_in_cam.z());
      if (x_in_cam.z() <= 0.0) {
        result.behind[p] = 1;
        continue;
      }
      const Eigen::Vector2d uv = cams[t].intrinsics.Project(x_in_cam);
      result.uv[2 * p] = static_cast<float>(uv.x());
      result.uv[2 * p + 1] = static_cast<float>(uv.y());
    }
  });
  return result;
}

}  // namespace lt3d
