#include "synth/write_format.h"

#include <algorithm>
#include <system_error>

#include <fmt/format.h>

#include "core/error.h"
#include "core/hdf5_io.h"
#include "synth/scene.h"
#include "synth/synth.h"
#include "synth/write_flyingthings.h"
#include "synth/write_kubric.h"
#include "synth/write_lsfodyssey.h"
#include "synth/write_pointodyssey.h"
#include "synth/write_tapvid3d.h"

namespace lt3d::synth {
namespace fs = std::filesystem;

namespace {

bool IsSceneFlowFormat(const std::string& format) {
  return format == "flyingthings" || format == "flyingthings-hpl";
}

// Formats that store the generator's GT tracks (kubric derives its own on load).
bool StoresTracks(const std::string& format) {
  return format == "pointodyssey" || format == "lsfodyssey" || format == "tapvid3d";
}

int NumQueriedTracks(const Sequence& seq) {
  const std::vector<int>& q = seq.gt->query_frame;
  return static_cast<int>(std::count_if(q.begin(), q.end(), [](int t) { return t >= 0; }));
}

void WriteHdf5(const SynthWriteOptions& options, SynthWriteResult* result) {
  const SynthOptions& scene = options.scene;
  Hdf5WriteOptions write_options;
  if (options.show_progress) write_options.progress_label = "synth " + scene.SequenceName();
  const Sequence seq = GenerateSequence(scene);
  const fs::path path = options.out_dir / (seq.name + ".h5");
  WriteSequenceHdf5(path, seq, write_options);
  result->paths.push_back(path);
  result->num_tracks = seq.gt->num_tracks;
  if (scene.preset == "flyingthings" && scene.num_frames >= 2) {
    const std::vector<SceneFlowPair> pairs = GenerateSceneFlowPairs(scene);
    const fs::path flow_path = options.out_dir / (seq.name + "_sceneflow.h5");
    WriteSceneFlowPairsHdf5(flow_path, pairs, write_options);
    result->paths.push_back(flow_path);
    result->num_pairs = pairs.size();
  }
}

}  // namespace

const std::vector<SynthFormat>& SynthFormats() {
  static const std::vector<SynthFormat> formats = {
      {"pointodyssey", "NAME/ with anno.npz, rgbs/*.jpg, depths/*.png (PointOdyssey v1.1+)"},
      {"kubric", "NAME/ with the raw Kubric MOVi worker files (tracks derived on load)"},
      {"flyingthings",
       "NAME/ in the FlyingThings3D release layout (flyingthings preset camera only)"},
      {"flyingthings-hpl", "NAME/val/%07d/pc1.npy, pc2.npy (HPLFlowNet's preprocessed pairs)"},
      {"tapvid3d", "tapvid3d_NAME.npz (TAPVid-3D, drivetrack-style with extrinsics_w2c)"},
      {"lsfodyssey", "NAME/ with track.npz, deps.npz, intris.npz, rgb.mp4 (SceneTracker)"},
      {"hdf5", "NAME.h5 canonical HDF5 (+ NAME_sceneflow.h5 for the flyingthings preset)"},
  };
  return formats;
}

std::vector<std::string> SynthFormatNames() {
  std::vector<std::string> names;
  for (const SynthFormat& format : SynthFormats()) names.push_back(format.name);
  return names;
}

std::string SynthWriteOptions::Validate() const {
  const std::vector<std::string> names = SynthFormatNames();
  if (std::find(names.begin(), names.end(), format) == names.end()) {
    return fmt::format("unknown format '{}' (expected one of {})", format, fmt::join(names, ", "));
  }
  const std::string why = scene.Validate();
  if (!why.empty()) return "scene options: " + why;
  if (out_dir.empty()) return "no output folder";
  if (format == "flyingthings" && !IsFlyingThingsCamera(scene.CameraIntrinsics())) {
    const Intrinsics k = scene.CameraIntrinsics();
    return fmt::format(
        "format flyingthings needs the FlyingThings3D release camera (960x540, fx = 1050), but "
        "preset {} renders {}x{} with fx = {:g} (use --preset flyingthings at its own size)",
        scene.preset,
        k.width,
        k.height,
        k.fx);
  }
  if (IsSceneFlowFormat(format) && scene.num_frames < 2) {
    return fmt::format("format {} stores scene-flow pairs and needs at least 2 frames (got {})",
                       format,
                       scene.num_frames);
  }
  if (StoresTracks(format) && scene.num_tracks < 1) {
    return fmt::format(
        "format {} stores GT tracks and needs at least 1 (got {})", format, scene.num_tracks);
  }
  return "";
}

std::string SynthWriteResult::Summary() const {
  std::string text =
      fmt::format("{} ({}): {} frames {}x{}", sequence_name, format, num_frames, width, height);
  if (num_tracks > 0) text += fmt::format(", {} GT tracks", num_tracks);
  if (num_pairs > 0) text += fmt::format(", {} scene-flow pairs", num_pairs);
  text += "\n";
  for (const fs::path& path : paths) text += "  " + path.string() + "\n";
  return text + "data spec: " + data_spec + "\n";
}

SynthWriteResult WriteSynthFormat(const SynthWriteOptions& options) {
  const std::string why = options.Validate();
  LT3D_CHECK_INPUT(why.empty(), InvalidArgument, "synth: {}", why);
  std::error_code error;
  fs::create_directories(options.out_dir, error);
  LT3D_CHECK_INPUT(!error,
                   IoError,
                   "{}: cannot create the output folder ({})",
                   options.out_dir.string(),
                   error.message());

  const SynthOptions& scene = options.scene;
  const std::string& format = options.format;
  SynthWriteResult result;
  result.format = format;
  result.sequence_name = scene.SequenceName();
  result.num_frames = scene.num_frames;
  result.width = scene.width;
  result.height = scene.height;
  const fs::path folder = options.out_dir / result.sequence_name;

  if (format == "hdf5") {
    WriteHdf5(options, &result);
  } else if (format == "pointodyssey") {
    const Sequence seq = GenerateSequence(scene);
    WritePointOdyssey(seq, folder);
    result.paths = {folder};
    result.num_tracks = seq.gt->num_tracks;
  } else if (format == "lsfodyssey") {
    const Sequence seq = GenerateSequence(scene);
    LsfOdysseyWriteOptions write_options;
    write_options.fps = scene.fps;
    WriteLsfOdyssey(seq, folder, write_options);
    result.paths = {folder};
    result.num_tracks = seq.gt->num_tracks;
  } else if (format == "tapvid3d") {
    const Sequence seq = GenerateSequence(scene);
    const fs::path path = options.out_dir / ("tapvid3d_" + result.sequence_name + ".npz");
    WriteTapVid3d(seq, path);
    result.paths = {path};
    result.num_tracks = NumQueriedTracks(seq);
  } else if (format == "kubric") {
    KubricWriteOptions write_options;
    write_options.frame_rate = scene.fps;
    write_options.seed = scene.seed;
    WriteKubric(SynthScene(scene), folder, write_options);
    result.paths = {folder};
  } else if (format == "flyingthings") {
    WriteFlyingThings(SynthScene(scene), folder);
    result.paths = {folder};
    result.num_pairs = static_cast<size_t>(scene.num_frames - 1);
  } else {
    const std::vector<SceneFlowPair> pairs = GenerateSceneFlowPairs(scene);
    WriteFlyingThingsHpl(pairs, folder);
    result.paths = {folder};
    result.num_pairs = pairs.size();
  }
  result.data_spec = format + ":" + result.paths.front().string();
  return result;
}

}  // namespace lt3d::synth
