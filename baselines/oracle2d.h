// "Oracle 2D + noise": the GT 2D tracks perturbed the way a very good 2D tracker errs, a stand-in
// for the best case of the 2D-lifted baselines. Occlusion is the GT's.
//
// Noise model, per track and frame other than the query frame (where the track is exactly at its
// query_uv, as a tracker given that query is):
// - jitter: independent Gaussian noise of standard deviation sigma_px on u and on v;
// - slips: when no slip is under way, a slip starts with probability slip_probability; it shifts
//   the track by slip_px pixels in a uniformly random direction for slip_frames frames (the
//   tracker latched onto a neighbouring feature, then recovered). Slips end at the query frame.
// The random stream of each track depends only on (seed, track index), so the result is the same
// on any number of threads. Frames are not read.
#pragma once

#include <cstdint>
#include <string>

#include "baselines/tracker2d.h"

namespace lt3d {

struct Oracle2DOptions {
  float sigma_px = 0.5f;
  float slip_probability = 0.005f;
  float slip_px = 3.0f;
  int slip_frames = 8;
  uint64_t seed = 0;

  // Empty when valid, else what is wrong.
  std::string Validate() const;
};

class Oracle2DTracker : public Tracker2D {
 public:
  // `gt`: the GT tracks (uv, occluded) of the sequence Track will be called with.
  Oracle2DTracker(TrackSet gt, Oracle2DOptions options = {});
  std::string Name() const override { return "oracle2d"; }
  // InvalidArgument when the queries' track count or the frame count differs from the GT's.
  TrackSet Track(const Sequence& seq, const TrackSet& queries) const override;

 private:
  TrackSet gt_;
  Oracle2DOptions options_;
};

}  // namespace lt3d
