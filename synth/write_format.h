// Writes a synthetic scene in any format lt3d reads (`lt3d synth --format F`): the dispatch from
// a format name to its writer (write_*.h), and which scenes a format can hold.
//
// What is written under out_dir (NAME = scene.SequenceName(); data_spec loads it back):
//   hdf5              NAME.h5, canonical HDF5 with GT tracks (docs/hdf5_schema.md); the
//                     flyingthings preset also writes its scene-flow pairs as NAME_sceneflow.h5
//   pointodyssey      NAME/   anno.npz (float16), rgbs/*.jpg, depths/*.png, masks/, normals/
//   lsfodyssey        NAME/   track.npz, deps.npz, intris.npz, rgb.mp4
//   kubric            NAME/   the raw MOVi worker files; the loader derives TAP-Vid tracks itself
//   tapvid3d          tapvid3d_NAME.npz (the file-name prefix of the release's drivetrack
//                     videos, the source that stores extrinsics_w2c)
//   flyingthings      NAME/   the original release layout, scene TRAIN/A/0000 from frame 0006
//   flyingthings-hpl  NAME/val/%07d/pc1.npy, pc2.npy, one folder per scene-flow pair
// Every output is written atomically (a folder is built beside its target, then renamed), and
// an existing output of the same name is replaced.
//
// Which scenes a format holds (Validate): flyingthings needs the release's camera (960x540,
// fx = 1050: the flyingthings preset at its own size), both scene-flow formats need at least two
// frames, and pointodyssey, lsfodyssey and tapvid3d store the GT tracks, so need at least one.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include "synth/options.h"

namespace lt3d::synth {

struct SynthFormat {
  std::string name;    // the data-spec FORMAT
  std::string layout;  // what is written, one line (for --help)
};

// Every format WriteSynthFormat writes, in the order of the help text.
const std::vector<SynthFormat>& SynthFormats();
std::vector<std::string> SynthFormatNames();

struct SynthWriteOptions {
  std::string format = "hdf5";  // one of SynthFormatNames()
  SynthOptions scene;
  std::filesystem::path out_dir;
  bool show_progress = false;  // a progress bar while the HDF5 frames are written

  // Empty when usable, else what is wrong (naming the format and the preset).
  std::string Validate() const;
};

struct SynthWriteResult {
  std::string format;
  std::string sequence_name;
  std::vector<std::filesystem::path> paths;  // the files or folders written
  std::string data_spec;                     // FORMAT:PATH that loads the main output
  int num_frames = 0;
  int width = 0;
  int height = 0;
  int num_tracks = 0;    // GT tracks stored (0 for scene-flow formats and kubric, which derives
                         // its tracks on load)
  size_t num_pairs = 0;  // scene-flow pairs stored

  // One line per output, then the data spec.
  std::string Summary() const;
};

// Renders options.scene and writes it as options.format. Throws InvalidArgument when
// Validate() fails (before anything is rendered or written), IoError when out_dir cannot be
// written.
SynthWriteResult WriteSynthFormat(const SynthWriteOptions& options);

}  // namespace lt3d::synth
