// PointOdyssey's 2D protocol (spec/metrics.md section 4, pips2 `test_on_pod.py`): d_1..d_16,
// d_avg, survival and median_l2, in percent of 256x256-unit errors with frame 0 as every track's
// query; and the fullseq loader's point selection, as its own function.
//
// Conventions: track-major uv [N][S][2] in pixels of a W x H frame; the error of (i, t) is the
// distance after dividing x by W/256 and y by H/256. The mask is `valid` (occluded in-bounds points
// count). d_x excludes frame 0 and keeps the reference's 1e-6 in its denominator, but a video
// with no valid point there gives NaN. A NaN prediction fails every test (it never survives and
// its error is +inf in the median).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/tracks.h"
#include "metrics/common.h"

namespace lt3d::metrics {

struct Pips2Options {
  int width = 960;
  int height = 540;
  // A track stops surviving at its first valid frame with an error above this (256x256 px).
  double survival_threshold_px = 16;

  void Validate() const;
};

template <typename Real>
struct Pips2Input {
  int num_tracks = 0;
  int num_frames = 0;
  const Real* gt_uv = nullptr;     // [N][S][2]
  const Real* pred_uv = nullptr;   // [N][S][2]
  const uint8_t* valid = nullptr;  // [N][S]; null: every point valid
};

struct Pips2Result {
  std::array<double, kNumThresholds> d{};  // d_1 .. d_16, percent
  double d_avg = NaN();
  double survival = NaN();   // percent
  double median_l2 = NaN();  // mean over tracks with a valid frame of their median error

  // Reference names: d_<x>, d_avg, survival, median_l2.
  MetricMap Values() const;
  nlohmann::json ToJson() const;
};

template <typename Real>
Pips2Result ComputePips2(const Pips2Input<Real>& input, const Pips2Options& options);

// From TrackSets (uv; GT valid). Frame 0 is the query of every track.
Pips2Result ComputePips2(const TrackSet& gt, const TrackSet& pred, const Pips2Options& options);

struct Pips2SelectionOptions {
  int width = 960;
  int height = 540;
  int num_points = 256;
  int min_visible_frames = 8;
  double max_motion_px = 512;

  void Validate() const;
};

// The kept tracks, in the loader's order, with their cleaned arrays.
struct Pips2Selection {
  int num_frames = 0;
  std::vector<int> track_ids;  // indices into the input tracks
  std::vector<float> uv;       // [n][S][2], non-finite set to 0, clamped to [-32, W+32]x[-32, H+32]
  std::vector<uint8_t> visible;  // [n][S]
  std::vector<uint8_t> valid;    // [n][S]
};

// pips2's fullseq point selection: non-finite coordinates become (0, 0), invalid and invisible;
// frames outside x in [1, W-2], y in [1, H-2] become invalid and invisible; keep tracks visible and
// valid at frame 0, visible and valid in >= min_visible_frames frames, with max per-frame motion
// < max_motion_px; take num_points of them at int(linspace(0, n-1, num_points)). Inputs are
// track-major: uv [N][S][2], visible [N][S], valid [N][S].
Pips2Selection SelectPips2Points(int num_tracks,
                                 int num_frames,
                                 const float* uv,
                                 const uint8_t* visible,
                                 const uint8_t* valid,
                                 const Pips2SelectionOptions& options);

}  // namespace lt3d::metrics
