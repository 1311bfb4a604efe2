// TAP-Vid 2D (DAVIS, RGB-Stacking, Kinetics; formats.md section 5) read from one .npz per video
// holding the keys of the official pickles:
//   video     (T,H,W,3) uint8 RGB, or (T,) |S<n> JPEG bytes
//   points    (n,T,2) float: normalised raster (x, y) in [0,1] (the centre of the top-left pixel
//             is (0.5/W, 0.5/H))
//   occluded  (n,T) bool
// The pickles convert with one line of numpy (DAVIS is a dict of videos, RGB-Stacking a list):
//   for k, v in pickle.load(open('tapvid_davis.pkl', 'rb')).items(): np.savez(f'{k}.npz', **v)
// (for a list, enumerate it instead of .items()).
//
// Conversion to lt3d: pixels in the OpenCV convention, u = x * W - 0.5, v = y * H - 0.5.
// TAP-Vid 2D has no calibration and no depth: every frame gets the same nominal camera
// (fx = fy = max(W, H), principal point at the image centre, identity pose) only so the Sequence
// is well formed, and GT xyz are 0 — only uv, occluded and valid (all 1) are ground truth. The
// source_format "tapvid2d" tells 3D metrics to refuse such sequences. Queries are each track's
// first visible frame ('first' mode, TAP-Vid's query_mode "first"). The whole video array stays
// in memory as read from the archive (npz members are read whole); one frame is sliced (or
// decoded) per Load(t).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/sequence.h"

namespace lt3d {

// True when `path` is an .npz archive holding `video` and `points`; never throws.
bool IsTapVid2dFile(const std::filesystem::path& path);
// `path` itself when it is a file, else the .npz files in it, sorted.
std::vector<std::filesystem::path> FindTapVid2dFiles(const std::filesystem::path& path);

// Loads one video; the Sequence is named after the file stem. Throws IoError when the file cannot
// be read and FormatError naming the file and the key when a key is missing or malformed.
Sequence LoadTapVid2dSequence(const std::filesystem::path& path);

}  // namespace lt3d
