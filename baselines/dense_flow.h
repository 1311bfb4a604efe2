// Dense optical-flow chaining as a 2D tracker: OpenCV DIS optical flow (Kroeger et al. 2016)
// between consecutive frames, chained per query: the position at frame t + 1 is the position at t
// plus the forward flow sampled bilinearly there (flow outside the image is clamped to the border
// pixel). Chaining never stops: a point that becomes occluded moves on with the flow at its
// position, which is how the occluder carries it (the drift chaining is known for).
//
// Occlusion: forward-backward inconsistency. With f the flow t -> t+1 at p and b the flow
// t+1 -> t at p + f, the point is occluded at t+1 when |f + b| > max_fb_error_px (a visible point
// comes back to where it started) or when p + f lies outside the image.
#pragma once

#include <string>

#include <opencv2/core.hpp>

#include "baselines/tracker2d.h"

namespace lt3d {

enum class DisPreset { kUltrafast, kFast, kMedium };

// "ultrafast", "fast" or "medium"; InvalidArgument naming the accepted values otherwise.
DisPreset ParseDisPreset(const std::string& name);
std::string DisPresetName(DisPreset preset);

struct DisOptions {
  DisPreset preset = DisPreset::kMedium;
  float max_fb_error_px = 1.5f;
  std::string progress_label;  // empty = no progress bar

  // Empty when valid, else what is wrong.
  std::string Validate() const;
};

// Flow (CV_32FC2, dx, dy in pixels) sampled bilinearly at (u, v), clamping to the border pixels.
cv::Point2f SampleFlowBilinear(const cv::Mat& flow, float u, float v);

class DisFlowTracker : public Tracker2D {
 public:
  explicit DisFlowTracker(DisOptions options = {});
  std::string Name() const override { return "dis"; }
  TrackSet Track(const Sequence& seq, const TrackSet& queries) const override;

 private:
  DisOptions options_;
};

}  // namespace lt3d
