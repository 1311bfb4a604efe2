// Back-projection of pixel tracks with per-point depth, and projection of world-frame tracks into
// per-frame cameras, for whole track sets at once.
//
// Conventions (formats.md section 0): OpenCV pinhole cameras, planar z-depth in metres,
// x_in_cam = z * K^-1 [u, v, 1]^T, x_in_world = world_from_cam * x_in_cam, and
// u = fx * X / Z + cx, v = fy * Y / Z + cy. Arrays are track-major N*T as in TrackSet; camera t
// belongs to frame t. Loops run in parallel over tracks, each writing its own slice, so results
// are bit-identical on any thread count.
#pragma once

#include <cstdint>
#include <vector>

#include "core/geometry.h"
#include "core/tracks.h"

namespace lt3d {

// World-frame points of `tracks_2d.uv` at depths `z_in_cam` (N*T, camera-frame planar depth; NaN
// where unknown). Returns N*T*3 floats, NaN where the depth or the pixel is not finite.
std::vector<float> BackProjectTracks(const TrackSet& tracks_2d,
                                     const std::vector<float>& z_in_cam,
                                     const std::vector<Camera>& cams);

// The same points in each frame's own camera frame (x_in_cam of frame t for point (i, t)), the
// frame TAPVid-3D stores its tracks in. Only the intrinsics of `cams` are used.
std::vector<float> BackProjectTracksInCamera(const TrackSet& tracks_2d,
                                             const std::vector<float>& z_in_cam,
                                             const std::vector<Camera>& cams);

struct ProjectionResult {
  int num_tracks = 0;
  int num_frames = 0;
  std::vector<float> uv;        // N*T*2 pixels; NaN where behind the camera or xyz not finite
  std::vector<uint8_t> behind;  // N*T, 1 where the point's camera-frame z is <= 0
  std::vector<float> z_in_cam;  // N*T camera-frame depth (negative behind the camera)
};

// Projects tracks_world.xyz with cams[t] for frame t (cams.size() must equal num_frames).
// A point behind the camera has no pixel: its uv is NaN and `behind` is set, so metrics can count
// it as a miss rather than score its mirrored projection.
ProjectionResult ProjectTracks(const TrackSet& tracks_world, const std::vector<Camera>& cams);

}  // namespace lt3d
