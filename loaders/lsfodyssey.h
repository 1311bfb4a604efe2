// LSFOdyssey / SceneTracker 3D tracking samples (formats.md section 2), a format derived from
// PointOdyssey. One folder per video:
//   track.npz  'track_g' (T,N,5) float32: pixel x, pixel y, planar z-depth in metres, visible
//              (0/1), valid (0/1). x, y are used as OpenCV pixel coordinates (the real sample's
//              K has cx = 480 at 960 px, and sampling deps at (x, y) or at (x - 0.5, y - 0.5)
//              matches z equally well on it, so the half-pixel convention is unverified)
//   deps.npz   'deps' (T,1,H,W) float16 planar depth in metres (0 / non-finite = none)
//   intris.npz 'intris' (1,T,3,3) intrinsics, 'extris' (1,T,4,4) cam_from_world (OpenCV);
//              (T,3,3) / (T,4,4) are accepted too
//   rgb.mp4    the T RGB frames
// Conversion to lt3d: the GT world point is world_from_cam * unproject(x, y, z) with that frame's
// K; a point is valid when its valid flag is set and x, y, z are finite with z > 0, and occluded
// unless it is valid and visible. Queries are each track's first visible valid frame ('first').
// Frames are lazy: the video is decoded sequentially by one cached capture (a mutex serialises
// callers; asking for an earlier frame reopens the file and skips forward), and deps.npz, one
// compressed array, is decompressed on the first depth request and kept as float16.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/sequence.h"

namespace lt3d {

struct LsfOdysseyOptions {
  bool load_depth = true;  // frames carry deps.npz depth
};

// True when `dir` holds track.npz.
bool IsLsfOdysseySequence(const std::filesystem::path& dir);
// The sequence folders under `path` (itself, its sub-folders, or those of each split), sorted.
std::vector<std::filesystem::path> FindLsfOdysseySequences(const std::filesystem::path& path);
// "split/seq" when the folder's parent is train, val or test, else the folder name.
std::string LsfOdysseySequenceName(const std::filesystem::path& seq_dir);

// Loads cameras and GT tracks; frames load lazily. Throws IoError for missing files and
// FormatError naming the sequence, the file and the key for malformed ones.
Sequence LoadLsfOdysseySequence(const std::filesystem::path& seq_dir,
                                const LsfOdysseyOptions& options = {});

}  // namespace lt3d
