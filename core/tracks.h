// Point tracks in the project's layout (formats.md section 0): track-major arrays
// xyz[N][T][3] (world frame, metres), uv[N][T][2] (pixels, OpenCV centre convention),
// occluded[N][T], valid[N][T], and per-track queries (frame, xyz in world, uv in pixels).
// Stored flat in std::vector so they map 1:1 onto HDF5/npy arrays.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace lt3d {

enum class QueryMode { kFirst, kStrided };

struct TrackSet {
  int num_tracks = 0;
  int num_frames = 0;
  std::vector<float> xyz;          // N*T*3, world frame
  std::vector<float> uv;           // N*T*2, pixels
  std::vector<uint8_t> occluded;   // N*T, 1 = occluded in that frame's camera
  std::vector<uint8_t> valid;      // N*T, 1 = GT defined (in frame, in front of the camera)
  std::vector<int32_t> query_frame;  // N
  std::vector<float> query_xyz;      // N*3, world frame
  std::vector<float> query_uv;       // N*2, pixels

  TrackSet() = default;
  TrackSet(int n, int t) { Resize(n, t); }
  void Resize(int n, int t);

  size_t Index(int i, int t) const { return static_cast<size_t>(i) * num_frames + t; }
  Eigen::Map<Eigen::Vector3f> Xyz(int i, int t) { return Eigen::Map<Eigen::Vector3f>(&xyz[3 * Index(i, t)]); }
  Eigen::Map<const Eigen::Vector3f> Xyz(int i, int t) const {
    return Eigen::Map<const Eigen::Vector3f>(&xyz[3 * Index(i, t)]);
  }
  Eigen::Map<Eigen::Vector2f> Uv(int i, int t) { return Eigen::Map<Eigen::Vector2f>(&uv[2 * Index(i, t)]); }
  Eigen::Map<const Eigen::Vector2f> Uv(int i, int t) const {
    return Eigen::Map<const Eigen::Vector2f>(&uv[2 * Index(i, t)]);
  }
  bool Occluded(int i, int t) const { return occluded[Index(i, t)] != 0; }
  bool Valid(int i, int t) const { return valid[Index(i, t)] != 0; }

  // Sets each track's query to its first visible valid frame ('first' mode); tracks never
  // visible get query frame -1.
  void SetQueriesToFirstVisible();
  // A copy restricted to frames [t0, t1) (queries outside the window are re-chosen as first visible).
  TrackSet Window(int t0, int t1) const;
  // A copy with only the given tracks.
  TrackSet Subset(const std::vector<int>& track_ids) const;
  // Empty string when the arrays have the sizes the shape says, else what is wrong.
  std::string Validate() const;
};

// A tracker's output for one video: same layout as TrackSet (occluded is the predicted flag),
// plus an optional occlusion probability per (i, t).
struct Prediction {
  TrackSet tracks;
  std::vector<float> occlusion_score;  // N*T in [0,1], empty when the method gives none
  std::string method;
};

}  // namespace lt3d
