// Writes a Sequence (from the synthetic generator or any loader) as a PointOdyssey sequence folder
// in the released layout that loaders/pointodyssey.h reads (formats.md section 1):
//   rgbs/rgb_%05d.jpg, depths/depth_%05d.png (uint16 = clip(d, 0, 1000) * 65535 / 1000 truncated;
//   no depth, NaN and inf are 0), masks/mask_%05d.png (16-bit ids), normals/normal_%05d.jpg
//   ((n + 1) * 127.5), anno.npz (v1.1+: trajs_2d, trajs_3d, visibs, valids, intrinsics,
//   extrinsics = cam_from_world; float16 by default like PointOdyssey's generator) or, for
//   version 1.0, annotations.npz with visibilities 0 occluded / 1 visible / 2 invalid; and
//   info.npz whose trajs_3d holds the shape (S,N,3).
// Tracks are transposed from lt3d's track-major [N][T] to PointOdyssey's [S][N]; visibs =
// valid and not occluded. Depth, masks and normals are written when the frames have them.
// The folder is written into a temporary sibling and renamed into place at the end (an existing
// folder is replaced), so an interrupted write leaves no partial sequence.
#pragma once

#include <filesystem>
#include <string>

#include "core/sequence.h"

namespace lt3d::synth {

struct PointOdysseyWriteOptions {
  bool float16 = true;       // anno.npz float arrays as float16 (else float32)
  int jpeg_quality = 95;     // rgbs/ and normals/
  bool version_1_0 = false;  // annotations.npz with `visibilities` instead of anno.npz
  bool write_depth = true;
  bool write_masks = true;
  bool write_normals = true;

  // Empty when valid, else what is wrong.
  std::string Validate() const;
};

// Writes `seq` into `seq_dir` (e.g. ROOT/test/<name>). InvalidArgument for a sequence without GT
// tracks, frames of the wrong size or type, or mask ids outside 0..65535; IoError when the
// folder cannot be written.
void WritePointOdyssey(const Sequence& seq,
                       const std::filesystem::path& seq_dir,
                       const PointOdysseyWriteOptions& options = {});

}  // namespace lt3d::synth
