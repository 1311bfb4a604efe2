// Writes synthetic scene-flow data in the two FlyingThings3D layouts the loaders read
// (formats.md section 3, loaders/flyingthings.h): the original LMB release (PFM disparity,
// disparity change, optical flow, camera_data.txt) and HPLFlowNet's preprocessed pc1/pc2.npy.
//
// Camera: the release's disparity is defined for f = 1050 px, principal point (479.5, 269.5) and a
// stereo baseline of 1 scene unit, which lt3d reads as 1 m: disparity = 1050 / z. A scene can only
// be written faithfully when its own camera is that one (a different focal length cannot be
// absorbed into the disparity: x = (u - cx) z / f would change), so WriteFlyingThings requires
// fx = fy = 1050 and (cx, cy) = (479.5, 269.5), which the `flyingthings` preset has (960x540,
// focal_per_width = 1050 / 960); InvalidArgument otherwise.
//
// Release layout written into `dir` for one scene S (default "TRAIN/A/0000"), frames numbered
// from first_frame (the release uses 6..15) as %04d:
//   frames_cleanpass/S/left/%04d.png                                   every frame
//   disparity/S/left/%04d.pfm                                          every frame; 0 = no surface
//   disparity_change/S/into_future/left/%04d.pfm                       frames with a next frame:
//       1050 / z_next - disparity, z_next = the pixel's surface point's depth at t + 1 in camera
//       t + 1 (-disparity, i.e. next disparity 0, when it is behind that camera)
//   optical_flow/S/into_future/left/OpticalFlowIntoFuture_%04d_L.pfm   3 channels (u, v, 0), or
//       .flo with flow_as_flo; the projection at t + 1 minus the pixel
//   flow_occlusions/S/into_future/left/%04d.png                        255 where the pixel's point
//       is occluded at t + 1 (the scene's visibility rule) or there is no surface, else 0
//   camera_data/S/camera_data.txt   "Frame <id>", "L" + 16, "R" + 16 numbers: Blender
//       world_from_cam (OpenCV world_from_cam * diag(1, -1, -1, 1)); R is L moved 1 m along the
//       camera's x axis.
// disparity_occlusions are not written: the synthetic scene has no right view to occlude against
// (the loader then counts every pixel as visible in disparity).
//
// HPL layout written into `dir`: <split>/<id>/pc1.npy, pc2.npy (float32 (N,3), ids %07d from
// first_id), from SceneFlowPairs: pc2 = pc1 + flow (index-aligned) over the pc1 points that are
// valid and have z < max_depth_m in both clouds; stored in HPLFlowNet's axes (x and z negated).
//
// Both writers build the output in a temporary folder beside `dir` and rename it to `dir` at the
// end (an existing `dir` is replaced): an interrupted write leaves no partial output.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/geometry.h"
#include "core/sequence.h"
#include "synth/scene.h"

namespace lt3d::synth {

// True when `k` is the release's camera (fx = fy = 1050, cx = 479.5, cy = 269.5), the only one
// WriteFlyingThings accepts.
bool IsFlyingThingsCamera(const Intrinsics& k);

struct FlyingThingsWriteOptions {
  std::string scene = "TRAIN/A/0000";  // S: relative path of the scene inside each top folder
  int first_frame = 6;
  bool flow_as_flo = false;  // optical flow as .flo instead of 3-channel PFM

  // Empty when usable, else what is wrong.
  std::string Validate() const;
};

// Renders every frame of `scene` and writes it in the release layout.
void WriteFlyingThings(const SynthScene& scene,
                       const std::filesystem::path& dir,
                       const FlyingThingsWriteOptions& options = {});

struct FlyingThingsHplWriteOptions {
  std::string split = "val";  // "train" or "val"
  int first_id = 0;
  double max_depth_m = 35.0;

  // Empty when usable, else what is wrong.
  std::string Validate() const;
};

// Writes pairs (pc1, flow, valid; pc2 is not used) in the HPL layout.
void WriteFlyingThingsHpl(const std::vector<SceneFlowPair>& pairs,
                          const std::filesystem::path& dir,
                          const FlyingThingsHplWriteOptions& options = {});

}  // namespace lt3d::synth
