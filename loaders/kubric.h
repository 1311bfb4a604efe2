// Kubric MOVi raw worker output (google-research/kubric; formats.md section 4) as a Sequence, with
// ground-truth point tracks derived the way TAP-Vid-Kubric derives them.
//
// Folder layout (one clip per folder, frames t = 0..T-1 written as `_%05d`, default 24 frames,
// 256x256):
//   metadata.json                 `metadata` {resolution [W, H], num_frames, ...},
//                                 `camera` {focal_length (mm), sensor_width (mm), positions (T,3),
//                                 quaternions (T,4) (w, x, y, z), K}, `instances` [{positions
//                                 (T,3), quaternions (T,4), bboxes_3d (T,8,3), asset_id, ...}]
//   rgba_%05d.png                 8-bit RGBA (alpha dropped)
//   depth_%05d.tiff               float32 (H,W,1): distance to the camera centre, NOT planar z
//   segmentation_%05d.png         8-bit, 0 = background, i + 1 = instances[i]
//   normal_%05d.png               16-bit RGB world normals, (n + 1) * 65535 / 2   (optional)
//   forward_flow_%05d.png, backward_flow_%05d.png, data_ranges.json            (optional, see
//                                 ReadKubricFlow; object_coordinates_%05d.png is not read)
//
// Conventions of the returned Sequence (source_format "kubric", query_mode kStrided):
// - World frame: Kubric's own (z up, metres), unchanged.
// - Cameras: Kubric's camera is Blender's (x right, y up, looking along -z) with
//   world_from_cam = [R(q) | position]. OpenCV axes: R_cv = R(q) * diag(1, -1, -1),
//   cam_from_world = inverse([R_cv | position]).
// - Intrinsics: fx = fy = focal_length / sensor_width * max(W, H) (Blender's sensor fit AUTO
//   fits the larger side; this is K = [[f/sw*W, 0, W/2], [0, f/sh*H, H/2], [0, 0, 1]] of the spec
//   with sh = sw * H / W). Kubric's principal point (W/2, H/2) is in raster coordinates (pixel
//   centres at +0.5); in lt3d's OpenCV pixel convention it is cx = W/2 - 0.5, cy = H/2 - 0.5.
//   The metadata's `K` (normalised, OpenGL-signed in Kubric) is not used.
// - Depth: planar z = distance / |K^-1 [u, v, 1]|; mask: the segmentation ids; normals: unit
//   world normals.
//
// Ground-truth tracks (KubricOptions::compute_tracks), after TAP-Vid's Kubric point sampling:
// - Grid: (t, y, x) at stride `sampling_stride` from a random offset in [0, stride) per axis;
//   each grid point is a candidate query at frame t, pixel (x, y), with its surface point lifted
//   with the depth map (points with no finite positive depth are dropped). A query is visible at
//   its own frame by construction.
// - Per-object quota, TAP-Vid's allocation (get_num_to_sample): segment ids (background
//   included) in increasing order of their grid-point count each take an equal share of the
//   tracks still needed, capped at max_object_fraction of their own grid points (both rounded
//   half to even); each segment's points are drawn at random without replacement (TAP-Vid draws
//   with replacement, which can repeat a track) and the tracks are listed by segment id. The
//   total is num_tracks unless the caps leave fewer.
// - Motion: background points are static in the world; a point on instance i is fixed in the
//   object's frame given by instances[i].positions / quaternions at each frame.
// - Occluded at frame s when the point is behind the camera, leaves the frame, when the largest
//   depth of the 4 pixels around its projection is < 0.99 x its distance to the camera centre,
//   when none of those 4 pixels has its segment id, or (object points only) when its surface
//   normal, read at the query pixel and turned with the object, faces away from the camera; as in
//   TAP-Vid, the normal test is skipped for a point whose normal faces away at its own query frame,
//   and background points never take it. valid = in front of the camera and inside the frame.
// - Deterministic: a SplitMix64 stream from KubricOptions::seed; bit-identical on any thread count.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "core/geometry.h"
#include "core/sequence.h"
#include "core/tracks.h"

namespace lt3d {

struct KubricOptions {
  bool compute_tracks = true;  // derive TAP-Vid-style GT tracks (reads every frame once)
  int num_tracks = 256;
  int sampling_stride = 4;
  double max_object_fraction = 0.1;  // per segment id, of all grid points
  uint64_t seed = 0;

  // Empty when usable, else what is wrong.
  std::string Validate() const;
};

struct KubricInstance {
  std::string asset_id;
  std::vector<Rigid3> world_from_object;  // one per frame
};

// The parts of metadata.json lt3d uses, converted to lt3d conventions.
struct KubricMetadata {
  int width = 0, height = 0, num_frames = 0;
  double focal_length_mm = 0, sensor_width_mm = 0;
  std::vector<Camera> cameras;  // OpenCV cam_from_world, one per frame
  std::vector<KubricInstance> instances;
};

// Parses metadata.json text. FormatError naming `name_for_errors` and the field on a missing key,
// a wrong shape (e.g. "camera.positions: expected (24, 3)") or a non-unit quaternion.
KubricMetadata ParseKubricMetadata(const std::string& json_text,
                                   const std::string& name_for_errors);
KubricMetadata ReadKubricMetadata(const std::filesystem::path& path);

// The intrinsics described above.
Intrinsics KubricIntrinsics(double focal_length_mm, double sensor_width_mm, int width, int height);
// An OpenCV camera from a Kubric camera position and Blender rotation (w, x, y, z quaternion).
Camera KubricCamera(const Eigen::Vector3d& position,
                    const Eigen::Quaterniond& blender_world_from_cam,
                    const Intrinsics& intrinsics);

// Planar z-depth (CV_32FC1) from a distance-to-centre map (CV_32FC1); invalid values stay invalid.
cv::Mat DistanceToPlanarDepth(const cv::Mat& distance, const Intrinsics& intrinsics);

// The per-frame maps the track sampler reads.
struct KubricFrameMaps {
  cv::Mat distance;      // CV_32FC1, metres to the camera centre
  cv::Mat segmentation;  // CV_32SC1, 0 = background, i + 1 = instance i
  cv::Mat normals;       // CV_32FC3 world normals, or empty (then the normal test is skipped)
};

// TAP-Vid-style tracks (rules above) for a clip described by `metadata` and one KubricFrameMaps
// per frame. InvalidArgument when the maps do not match the metadata's size and frame count.
TrackSet SampleKubricTracks(const KubricMetadata& metadata,
                            const std::vector<KubricFrameMaps>& maps,
                            const KubricOptions& options);

// Reads frame t's distance, segmentation and normal maps from a clip folder.
KubricFrameMaps ReadKubricFrameMaps(const std::filesystem::path& dir, int t, int width, int height);

// Optical flow of frame t (forward: t -> t+1, backward: t -> t-1) as CV_32FC2 (u along columns,
// v along rows, pixels), decoded from the 16-bit PNG (channels d_row, d_col, 0) with
// value = min + png * (max - min) / 65535, min/max from data_ranges.json's "forward_flow" /
// "backward_flow". IoError / FormatError naming the file when missing or malformed.
cv::Mat ReadKubricFlow(const std::filesystem::path& dir, int t, bool forward);

// The clip folders under `root_or_dir`, as path strings, sorted: {root_or_dir} itself when it
// holds metadata.json, else every folder below it (up to 2 levels deep, e.g. <split>/<clip>)
// that does. IoError when `root_or_dir` is not a folder; an empty list when it holds no clip.
std::vector<std::string> ListKubricSequences(const std::filesystem::path& root_or_dir);

// Opens one clip folder. The Sequence's name is the folder's name; frames are read lazily (each
// Load reads rgba, depth, segmentation and normal files of that frame). With compute_tracks the
// depth, segmentation and normal maps of all frames are read once to build `gt`. IoError /
// FormatError naming the file when something is missing or malformed.
Sequence LoadKubricSequence(const std::filesystem::path& dir, const KubricOptions& options = {});

}  // namespace lt3d
