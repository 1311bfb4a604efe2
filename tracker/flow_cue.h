// The 2D-flow cue of the 3D tracker (lt3d's, beyond the paper; models/cpu/README.md).
//
// The cpu configuration's cloud holds 2048 points a frame, 11 cm apart: coarser than the motion of
// a moving point between frames, which the point network then recovers only in part. The image
// holds the detail the cloud lacks. For a query at world position x at frame `from`, the cue
// proposes its position at frame `to`:
//   1. project x into the camera of `from`: pixel p, camera depth z;
//   2. the query must be the surface seen there: the depth map at p (nearest pixel) within
//      `visible_tolerance` (relative) of z, else no proposal (an occluded query has no 2D flow);
//   3. dense DIS optical flow from `from` to `to` at p (bilinear) gives p'; the flow back from `to`
//      at p' must return within `max_fb_error_px` of p and p' must lie in the image, else no proposal;
//   4. the depth of `to` at p' (edge-aware, the side nearest z) back-projected by the camera of
//      `to` is the proposal.
// The tracker applies it to the queries its static gate judges moving (TrackOptions::flow_cue).
// Flows are computed once per ordered frame pair; the cue keeps the last few frames and flows it
// used (the tracker walks the video in order), so its memory does not grow with the video, plus
// what a FlowStore it is given holds.
#pragma once

#include <cstdint>
#include <map>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "core/sequence.h"

namespace lt3d::tracker {

struct FlowCueOptions {
  float max_fb_error_px = 1.5f;      // as the dis baseline's
  float visible_tolerance = 0.03f;   // |depth map - z| <= tolerance * z
  // The tracker keeps the network's motion where the proposal lies farther than this from the
  // network's position (a flow that jumped to another surface); chosen on validation videos
  // (models/cpu/README.md).
  double max_disagreement_m = 0.4;
};

// Flow fields of one video kept across cues (tracker::FrameCache holds one, so the tracker's methods
// on a video and its two directions compute each flow once), up to a byte budget; past it flows
// are computed on each use. DIS gives the same bits for the same frames, so a kept flow is the
// flow computed anew.
struct FlowStore {
  size_t max_bytes = size_t{256} << 20;
  size_t bytes = 0;
  std::map<std::pair<int, int>, cv::Mat> flows;  // (from, to) -> CV_32FC2
  std::map<int, cv::Mat> depths;                 // frame -> CV_32FC1 (a cue with every flow kept reads no frame)
};

class FlowCue {
 public:
  // `sequence` (and `store`, when given) must outlive the cue.
  explicit FlowCue(const Sequence& sequence, FlowCueOptions options = {}, FlowStore* store = nullptr);

  // Proposals for n world positions xyz[3k..3k+2] at frame `from`, for frame `to` (any two
  // frames; the tracker asks for neighbours): out_xyz[3k..] and valid[k] (1 where proposed; the
  // output is left untouched where not).
  void Propose(int from, int to, const float* xyz, int64_t n, float* out_xyz, uint8_t* valid);

  const FlowCueOptions& Options() const { return options_; }
  // Flow fields this cue computed (not those it took from the store).
  int FlowsComputed() const { return flows_computed_; }

 private:
  const cv::Mat& Flow(int from, int to);

  const Sequence& sequence_;
  FlowCueOptions options_;
  struct FrameImages {
    cv::Mat grey, depth;
  };
  const FrameImages& Images(int t);
  cv::Mat Depth(int t);  // from the store when it holds it
  // Most recent last; at most kKeep each.
  static constexpr size_t kKeep = 4;
  std::vector<std::pair<std::pair<int, int>, cv::Mat>> flows_;
  std::vector<std::pair<int, FrameImages>> frames_;
  int flows_computed_ = 0;
  FlowStore* store_ = nullptr;
};

}  // namespace lt3d::tracker
