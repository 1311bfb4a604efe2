// Writes a Sequence (from the synthetic generator or any loader) as one TAPVid-3D .npz that
// loaders/tapvid3d.h reads (formats.md section 6), written with the keys and dtypes of np.savez:
//   images_jpeg_bytes |S<n> (T,) JPEG per frame, queries_xyt (N,3) float64 (query uv, frame),
//   tracks_XYZ (T,N,3) float64 in each frame's camera frame, visibility (T,N) bool (valid and not
//   occluded), fx_fy_cx_cy (4,) float64, and extrinsics_w2c (T,4,4) float64 = cam_from_world
//   (only drivetrack videos have it in the release; without it the world is each frame's camera).
// TAPVid-3D has one camera per video: every frame's intrinsics must equal frame 0's. Tracks
// without a query (query_frame < 0, never visible) cannot be expressed and are dropped. The loader
// derives the source (adt / drivetrack / pstudio) from the file name, so name the file as the
// release would (e.g. a `tapvid3d_` prefix for drivetrack). The file is written atomically.
#pragma once

#include <filesystem>
#include <string>

#include "core/sequence.h"

namespace lt3d::synth {

struct TapVid3dWriteOptions {
  int jpeg_quality = 95;
  bool write_extrinsics = true;  // extrinsics_w2c (else the poses are lost)

  // Empty when valid, else what is wrong.
  std::string Validate() const;
};

// Writes `seq` to `path` (.npz). InvalidArgument for a sequence without GT tracks, with
// intrinsics that change over time or frames of the wrong size or type; IoError when the file
// cannot be written.
void WriteTapVid3d(const Sequence& seq,
                   const std::filesystem::path& path,
                   const TapVid3dWriteOptions& options = {});

}  // namespace lt3d::synth
