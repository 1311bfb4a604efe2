// The loader registry: one entry per on-disk format, and the entry points every command uses to
// turn a DataSpec (data_spec.h) into core types — ListSequences / OpenSequence for point-tracking
// formats, OpenSceneFlowPairs for scene-flow formats. Frames of an opened Sequence are loaded
// lazily, one frame per FrameSource::Load call.
//
// Sequence names: ListSequences returns the names of the videos a spec names (one for a single
// video, every video for a split or dataset root); each name is the Sequence::name of that video
// (e.g. "test/ani11" for PointOdyssey) and is accepted by OpenSequence. OpenSequence with an empty
// name opens the spec's only video and throws InvalidArgument when it names several.
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "core/sequence.h"
#include "loaders/data_spec.h"

namespace lt3d {

enum class DataKind {
  kTracks,     // videos with cameras and GT point tracks (Sequence)
  kSceneFlow,  // pairs of point clouds with GT flow (SceneFlowPair)
  kBoth,       // either, depending on the file (hdf5, synth presets)
};

// One video found under a spec's path.
struct VideoEntry {
  std::string name;            // Sequence::name of the video
  std::filesystem::path path;  // what `open` takes (folder or file)
};

struct LoaderInfo {
  std::string name;         // the spec's FORMAT, e.g. "pointodyssey"
  std::string description;  // one line for `lt3d data formats`
  DataKind kind = DataKind::kTracks;
  // True when the file or folder looks like this format; cheap, never throws.
  std::function<bool(const std::filesystem::path&)> detect;
  // Track formats: the videos under a path (a single video or a split/root folder).
  std::function<std::vector<VideoEntry>(const std::filesystem::path&)> list;
  // Track formats: opens one video listed by `list`.
  std::function<Sequence(const VideoEntry&)> open;
  // Optional: the video named `name` under a path without listing them all (nullopt when this
  // shortcut does not find it; OpenSequence then searches the list).
  std::function<std::optional<VideoEntry>(const std::filesystem::path&, const std::string& name)>
      find;
  // Scene-flow formats: at most max_pairs pairs (0 = all), in a deterministic order.
  std::function<std::vector<SceneFlowPair>(const std::filesystem::path&, size_t max_pairs)>
      open_pairs;
};

// Every registered loader, in KnownFormats() order.
const std::vector<LoaderInfo>& Loaders();
// The loader named `format`; throws InvalidArgument listing the known names otherwise.
const LoaderInfo& FindLoader(const std::string& format);

// The names of the videos `spec` names (sorted). Throws InvalidArgument for a scene-flow-only
// format, FormatError/IoError when the data are malformed or missing.
std::vector<std::string> ListSequences(const DataSpec& spec);
// Opens one video (see the naming rules above); frames are lazy.
Sequence OpenSequence(const DataSpec& spec, const std::string& sequence_name = "");
// Loads scene-flow pairs: flyingthings, flyingthings-hpl, hdf5 files of kind "sceneflow" and synth
// presets that make pairs. At most max_pairs pairs (0 = all). Throws InvalidArgument for a
// track-only format.
std::vector<SceneFlowPair> OpenSceneFlowPairs(const DataSpec& spec, size_t max_pairs = 0);

}  // namespace lt3d
