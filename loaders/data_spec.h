// Data specs: the `FORMAT:PATH` strings every lt3d command takes to name its input, and the
// data root that relative paths are resolved against.
//
// Accepted forms (FORMAT may be omitted when the path says it, see GuessFormat):
//   hdf5:x.h5 (or a folder of .h5 files)     pointodyssey:ROOT/test/SEQ | ROOT/test | ROOT
//   lsfodyssey:DIR (or a folder of them)     kubric:DIR
//   tapvid3d:FILE.npz (or a folder of them)  tapvid2d:FILE.npz (or a folder of them)
//   flyingthings:DIR                         flyingthings-hpl:DIR
//   synth:PRESET[:SEED]                      (the generator in synth/, e.g. synth:kubric:7)
// A relative PATH that does not exist from the working directory is looked up under DataRoot().
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace lt3d {

struct DataSpec {
  std::string format;          // one of KnownFormats()
  std::filesystem::path path;  // the file or folder; for "synth", the text "PRESET:SEED"
  std::string text;            // the spec exactly as given (for messages)
};

// Every format name a spec may start with, in the order GuessFormat tries them.
const std::vector<std::string>& KnownFormats();

// Parses `text`. Throws InvalidArgument naming the spec and listing KnownFormats() when the
// format is unknown or cannot be guessed, and IoError when the path does not exist.
// `explicit_root` is passed to DataRoot() for relative paths.
DataSpec ParseDataSpec(const std::string& text, const std::string& explicit_root = "");

// The format a file or folder is in, judged from its name and the files it holds (x.h5 ->
// hdf5; anno.npz or annotations.npz, or a split/root of such folders -> pointodyssey;
// track.npz -> lsfodyssey; metadata.json -> kubric; *.npz holding tracks_XYZ -> tapvid3d,
// holding video and points -> tapvid2d; pc1.npy -> flyingthings-hpl; disparity/ ->
// flyingthings). Empty when nothing matches; never throws.
std::string GuessFormat(const std::filesystem::path& path);

// Where datasets live: `explicit_root` when non-empty, else $LT3D_DATA_ROOT when set and
// non-empty, else ~/lt3d_data ($HOME; the working directory when HOME is unset).
std::filesystem::path DataRoot(const std::string& explicit_root = "");

}  // namespace lt3d
