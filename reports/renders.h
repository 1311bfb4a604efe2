// Trajectory renders like the paper's qualitative figure: GT (green) and predicted (method colour)
// trajectories of a subset of tracks, drawn over the video frame in the original view and, beside
// it, projected into a camera rotated about the world z-axis (lifting/novel_view.h), where a 2D
// tracker lifted with depth shows its depth errors. Written as a PNG per (video, method) and an
// MP4 of the original view growing frame by frame (OpenCV VideoWriter, 'mp4v').
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/sequence.h"
#include "core/tracks.h"

namespace lt3d::reports {

struct RenderOptions {
  int max_tracks = 40;           // tracks drawn (evenly spaced over the track list)
  double rotated_angle_deg = 60;  // the novel view beside the original
  bool write_video = true;
  int fps = 8;

  std::string Validate() const;
};

// Renders `pred` against seq's GT. Returns the files written (PNG, then MP4 when enabled), named
// `<stem>.png` / `<stem>.mp4` under out_dir.
std::vector<std::filesystem::path> RenderTrajectories(const Sequence& seq, const Prediction& pred,
                                                      const std::filesystem::path& out_dir, const std::string& stem,
                                                      const RenderOptions& options = {});

}  // namespace lt3d::reports
