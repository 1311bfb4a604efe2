// Writes a Sequence (from the synthetic generator or any loader) as an LSFOdyssey / SceneTracker
// folder that loaders/lsfodyssey.h reads (formats.md section 2):
//   track.npz  'track_g' (T,N,5) float32: uv x, uv y, z of the point in that frame's camera (m),
//              visible (valid and not occluded), valid
//   deps.npz   'deps' (T,1,H,W) float16 planar depth (0 where the frame has none)
//   intris.npz 'intris' (1,T,3,3), 'extris' (1,T,4,4) cam_from_world, float32
//   rgb.mp4    the frames, encoded by OpenCV's VideoWriter with the first FourCC of
//              options.fourccs that this OpenCV build can open ('mp4v' on Debian's OpenCV).
// deps.npz is one array, so the depth of all frames is held in memory as float16 while writing
// (LSFOdyssey clips are short). The folder is written into a temporary sibling and renamed into
// place at the end (an existing folder is replaced), so an interrupted write leaves no partial
// sequence.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/sequence.h"

namespace lt3d::synth {

struct LsfOdysseyWriteOptions {
  double fps = 30;
  std::vector<std::string> fourccs = {"mp4v", "avc1"};  // tried in order

  // Empty when valid, else what is wrong.
  std::string Validate() const;
};

// Writes `seq` into `dir`. InvalidArgument for a sequence without GT tracks or with frames of
// the wrong size or type; IoError when no listed codec can write the video or the folder cannot
// be written.
void WriteLsfOdyssey(const Sequence& seq,
                     const std::filesystem::path& dir,
                     const LsfOdysseyWriteOptions& options = {});

}  // namespace lt3d::synth
