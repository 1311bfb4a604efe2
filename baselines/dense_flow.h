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
#include <opencv2/video/tracking.hpp>

#include "baselines/tracker2d.h"

namespace lt3d {

// OpenCV's three presets, lt3d's `medium-full`: OpenCV's medium preset run down to full
// resolution (finest scale 0, where medium stops at half; its 8 x 8 patches at stride 3), `fine`:
// the same with 4 x 4 patches at stride 1, and `auto`: fine on frames of at most
// kDisFineMaxPixels pixels, medium-full on larger ones (medium there before the fifteenth session).
// On the 256 x 256 kubric validation videos (seeds 1000000-1000007, edge-aware depth) fine lifts
// DIS chaining's 3D δavg on moving points from 0.196 (medium) to 0.411 (medium-full 0.311): at
// these sizes medium's half-resolution field with its 8-pixel patches blurs the motion of small
// objects. Fine costs about 9-33 times medium's time, medium-full about 2-2.6 times (one thread, a
// 480 x 270 pair: medium 23 ms, medium-full 43 ms, fine 201-348 ms; 960 x 540: 55, 141 and about
// 1,400 ms), so `auto` spends fine only where frames are small (models/cpu/README.md).
enum class DisPreset { kUltrafast, kFast, kMedium, kMediumFull, kFine, kAuto };
inline constexpr int kDisFineMaxPixels = 100000;

// "ultrafast", "fast", "medium", "medium-full", "fine" or "auto"; InvalidArgument naming the
// accepted values otherwise.
DisPreset ParseDisPreset(const std::string& name);
std::string DisPresetName(DisPreset preset);
// The preset itself, or for kAuto the one it picks for frames of width x height.
DisPreset ResolveDisPreset(DisPreset preset, int width, int height);

// A DIS optical-flow engine with the (resolved) preset's parameters (the dis baseline's and the
// tracker's flow cue's), and, where each is >= 0, that many variational refinement iterations
// (OpenCV's medium, and the presets built on it, take 5; 0 turns the refinement off) and gradient
// descent iterations of the patch search (medium: 25).
cv::Ptr<cv::DISOpticalFlow> MakeDisFlow(DisPreset preset,
                                        int variational_iterations = -1,
                                        int gradient_iterations = -1);

// Frames of at most kDisFineMaxPixels pixels may be upscaled before DIS (DisOptions::
// small_frame_upscale, tracker::FlowCueOptions::small_frame_upscale): 1 leaves them as they are.
// The upscale applied to frames of width x height: `upscale` on small frames, 1 on larger ones.
double ResolveDisUpscale(double upscale, int width, int height);

// The dense flow from grey frame `from` to `to` (CV_8UC1, the same size) by `dis`: CV_32FC2, the
// displacement (dx, dy) in pixels of each pixel of `from`. With upscale > 1 both frames are first
// resized by that factor (bicubic), the flow is computed there, brought back to the frames' size
// (area average) and divided by the factor: DIS's patches then span a smaller part of the scene,
// and the flow resolves finer motion (models/cpu/README.md: the flow cue's measurements).
cv::Mat DisFlow(cv::DISOpticalFlow& dis, const cv::Mat& from, const cv::Mat& to, double upscale);

struct DisOptions {
  DisPreset preset = DisPreset::kAuto;
  // ResolveDisUpscale's factor for frames of at most kDisFineMaxPixels pixels; 1 (the default of
  // the `dis` baseline) computes the flow on the frames themselves.
  double small_frame_upscale = 1.0;
  // MakeDisFlow's iteration counts; -1 keeps the preset's (the `dis` baseline's default).
  int variational_iterations = -1;
  int gradient_iterations = -1;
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
