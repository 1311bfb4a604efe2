// Readers of tracker predictions for evaluation: one video's prediction file, in any of the layouts
// trackers write, turned into a core Prediction that lines up with that video's GT tracks.
//
// Layouts (auto-detected: HDF5 by its lt3d signature, npz by its keys):
// - canonical prediction HDF5 (core/hdf5_io.h): xyz in the world frame, uv in OpenCV pixels,
//   predicted occlusion, optional occlusion scores;
// - TAP-Vid npz: `tracks (N,T,2)` (x, y) with `occluded (N,T)` or `visibles (N,T)`; 2D only, so
//   xyz is NaN. x, y follow PredictionReadOptions::coords (pixel, raster or normalized, the
//   conventions of baselines/external2d.h);
// - TAPVid-3D npz: `tracks_XYZ (T,N,3)` in each frame's camera frame (metres, OpenCV axes) with
//   `visibility (T,N)`. Converted to the world frame with the GT cameras
//   (x_in_world = world_from_cam[t] * x_in_cam) and projected with the GT intrinsics for uv
//   (NaN behind the camera). With PredictionReadOptions::xyz_frame kWorld the positions are
//   taken as world-frame ones (a 3D tracker that writes world coordinates) and only projected.
// Flag arrays may be bool, integer or float probabilities (> 0.5 is true). The returned tracks
// carry the GT's queries and valid flags (metrics read those from the GT), so that a prediction is
// scored exactly where the GT is defined.
//
// Errors are one line naming the file: a missing file is an IoError; a missing key, a wrong rank or
// a track / frame count that differs from the GT is a FormatError stating the key, the shape found
// and the one expected.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/geometry.h"
#include "core/tracks.h"

namespace lt3d {

enum class PredictionLayout { kHdf5, kTapVid2dNpz, kTapVid3dNpz };

// "hdf5", "tapvid2d-npz", "tapvid3d-npz".
std::string PredictionLayoutName(PredictionLayout layout);
// Whether predictions of this layout carry 3D positions.
inline bool LayoutHasXyz(PredictionLayout layout) {
  return layout != PredictionLayout::kTapVid2dNpz;
}

// Pixel conventions of a 2D npz (the same as baselines/external2d.h's CoordConvention):
// pixel = OpenCV pixels; raster = pixel centres at 0.5 (u = x - 0.5); normalized = [0, 1] over the
// image (u = x * W - 0.5).
enum class PredictionCoords { kPixel, kRaster, kNormalized };
// "pixel", "raster", "normalized"; InvalidArgument naming the accepted values otherwise.
PredictionCoords ParsePredictionCoords(const std::string& name);
std::string PredictionCoordsName(PredictionCoords coords);

// The frame of a TAPVid-3D npz's `tracks_XYZ`: each frame's camera (as TAPVid-3D and its trackers
// write them) or the world frame of the GT cameras.
enum class PointFrame { kCamera, kWorld };
// "camera", "world"; InvalidArgument naming the accepted values otherwise.
PointFrame ParsePointFrame(const std::string& name);
std::string PointFrameName(PointFrame frame);

struct PredictionReadOptions {
  PredictionCoords coords = PredictionCoords::kPixel;  // TAP-Vid npz only
  int width = 0;                                       // image size, for normalized coordinates
  int height = 0;
  // The GT video's cameras (one per frame), for the TAPVid-3D layout.
  std::vector<Camera> cameras;
  PointFrame xyz_frame = PointFrame::kCamera;  // of a TAPVid-3D npz's tracks_XYZ

  // Empty when valid, else what is wrong.
  std::string Validate() const;
};

// Detects the layout of `path` from its signature and keys. IoError when it cannot be read,
// FormatError naming the file and the keys it found when it is none of the layouts above.
PredictionLayout DetectPredictionLayout(const std::filesystem::path& path);

// Reads one video's prediction and checks it against the GT's track and frame counts.
// `layout`, when given, receives the detected layout.
Prediction ReadPredictionFile(const std::filesystem::path& path,
                              const TrackSet& gt_for_shape_checks,
                              const PredictionReadOptions& options,
                              PredictionLayout* layout = nullptr);

}  // namespace lt3d
