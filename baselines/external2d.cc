#include "baselines/external2d.h"

#include <cmath>
#include <utility>

#include <fmt/format.h>

#include "core/error.h"
#include "core/hdf5_io.h"
#include "core/npz.h"

namespace lt3d {
namespace {

const char kExpectedKeys[] =
    "expected 'tracks' (N, T, 2) with 'occluded' or 'visibles' (N, T), or CoTracker's "
    "'pred_tracks' (1, T, N, 2) with 'pred_visibility' (1, T, N)";

bool ShapeIs(const NpyArray& a, std::initializer_list<size_t> shape) {
  return a.shape == std::vector<size_t>(shape);
}

NpyArray ReadNumeric(const NpzReader& npz, const std::string& file, const std::string& key) {
  NpyArray a = npz.Read(key);
  ExpectNumeric(a, fmt::format("{}: '{}'", file, key));
  return a;
}

// Flags of a (rows, cols) array in C order: value > 0.5 is true.
std::vector<uint8_t> Flags(const NpyArray& a) {
  std::vector<uint8_t> flags;
  for (const double x : a.ToDouble()) flags.push_back(x > 0.5 ? 1 : 0);
  return flags;
}

TrackSet ReadNpzTracks(const std::filesystem::path& path) {
  const std::string file = path.string();
  const NpzReader npz(path);
  TrackSet tracks;
  if (npz.Has("tracks")) {
    const NpyArray xy = ReadNumeric(npz, file, "tracks");
    LT3D_CHECK_INPUT(xy.shape.size() == 3 && xy.shape[2] == 2,
                     FormatError,
                     "{}: 'tracks' has shape {}, expected (N, T, 2)",
                     file,
                     xy.DescribeShape());
    const size_t n = xy.shape[0], t = xy.shape[1];
    const bool has_occluded = npz.Has("occluded");
    LT3D_CHECK_INPUT(
        has_occluded || npz.Has("visibles"),
        FormatError,
        "{}: has 'tracks' but neither 'occluded' nor 'visibles' (expected (N, T) = ({}, {}))",
        file,
        n,
        t);
    const std::string key = has_occluded ? "occluded" : "visibles";
    const NpyArray flag_array = ReadNumeric(npz, file, key);
    LT3D_CHECK_INPUT(ShapeIs(flag_array, {n, t}),
                     FormatError,
                     "{}: '{}' has shape {}, expected (N, T) = ({}, {}) as 'tracks'",
                     file,
                     key,
                     flag_array.DescribeShape(),
                     n,
                     t);
    tracks.Resize(static_cast<int>(n), static_cast<int>(t));
    tracks.uv = xy.ToFloat();
    tracks.occluded = Flags(flag_array);
    if (!has_occluded) {
      for (uint8_t& f : tracks.occluded) f = f ? 0 : 1;
    }
  } else if (npz.Has("pred_tracks")) {
    const NpyArray xy = ReadNumeric(npz, file, "pred_tracks");
    const bool batched = xy.shape.size() == 4;
    LT3D_CHECK_INPUT((batched && xy.shape[0] == 1 && xy.shape[3] == 2) ||
                         (xy.shape.size() == 3 && xy.shape[2] == 2),
                     FormatError,
                     "{}: 'pred_tracks' has shape {}, expected (1, T, N, 2) or (T, N, 2)",
                     file,
                     xy.DescribeShape());
    const size_t t = xy.shape[batched ? 1 : 0], n = xy.shape[batched ? 2 : 1];
    LT3D_CHECK_INPUT(
        npz.Has("pred_visibility"),
        FormatError,
        "{}: has 'pred_tracks' but no 'pred_visibility' (expected (1, T, N) = (1, {}, {}))",
        file,
        t,
        n);
    const NpyArray vis = ReadNumeric(npz, file, "pred_visibility");
    LT3D_CHECK_INPUT(
        ShapeIs(vis, {1, t, n}) || ShapeIs(vis, {t, n}),
        FormatError,
        "{}: 'pred_visibility' has shape {}, expected (1, T, N) = (1, {}, {}) as 'pred_tracks'",
        file,
        vis.DescribeShape(),
        t,
        n);
    tracks.Resize(static_cast<int>(n), static_cast<int>(t));
    const std::vector<float> xy_tn = xy.ToFloat();
    const std::vector<uint8_t> visible_tn = Flags(vis);
    for (size_t i = 0; i < n; ++i) {
      for (size_t s = 0; s < t; ++s) {
        const size_t src = s * n + i, dst = tracks.Index(static_cast<int>(i), static_cast<int>(s));
        tracks.uv[2 * dst] = xy_tn[2 * src];
        tracks.uv[2 * dst + 1] = xy_tn[2 * src + 1];
        tracks.occluded[dst] = visible_tn[src] ? 0 : 1;
      }
    }
  } else {
    std::string keys;
    for (const std::string& k : npz.Keys()) keys += (keys.empty() ? "'" : ", '") + k + "'";
    throw FormatError(fmt::format("{}: no 2D tracks ({}); keys present: {}",
                                  file,
                                  kExpectedKeys,
                                  keys.empty() ? "none" : keys));
  }
  for (int i = 0; i < tracks.num_tracks; ++i) {
    for (int s = 0; s < tracks.num_frames; ++s) {
      const size_t k = tracks.Index(i, s);
      LT3D_CHECK_INPUT(std::isfinite(tracks.uv[2 * k]) && std::isfinite(tracks.uv[2 * k + 1]),
                       FormatError,
                       "{}: track {} has a non-finite position at frame {}",
                       file,
                       i,
                       s);
    }
  }
  return tracks;
}

}  // namespace

CoordConvention ParseCoordConvention(const std::string& name) {
  if (name == "pixel") return CoordConvention::kPixel;
  if (name == "raster") return CoordConvention::kRaster;
  if (name == "normalized") return CoordConvention::kNormalized;
  throw InvalidArgument(fmt::format(
      "unknown coordinate convention '{}' (expected pixel, raster or normalized)", name));
}

std::string CoordConventionName(CoordConvention coords) {
  switch (coords) {
    case CoordConvention::kPixel:
      return "pixel";
    case CoordConvention::kRaster:
      return "raster";
    case CoordConvention::kNormalized:
      return "normalized";
  }
  return "pixel";
}

TrackSet ReadExternalTracks2D(const std::filesystem::path& path,
                              CoordConvention coords,
                              int width,
                              int height) {
  LT3D_CHECK_INPUT(
      std::filesystem::is_regular_file(path), IoError, "{}: no such file", path.string());
  if (path.extension() != ".npz" && IsLt3dHdf5(path)) {
    LT3D_CHECK_INPUT(coords == CoordConvention::kPixel,
                     InvalidArgument,
                     "{}: canonical HDF5 predictions are in OpenCV pixels; the '{}' convention "
                     "applies to .npz files only",
                     path.string(),
                     CoordConventionName(coords));
    Prediction prediction = ReadPredictionHdf5(path);
    TrackSet tracks(prediction.tracks.num_tracks, prediction.tracks.num_frames);
    tracks.uv = std::move(prediction.tracks.uv);
    tracks.occluded = std::move(prediction.tracks.occluded);
    return tracks;
  }
  LT3D_CHECK_INPUT(path.extension() == ".npz",
                   FormatError,
                   "{}: neither an .npz archive nor an lt3d prediction HDF5 file",
                   path.string());
  TrackSet tracks = ReadNpzTracks(path);
  const float scale_u = coords == CoordConvention::kNormalized ? static_cast<float>(width) : 1.f;
  const float scale_v = coords == CoordConvention::kNormalized ? static_cast<float>(height) : 1.f;
  const float offset = coords == CoordConvention::kPixel ? 0.f : -0.5f;
  for (size_t k = 0; k < tracks.uv.size(); k += 2) {
    tracks.uv[k] = tracks.uv[k] * scale_u + offset;
    tracks.uv[k + 1] = tracks.uv[k + 1] * scale_v + offset;
  }
  return tracks;
}

External2DTracker::External2DTracker(std::filesystem::path path, CoordConvention coords)
    : path_(std::move(path)), coords_(coords) {}

TrackSet External2DTracker::Track(const Sequence& seq, const TrackSet& queries) const {
  const int num_frames = seq.NumFrames();
  CheckQueries(queries, num_frames, "external 2D tracks for " + seq.name);
  const TrackSet file_tracks = ReadExternalTracks2D(path_, coords_, seq.width, seq.height);
  LT3D_CHECK_INPUT(file_tracks.num_tracks == queries.num_tracks,
                   FormatError,
                   "{}: {} tracks, but sequence {} has {} GT queries",
                   path_.string(),
                   file_tracks.num_tracks,
                   seq.name,
                   queries.num_tracks);
  LT3D_CHECK_INPUT(file_tracks.num_frames == num_frames,
                   FormatError,
                   "{}: {} frames, but sequence {} has {}",
                   path_.string(),
                   file_tracks.num_frames,
                   seq.name,
                   num_frames);
  TrackSet out = InitTracks2D(queries, num_frames);
  out.uv = file_tracks.uv;
  out.occluded = file_tracks.occluded;
  return out;
}

}  // namespace lt3d
