// The project-canonical HDF5 files (formats.md section 7; full schema in docs/hdf5_schema.md):
// one file per sequence, per prediction or per set of scene-flow pairs, readable with h5py.
//
// Schema version 1. Root attributes (all files):
//   lt3d_schema_version  int32 scalar, 1
//   kind                 "sequence" | "prediction" | "sceneflow"
//   source_format        e.g. "synth", "pointodyssey" (predictions: the method name)
//   name                 sequence name (predictions: the video they were made for)
//   units                "metres"
//   pixel_convention     "opencv: centre of top-left pixel is (0,0)"
//   camera_convention    "opencv: x right, y down, z forward; cam_from_world maps world to camera"
// Sequence files:
//   /camera              attrs width, height (int32)
//   /camera/K            (T,3,3) float64
//   /camera/cam_from_world (T,4,4) float64
//   /frames/rgb          (T,H,W,3) uint8, RGB order
//   /frames/depth        (T,H,W) float32, planar z in metres (optional)
//   /frames/mask         (T,H,W) int32 instance ids (optional)
//   /frames/normals      (T,H,W,3) float32 world-frame normals (optional)
//   (frames are chunked one frame per chunk, shuffle + gzip)
//   /tracks              GT tracks when the sequence has them (see below)
// Track groups (/tracks in sequences and predictions):
//   attrs query_mode ("first" | "strided")
//   xyz (N,T,3) float32 world, uv (N,T,2) float32 pixels, occluded (N,T) uint8,
//   valid (N,T) uint8, query_frame (N,) int32, query_xyz (N,3) float32, query_uv (N,2) float32
// Prediction files: root attr method; /tracks plus optional /tracks/occlusion_score (N,T) float32.
// Scene-flow files: root attr num_pairs; groups /pairs/000000, /pairs/000001, ... each with attr
//   name, datasets pc1 (N1,3), flow (N1,3), pc2 (N2,3) float32, optional rgb1 (N1,3), rgb2 (N2,3)
//   float32 in [0,1], valid (N1,) uint8, and optional K (3,3) float64 with attrs width, height.
//
// Readers validate the schema version, the required datasets, dtypes and shapes, and throw a
// one-line FormatError naming the file, the dataset and what was expected. Writers go through
// AtomicFile, so an interrupted write leaves no output. All lt3d HDF5 calls are serialised by one
// process-wide mutex, since HDF5 is only thread-safe when built so; frames written by this
// module are fetched as raw chunks under it and decompressed outside it, so threads loading
// frames decode in parallel.
#pragma once

#include <filesystem>
#include <mutex>
#include <string>
#include <vector>

#include "core/sequence.h"
#include "core/tracks.h"

namespace lt3d {

inline constexpr int kHdf5SchemaVersion = 1;

struct Hdf5WriteOptions {
  // gzip level of the frame and track datasets, 0 (none) to 9.
  int gzip_level = 4;
  // Shows a progress bar labelled with this text while frames are written; empty = none.
  std::string progress_label;
  // Recorded as /tracks attribute query_mode in prediction files (sequences record their own).
  QueryMode query_mode = QueryMode::kFirst;

  // Empty when valid, else what is wrong.
  std::string Check() const;
};

// The root attributes of an lt3d HDF5 file.
struct Hdf5Header {
  int schema_version = 0;
  std::string kind;  // "sequence" | "prediction" | "sceneflow"
  std::string source_format;
  std::string name;
};

// Writes `seq` (cameras, all frames, GT tracks when present). Frames are pulled from seq.frames
// one at a time, so only one frame is in memory. Throws InvalidArgument when a frame's size or
// type does not match the sequence, and IoError when the file cannot be written.
void WriteSequenceHdf5(const std::filesystem::path& path,
                       const Sequence& seq,
                       const Hdf5WriteOptions& options = {});

// Which optional frame images a sequence read decodes. A skipped image is still checked when the
// file is opened (shape and type) but its frames come back empty: for callers that never read it
// (of a 480x270 PointOdyssey-like frame, the normals are 60% of the bytes to inflate).
struct SequenceReadOptions {
  bool mask = true;
  bool normals = true;
};

// Reads cameras and GT tracks; seq.frames reads frame t from the file on demand (one hyperslab
// per dataset). The returned FrameSource keeps the file open and is safe to call from threads.
Sequence ReadSequenceHdf5(const std::filesystem::path& path, const SequenceReadOptions& options = {});

void WritePredictionHdf5(const std::filesystem::path& path,
                         const Prediction& prediction,
                         const std::string& video_name,
                         const Hdf5WriteOptions& options = {});
// `video_name`, when given, receives the root attribute name.
Prediction ReadPredictionHdf5(const std::filesystem::path& path, std::string* video_name = nullptr);

// Reads the /tracks group of a sequence or prediction file without touching the frames.
// `query_mode`, when given, receives the group's query_mode attribute.
TrackSet ReadTrackSetHdf5(const std::filesystem::path& path, QueryMode* query_mode = nullptr);

void WriteSceneFlowPairsHdf5(const std::filesystem::path& path,
                             const std::vector<SceneFlowPair>& pairs,
                             const Hdf5WriteOptions& options = {});
std::vector<SceneFlowPair> ReadSceneFlowPairsHdf5(const std::filesystem::path& path);

// Reads the root attributes. Throws FormatError when the file is not an lt3d HDF5 file (no
// lt3d_schema_version) or its schema is newer than this build reads.
Hdf5Header ReadHdf5Header(const std::filesystem::path& path);
// True when `path` is an HDF5 file carrying the lt3d_schema_version attribute; never throws.
bool IsLt3dHdf5(const std::filesystem::path& path);

// "first" / "strided" and back; ParseQueryMode throws FormatError on other text.
std::string QueryModeName(QueryMode mode);
QueryMode ParseQueryMode(const std::string& text);

// The process-wide lock every lt3d HDF5 call holds (code that calls the HDF5 API directly
// alongside lt3d readers should hold it too).
std::recursive_mutex& Hdf5Mutex();

}  // namespace lt3d
