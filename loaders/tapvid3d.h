// TAPVid-3D (google-deepmind/tapnet, tapvid3d; formats.md section 6): one .npz per video, written
// with np.savez (loads without pickle):
//   images_jpeg_bytes |S<maxlen> (T,)  one JPEG per frame (trailing zero padding is tolerated)
//   queries_xyt       (N,3) float64    query pixel x, pixel y and frame t
//   tracks_XYZ        (T,N,3) float64  metres, in each frame's camera frame (OpenCV axes)
//   visibility        (T,N) bool
//   fx_fy_cx_cy       (4,) float64     one pinhole camera for the whole video, at the resolution
//                                      of the stored JPEGs
//   extrinsics_w2c    (T,4,4)          cam_from_world, drivetrack only; identity when absent, so
//                                      the "world" of ADT and Panoptic Studio videos is each
//                                      frame's own camera frame
// The source dataset comes from the file name: a `tapvid3d_` prefix is drivetrack (Waymo Open),
// a name containing `Lite` or `Apartment` is adt (Aria Digital Twin), anything else is pstudio
// (Panoptic Studio). Any float dtype is accepted where float64 is written.
//
// Conversion to lt3d: xyz in world = inverse(extrinsics_w2c[t]) * tracks_XYZ[t]; uv is the
// projection of tracks_XYZ with fx_fy_cx_cy (the same pixel convention as queries_xyt, which the
// release does not state beyond "pixels"); valid = finite with Z > 0; occluded = !visibility or
// invalid. Queries come from queries_xyt (frame = round(t), uv = (x, y), xyz = the track's world
// point at that frame), query_mode kStrided. TAPVid-3D has no depth maps: frames carry rgb only
// and their depth Mat is empty. The JPEG bytes stay in memory (compressed) and one frame is
// decoded per Load(t).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/sequence.h"

namespace lt3d {

enum class TapVid3dSource { kAdt, kDriveTrack, kPStudio };

// "adt", "drivetrack", "pstudio".
std::string TapVid3dSourceName(TapVid3dSource source);
// The source a video file comes from, by its name (rules above).
TapVid3dSource TapVid3dSourceFromFileName(const std::filesystem::path& path);

// True when `path` is an .npz archive holding tracks_XYZ; never throws.
bool IsTapVid3dFile(const std::filesystem::path& path);
// The .npz files of `path`: itself when it is a file, else the .npz files in it and in its
// sub-folders (adt/, drivetrack/, pstudio/ in the release), sorted by path.
std::vector<std::filesystem::path> FindTapVid3dFiles(const std::filesystem::path& path);
// "<source>/<file stem>", e.g. "drivetrack/tapvid3d_10017090168044687777_6380_000_6400_000_1_1".
std::string TapVid3dSequenceName(const std::filesystem::path& path);

// Loads one video. Throws IoError when the file cannot be read and FormatError naming the file
// and the key when a key is missing or has the wrong shape, or a JPEG does not decode.
Sequence LoadTapVid3dSequence(const std::filesystem::path& path);

}  // namespace lt3d
