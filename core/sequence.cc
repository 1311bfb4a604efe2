#include "core/sequence.h"

#include <fmt/format.h>

namespace lt3d {

std::string Sequence::Validate() const {
  if (!frames) return "no frame source";
  if (frames->NumFrames() != NumFrames()) {
    return fmt::format("{} frames but {} cameras", frames->NumFrames(), NumFrames());
  }
  for (int t = 0; t < NumFrames(); ++t) {
    std::string why = cameras[t].intrinsics.Validate();
    if (!why.empty()) return fmt::format("camera of frame {}: {}", t, why);
  }
  if (gt) {
    std::string why = gt->Validate();
    if (!why.empty()) return "GT tracks: " + why;
    if (gt->num_frames != NumFrames()) {
      return fmt::format("GT tracks have {} frames, the sequence {}", gt->num_frames, NumFrames());
    }
  }
  return "";
}

}  // namespace lt3d
