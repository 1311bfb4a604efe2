// Pyramidal Lucas-Kanade point tracking (OpenCV calcOpticalFlowPyrLK) as a 2D tracker: every
// query is tracked frame to frame forward and backward from its query frame; there is no
// re-detection, the tracks are the queries.
//
// A step from frame t to t +/- 1 loses a point (it then rests at its last position, occluded, for
// the rest of that direction) when any of these holds:
// - LK reports failure (no convergence, or a patch without texture: minimum eigenvalue of the
//   window's gradient matrix below min_eigen_threshold);
// - forward-backward inconsistency: tracking the result back to frame t lands more than
//   max_fb_error_px from the start (a point that was covered or left the surface it was on);
// - the LK error (mean absolute grey-level difference between the two 21 x 21 windows, grey
//   levels 0..255) exceeds max_lk_error: the patch changed appearance, the occlusion signal;
// - the new position leaves the image.
#pragma once

#include <string>

#include "baselines/tracker2d.h"

namespace lt3d {

struct KltOptions {
  int window = 21;                    // window side in pixels (odd)
  int levels = 3;                     // pyramid levels including the full-resolution one
  int max_iterations = 30;            // per level
  double epsilon = 0.01;              // stop when an iteration moves less than this (px)
  double min_eigen_threshold = 1e-4;  // OpenCV's default
  // On the synthetic kubric preset (3 videos), loosening 1 -> 2 px lifts occlusion accuracy from
  // 66.5% to 70.2% at the same 3D accuracy; the LK error rarely decides (20 vs 40: +0.5%).
  float max_fb_error_px = 2.0f;
  float max_lk_error = 40.0f;
  std::string progress_label;  // empty = no progress bar

  // Empty when valid, else what is wrong.
  std::string Validate() const;
};

class KltTracker : public Tracker2D {
 public:
  explicit KltTracker(KltOptions options = {});
  std::string Name() const override { return "klt"; }
  TrackSet Track(const Sequence& seq, const TrackSet& queries) const override;

 private:
  KltOptions options_;
};

}  // namespace lt3d
