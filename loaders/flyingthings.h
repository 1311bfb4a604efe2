// FlyingThings3D scene flow (formats.md section 3): the original LMB Freiburg release (PFM
// disparity, disparity change and optical flow, camera_data.txt) turned into scene-flow pairs the
// way HPLFlowNet's preprocessing does, and HPLFlowNet's preprocessed pc1.npy / pc2.npy samples
// (`FlyingThings3D_subset_processed_35m`, used by PointPWC, FLOT and most scene-flow papers).
//
// Camera (both forms): f = 1050 px, principal point (479.5, 269.5), stereo baseline 1 scene unit
// (taken as 1 m), 960x540 frames; depth z = f * baseline / disparity.
//
// Clouds returned: the frame-1 camera frame in OpenCV axes (x right, y down, z forward, z > 0):
//   x = (u - cx) / d, y = (v - cy) / d, z = f / d   for a pixel (u, v) of disparity d.
// HPLFlowNet stores x = -(u - cx) / d, y = (v - cy) / d, z = -f / d; the HPL loader flips x and z.
// pc2 is index-aligned with pc1 before sampling: pc2[i] is the back-projection of pixel
// (u + flow_u, v + flow_v) with disparity d + disparity_change, both read at pc1's pixel (u, v),
// so flow = pc2 - pc1 includes the camera's own motion, as in HPLFlowNet.
//
// LoadFlyingThingsPairs reads either of two layouts: the subset when `dir` or its train/ or val/
// holds disparity_change/left/into_future/, else the release.
//
// 1. The full release. `dir` is the release root (or a copy holding only some scenes); a scene S
//    is a path such as "TRAIN/A/0000"; frames are %04d numbers (6..15 in the release):
//      disparity/S/left/%04d.pfm                       required, 1 channel
//      disparity_change/S/into_future/left/%04d.pfm    required, 1 channel
//      optical_flow/S/into_future/left/OpticalFlowIntoFuture_%04d_L.pfm
//                                                      3 channels (u, v, 0); or the same name
//                                                      with .flo (the .pfm wins when both exist)
//      camera_data/S/camera_data.txt                   optional; parsed, both frames must be in it
//      frames_cleanpass/S/left/%04d.png                optional: colours (load_rgb)
//      disparity_occlusions/S/left/%04d.png            optional: non-zero = occluded (assumed name)
//      flow_occlusions/S/into_future/left/%04d.png     optional: non-zero = occluded (assumed name)
//    The full release has no occlusion maps: these two folder names are assumed, after the
//    subset's. Scenes are the folders `disparity/S/left` holding .pfm files; frame t makes the
//    pair (t, t+1) when frame t+1's disparity exists (the last frame has no second frame).
//    Pairs are named "S/%04d", e.g. "TRAIN/A/0000/0006".
// 2. The FlyingThings3D subset ("DispNet/FlowNet2.0 dataset subsets"), which HPLFlowNet's
//    preprocessing reads. `dir` holds train/ and val/ (or is one of them); per split:
//      disparity/left/<id>.pfm                          required
//      disparity_change/left/into_future/<id>.pfm       required; every such file is a pair
//      flow/left/into_future/<id>.flo                   required
//      disparity_occlusions/left/<id>.png               optional: non-zero = occluded
//      flow_occlusions/left/into_future/<id>.png        optional: non-zero = occluded
//      image_clean/left/<id>.png                        optional: colours of pc1 (load_rgb; the
//                                                       next id may be another scene, so pc2
//                                                       gets none)
//    Pairs are named "<split>/<id>" (or "<id>" when `dir` is a split folder).
// An absent occlusion map counts every pixel as visible for it. Kept pixels: unoccluded in both
// maps, disparity and disparity + change > 0 and finite, and z < max_depth_m in both clouds
// (HPLFlowNet's 35 m), in row-major pixel order.
//
// HPL layout read by LoadFlyingThingsHplPairs: `dir`/{train,val}/<id>/pc1.npy, pc2.npy, float32
// (N,3) (any float dtype is accepted), or `dir` itself a split folder holding <id>/ folders, or a
// single <id>/ folder.
//
// Sampling (n_points > 0, PointPWC's 8,192): pc1 takes n random indices (without replacement when
// the cloud has at least n points, else every point once plus random repeats); flow is computed
// before sampling and follows pc1. With resample_pc2 (PointPWC) pc2 takes its own independent
// random indices, so pc2 no longer corresponds to pc1; otherwise pc2 takes pc1's indices and stays
// aligned. Random indices come from a SplitMix64 stream seeded by (seed, pair name): the same
// pairs on any machine and thread count.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/geometry.h"
#include "core/sequence.h"

namespace lt3d {

// The HPLFlowNet / PointPWC camera of FlyingThings3D.
inline constexpr double kFlyingThingsFocalPx = 1050.0;
inline constexpr double kFlyingThingsCx = 479.5;
inline constexpr double kFlyingThingsCy = 269.5;
inline constexpr double kFlyingThingsBaseline = 1.0;
inline constexpr int kFlyingThingsWidth = 960;
inline constexpr int kFlyingThingsHeight = 540;

struct FlyingThingsOptions {
  // Which part of the data, case-insensitive: "train", "val" or "test" (val = test), or empty for
  // all. The release matches it against the first component of the scene path (TRAIN, TEST); the
  // subset and HPL layouts against their train/ and val/ folders.
  std::string split;
  size_t max_pairs = 0;       // at most this many pairs, in sorted order (0 = all)
  int n_points = 0;           // sample each cloud to this many points (0 = keep every point)
  bool resample_pc2 = true;   // pc2 sampled with its own indices (PointPWC) when n_points > 0
  uint64_t seed = 0;          // seed of the sampling
  double max_depth_m = 35.0;  // release conversion: keep z < this in both clouds
  bool load_rgb = false;      // release conversion: colours of pc1/pc2 from frames_cleanpass

  // Empty when usable, else what is wrong.
  std::string Validate() const;
};

// One frame of camera_data.txt, converted from Blender (y up, looking along -z) to OpenCV axes:
// world_from_cam_cv = world_from_cam_blender * diag(1, -1, -1, 1). The world frame is kept.
struct FlyingThingsCameraFrame {
  int frame = 0;
  Rigid3 world_from_left;
  Rigid3 world_from_right;
};

// Parses camera_data.txt: per frame a line "Frame <id>", a line "L" + 16 numbers and a line
// "R" + 16 numbers (row-major 4x4 world_from_cam, Blender axes). FormatError naming the file and
// line on anything else (missing numbers, a non-rigid matrix, a repeated frame).
std::map<int, FlyingThingsCameraFrame> ParseFlyingThingsCameraData(
    const std::string& text, const std::string& name_for_errors);
std::map<int, FlyingThingsCameraFrame> ReadFlyingThingsCameraData(
    const std::filesystem::path& path);

// Back-projects every pixel of a disparity map (CV_32FC1, top row first) with the FlyingThings3D
// camera: a CV_32FC3 map of (x, y, z) in OpenCV axes, NaN where the disparity is not > 0 and
// finite.
cv::Mat FlyingThingsBackProject(const cv::Mat& disparity);

// The scene-flow pair of one frame: disparity (CV_32FC1), disparity_change (CV_32FC1) and optical
// flow (CV_32FC2 u, v, or CV_32FC3 u, v, 0) of frame 1; occluded (CV_8UC1, non-zero = occluded,
// or empty = all visible). rgb1/rgb2 (CV_8UC3, or empty) give colours: rgb1 at the pixel, rgb2
// (used only with rgb1) at the nearest pixel of (u + flow_u, v + flow_v). Points are in row-major
// pixel order, before sampling. InvalidArgument naming `name` when the maps disagree in size or
// type.
SceneFlowPair FlyingThingsFrameToPair(const std::string& name,
                                      const cv::Mat& disparity,
                                      const cv::Mat& disparity_change,
                                      const cv::Mat& optical_flow,
                                      const cv::Mat& occluded,
                                      const cv::Mat& rgb1,
                                      const cv::Mat& rgb2,
                                      double max_depth_m);

// Pairs of the release or subset layout under `dir` (above), sorted by name. IoError when no
// pair is found or a required file is missing, FormatError naming the file when one is malformed.
std::vector<SceneFlowPair> LoadFlyingThingsPairs(const std::filesystem::path& dir,
                                                 const FlyingThingsOptions& options = {});

// Pairs of the HPL preprocessed form under `dir` (layout above), named "<split>/<id>" (or "<id>"
// when `dir` is a split or sample folder), sorted. FormatError naming the file when pc1/pc2 are
// not (N,3) float arrays of the same length.
std::vector<SceneFlowPair> LoadFlyingThingsHplPairs(const std::filesystem::path& dir,
                                                    const FlyingThingsOptions& options = {});

// Samples a pair to `options.n_points` as described above (no-op when n_points is 0).
SceneFlowPair SampleSceneFlowPair(const SceneFlowPair& pair, const FlyingThingsOptions& options);

}  // namespace lt3d
