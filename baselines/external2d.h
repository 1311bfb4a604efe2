// 2D predictions of an external tracker (TAPIR, CoTracker, any other) read from its output file,
// so that it can be lifted to 3D like the built-in 2D trackers.
//
// Accepted files:
// - .npz with `tracks (N,T,2)` (x, y) and either `occluded (N,T)` or `visibles (N,T)` (TAPIR /
//   TAP-Vid layout);
// - .npz with CoTracker's `pred_tracks (1,T,N,2)` or `(T,N,2)` and `pred_visibility (1,T,N)` or
//   `(T,N)`;
// - the canonical prediction HDF5 (core/hdf5_io.h), whose uv are OpenCV pixels by its schema.
// Occlusion / visibility arrays may be bool, integer or float (probabilities): a value > 0.5
// counts as true.
//
// Coordinate conventions of the npz x, y (converted to OpenCV pixels, centre of the top-left
// pixel at (0, 0)):
// - pixel: already OpenCV pixels;
// - raster: pixel centres at 0.5 (TAP-Vid): u = x - 0.5;
// - normalized: [0, 1] raster over the image: u = x * W - 0.5, v = y * H - 0.5.
#pragma once

#include <filesystem>
#include <string>

#include "baselines/tracker2d.h"

namespace lt3d {

enum class CoordConvention { kPixel, kRaster, kNormalized };

// "pixel", "raster" or "normalized"; InvalidArgument naming the accepted values otherwise.
CoordConvention ParseCoordConvention(const std::string& name);
std::string CoordConventionName(CoordConvention coords);

// Reads the file's tracks as a TrackSet (uv in OpenCV pixels, occluded, valid = 1, no queries
// set). `width` x `height` is the image size the normalized convention refers to. FormatError
// naming the file and the expected keys / shapes for a malformed file; InvalidArgument for an HDF5
// file read with a convention other than pixel.
TrackSet ReadExternalTracks2D(const std::filesystem::path& path,
                              CoordConvention coords,
                              int width,
                              int height);

// A Tracker2D that returns the tracks of a file (ReadExternalTracks2D), after checking that it
// has one track per query and one frame per sequence frame.
class External2DTracker : public Tracker2D {
 public:
  External2DTracker(std::filesystem::path path, CoordConvention coords);
  std::string Name() const override { return "external"; }
  TrackSet Track(const Sequence& seq, const TrackSet& queries) const override;

 private:
  std::filesystem::path path_;
  CoordConvention coords_;
};

}  // namespace lt3d
