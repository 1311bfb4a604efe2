// PointOdyssey (Zheng et al. 2023) sequences in the released layout (formats.md section 1).
//
// Layout: <root>/{train,val,test}/<seq>/ with
//   rgbs/rgb_%05d.jpg        8-bit RGB frames, 0-based (960x540 in the release)
//   depths/depth_%05d.png    uint16 planar z-depth: depth_m = png / 65535 * 1000 (one step is about
//                            15.3 mm; the writer stores clip(d, 0, 1000) * 65535 / 1000 truncated,
//                            so 0 means "no depth" and 65535 means 1000 m or more)
//   masks/mask_%05d.png      instance ids (optional): a 1-channel PNG holds the id itself, a
//                            3-channel one the id r * 65536 + g * 256 + b (unverified for releases)
//   normals/normal_%05d.jpg  normals as (c / 127.5 - 1) (optional, loaded on request only: the
//                            release does not say in which frame they are, unverified)
//   anno.npz (v1.1+)         trajs_2d (S,N,2) pixels, trajs_3d (S,N,3) world metres, visibs (S,N),
//                            valids (S,N), intrinsics (S,3,3), extrinsics (S,4,4) = cam_from_world
//                            (OpenCV); float16/32/64, bool or uint8 accepted. A missing `valids`
//                            means every finite point is valid.
//   annotations.npz (v1.0)   the same keys but a single `visibilities` (S,N) instead of visibs and
//                            valids: 0 occluded or out of frame, 1 visible, 2 invalid depth, so
//                            valid = vis < 2 and visible = vis == 1.
//   info.npz                 ignored (its trajs_3d holds the shape of the tracks, not the tracks).
// Conversion to lt3d (formats.md section 0): tracks are transposed from [S][N] to track-major
// [N][T]; points with inf/nan coordinates are invalid and occluded (their coordinates become 0);
// trajs_2d is used as given, as OpenCV pixel coordinates (the release's K has cx = 480 at 960 px;
// whether its pixel centres are at integers or at +0.5 is unverified: at most half a pixel against
// the image grid). Queries are each track's first visible valid frame, frame 0 for the tracks
// visible there ('first' mode). The image size is read from rgb_00000.jpg and K from the file,
// never assumed. Frames are decoded lazily, one frame per Load(t): sequences of 4,000 frames exist.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/sequence.h"

namespace lt3d {

struct PointOdysseyOptions {
  bool load_depth = true;     // depths/ (when the folder exists)
  bool load_masks = true;     // masks/ (when the folder exists)
  bool load_normals = false;  // normals/ (when the folder exists), see the header comment
};

// True when `dir` is a PointOdyssey sequence folder (holds anno.npz or annotations.npz).
bool IsPointOdysseySequence(const std::filesystem::path& dir);
// The sequence folders under `path`: `path` itself when it is a sequence, its sub-folders that are
// sequences when it is a split, and those of every split when it is the dataset root. Sorted.
std::vector<std::filesystem::path> FindPointOdysseySequences(const std::filesystem::path& path);
// "split/seq" when the folder's parent is train, val, test or sample, else "seq".
std::string PointOdysseySequenceName(const std::filesystem::path& seq_dir);

// Loads cameras and GT tracks; frames load lazily. Throws IoError for missing files and
// FormatError naming the sequence, the file and the key for malformed annotations.
Sequence LoadPointOdysseySequence(const std::filesystem::path& seq_dir,
                                  const PointOdysseyOptions& options = {});

}  // namespace lt3d
