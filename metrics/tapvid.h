// TAP-Vid metrics (spec/metrics.md section 2, tapnet `compute_tapvid_metrics`): occlusion accuracy,
// pts_within_{1,2,4,8,16}, jaccard_{1,2,4,8,16}, average_jaccard and average_pts_within_thresh, per
// video or per track. The counts and result types are shared with TAPVid-3D (tapvid3d.h), which
// uses the same formulas with depth-scaled thresholds and per-point weights.
//
// Coordinates are compared in 256x256 pixel units: the input view carries the factors 256/W and
// 256/H that take the raw pixel differences there. Mask: query-mode mask AND valid.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/tracks.h"
#include "metrics/common.h"

namespace lt3d::metrics {

// Weighted sums (weight 1 everywhere except TAPVid-3D's local neighbourhoods).
struct TapvidCounts {
  double evaluated = 0;                                 // sum of weights over the mask
  double occlusion_correct = 0;                         // predicted flag == GT flag
  double visible = 0;                                   // GT visible (TP + FN)
  std::array<double, kNumThresholds> within{};          // GT visible and within the threshold
  std::array<double, kNumThresholds> true_positives{};  // ... and predicted visible
  std::array<double, kNumThresholds>
      false_positives{};  // predicted visible, GT occluded or too far

  TapvidCounts& operator+=(const TapvidCounts& other);
};

// Per-point histogram behind TapvidCounts. The thresholds increase, so a point within threshold k
// is within every larger one: a point is described by (GT visible, predicted visible, number of
// thresholds passed), one increment per point instead of three per threshold.
struct TapvidLevels {
  int64_t bins[2][2][kNumThresholds + 1] = {};  // [gt visible][pred visible][thresholds passed]

  void Add(bool gt_visible, bool pred_visible, int passed) {
    ++bins[gt_visible][pred_visible][passed];
  }
  TapvidLevels& operator+=(const TapvidLevels& other);
  // The counts, every point weighted by `weight`.
  TapvidCounts Counts(double weight) const;
};

// Kernels spread consecutive points over this many histograms: most points land in the same bin,
// and one histogram would chain every increment on the previous store.
inline constexpr int kHistogramLanes = 4;

struct TapvidResult {
  TapvidCounts counts;
  double occlusion_accuracy = NaN();
  std::array<double, kNumThresholds> pts_within{};
  std::array<double, kNumThresholds> jaccard{};
  double average_jaccard = NaN();
  double average_pts_within_thresh = NaN();

  static TapvidResult FromCounts(const TapvidCounts& counts);
  // Reference names: occlusion_accuracy, pts_within_<x>, jaccard_<x>, average_jaccard,
  // average_pts_within_thresh.
  MetricMap Values() const;
  nlohmann::json ToJson() const;
};

// Per-track results as name -> value per track (the reference's trackwise output).
std::map<std::string, std::vector<double>> TrackwiseValues(const std::vector<TapvidResult>& tracks);

struct Tapvid2dOptions {
  QueryMode query_mode = QueryMode::kFirst;
  // Size of the frames the TrackSet pixels refer to; 0 means they already are 256x256.
  int image_width = 0;
  int image_height = 0;

  void Validate() const;
};

// Track-major views: uv [N][T][2] (x, y pixels); flags [N][T]; query_frame [N].
template <typename Real>
struct Tapvid2dInput {
  int num_tracks = 0;
  int num_frames = 0;
  const Real* gt_uv = nullptr;
  const Real* pred_uv = nullptr;
  const uint8_t* gt_occluded = nullptr;
  const uint8_t* pred_occluded = nullptr;
  const uint8_t* valid = nullptr;  // null: every point valid
  const int32_t* query_frame = nullptr;
  // Pixel differences are multiplied by these to reach 256x256 units.
  double scale_x = 1;
  double scale_y = 1;
};

// Counts of one track, one thread.
template <typename Real>
TapvidCounts AccumulateTapvid2dTrack(const Tapvid2dInput<Real>& input, QueryMode mode, int track);

template <typename Real>
TapvidResult ComputeTapvid2d(const Tapvid2dInput<Real>& input, QueryMode mode);
template <typename Real>
std::vector<TapvidResult> ComputeTapvid2dTrackwise(const Tapvid2dInput<Real>& input,
                                                   QueryMode mode);

// From TrackSets: uv, occluded; GT valid and query_frame.
TapvidResult ComputeTapvid2d(const TrackSet& gt,
                             const TrackSet& pred,
                             const Tapvid2dOptions& options);
std::vector<TapvidResult> ComputeTapvid2dTrackwise(const TrackSet& gt,
                                                   const TrackSet& pred,
                                                   const Tapvid2dOptions& options);

}  // namespace lt3d::metrics
