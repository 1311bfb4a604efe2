// Writes synthetic sequences in the raw Kubric MOVi worker layout (formats.md section 4), so the
// Kubric loader (loaders/kubric.h) can be tested against the generator's exact ground truth and
// Kubric-format consumers can read lt3d's synthetic scenes.
//
// Files written into `dir` (frames t = 0..T-1 as `_%05d`):
//   rgba_%05d.png           8-bit RGBA, alpha 255
//   depth_%05d.tiff         float32 distance to the camera centre: planar z * |K^-1 [u, v, 1]|
//                           (0 where the frame has no depth)
//   segmentation_%05d.png   8-bit palette PNG of the instance ids (0 = background, i + 1 = instance
//                           i), as Kubric writes them; at most 255 instances
//   normal_%05d.png         16-bit RGB world normals, round((n + 1) * 65535 / 2) (when the frames
//                           have normals)
//   forward_flow_%05d.png, backward_flow_%05d.png, data_ranges.json   only from a SynthScene:
//                           16-bit RGB (d_row, d_col, 0), round((v - min) * 65535 / (max - min)),
//                           min/max over all frames and both channels; the forward flow of the last
//                           frame and the backward flow of the first are zero. A Sequence carries
//                           no flow, so WriteKubric(Sequence, ...) writes none.
//   metadata.json           `metadata` {resolution [W, H], num_frames, frame_rate, num_instances,
//                           seed}, `camera` {focal_length, sensor_width, sensor_height,
//                           field_of_view, positions (T,3), quaternions (T,4) (w, x, y, z), K in
//                           Kubric's normalised OpenGL-signed form}, `instances` [{asset_id,
//                           positions, quaternions, bboxes_3d (T,8,3)}]
// object_coordinates and events.json are not written.
//
// Camera conversion (the inverse of the loader's): Blender world_from_cam rotation
// R(q) = R_cv * diag(1, -1, -1), position = camera centre; focal_length = fx / max(W, H) *
// sensor_width. Kubric can only express square pixels with the principal point at the image
// centre (OpenCV cx = W/2 - 0.5, cy = H/2 - 0.5) and one camera model for the whole clip, so other
// intrinsics are rejected with InvalidArgument.
//
// Instances are rigid in Kubric: a deforming synthetic blob is written with its rigid pose only
// (its surface points then do not follow the pose exactly).
//
// The clip is written into a temporary folder beside `dir` and renamed to `dir` at the end (an
// existing `dir` is replaced), so an interrupted write never leaves a partial clip.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/geometry.h"
#include "core/sequence.h"
#include "synth/scene.h"

namespace lt3d::synth {

struct KubricWriteOptions {
  double sensor_width_mm = 32.0;  // Kubric's default
  double frame_rate = 12.0;
  uint64_t seed = 0;  // recorded in metadata.seed

  // Empty when usable, else what is wrong.
  std::string Validate() const;
};

// One instance: its pose per frame and the half extents of its 3D box (in its own frame).
struct KubricInstancePoses {
  std::string asset_id;
  std::vector<Rigid3> world_from_object;  // one per frame
  Eigen::Vector3d half_extents = Eigen::Vector3d::Constant(0.5);
};

// Writes `sequence` (rgb, planar depth, instance mask, optional normals, cameras) with the given
// instances (mask id i + 1 = instances[i]). No flow files (see above).
void WriteKubric(const Sequence& sequence,
                 const std::vector<KubricInstancePoses>& instances,
                 const std::filesystem::path& dir,
                 const KubricWriteOptions& options = {});

// The poses and boxes of a synthetic scene's objects, in Kubric's instance order.
std::vector<KubricInstancePoses> KubricInstancesOf(const SynthScene& scene);

// Renders every frame of `scene` and writes it with its objects and optical flows. The frames and
// flows of the whole clip are held in memory (about 30 bytes per pixel and frame), since the flow
// range is global: meant for Kubric-sized clips.
void WriteKubric(const SynthScene& scene,
                 const std::filesystem::path& dir,
                 const KubricWriteOptions& options = {});

}  // namespace lt3d::synth
