// The seed paper's 3D tracking metrics (spec/metrics.md section 1): occlusion accuracy, the
// fraction of points within 1, 2, 4, 8, 16 cm (visible and occluded in GT), their averages and the
// survival rate. Distances in metres, in whatever frame both GT and prediction share.
//
// Mask: TAP-Vid query-mode mask (common.h) AND valid. The kernels compare squared distances with
// squared thresholds (strict), never allocate per point, and split the tracks into fixed blocks
// so the result does not depend on the thread count.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/tracks.h"
#include "metrics/common.h"

namespace lt3d::metrics {

inline constexpr std::array<double, kNumThresholds> kSeed3dThresholdsM = {
    0.01, 0.02, 0.04, 0.08, 0.16};

struct Seed3dOptions {
  QueryMode query_mode = QueryMode::kFirst;
  // A survival walk ends at its first frame whose error exceeds this (metres).
  double survival_threshold_m = 0.5;

  // Throws InvalidArgument when an option is outside its domain.
  void Validate() const;
};

// Track-major views: gt_xyz/pred_xyz [N][T][3]; flags [N][T]; query_frame [N].
template <typename Real>
struct Seed3dInput {
  int num_tracks = 0;
  int num_frames = 0;
  const Real* gt_xyz = nullptr;
  const Real* pred_xyz = nullptr;
  const uint8_t* gt_occluded = nullptr;
  const uint8_t* pred_occluded = nullptr;
  const uint8_t* valid = nullptr;  // null: every point valid
  const int32_t* query_frame = nullptr;
};

// Sums that videos pool by adding.
struct Seed3dCounts {
  int64_t mask = 0;  // scored (i, t)
  int64_t occlusion_correct = 0;
  int64_t visible = 0;   // scored and visible in GT
  int64_t occluded = 0;  // scored and occluded in GT
  std::array<int64_t, kNumThresholds> visible_within{};
  std::array<int64_t, kNumThresholds> occluded_within{};
  double survival_sum = 0;      // sum of per-track survival rates
  int64_t survival_tracks = 0;  // tracks with at least one scored frame

  Seed3dCounts& operator+=(const Seed3dCounts& other);
};

struct Seed3dResult {
  Seed3dCounts counts;
  double occlusion_accuracy = NaN();
  std::array<double, kNumThresholds> delta{};           // delta_1cm .. delta_16cm
  std::array<double, kNumThresholds> delta_occluded{};  // delta_occluded_1cm ..
  double delta_avg = NaN();
  double delta_avg_occluded = NaN();
  double survival_rate = NaN();

  static Seed3dResult FromCounts(const Seed3dCounts& counts);
  // Reference names: occlusion_accuracy, delta_<x>cm, delta_occluded_<x>cm, delta_avg,
  // delta_avg_occluded, survival_rate.
  MetricMap Values() const;
  nlohmann::json ToJson() const;
};

// Counts over tracks [track_begin, track_end), one thread.
template <typename Real>
Seed3dCounts AccumulateSeed3d(const Seed3dInput<Real>& input,
                              const Seed3dOptions& options,
                              int track_begin,
                              int track_end);

// All tracks, in parallel over fixed blocks of tracks.
template <typename Real>
Seed3dResult ComputeSeed3d(const Seed3dInput<Real>& input, const Seed3dOptions& options);

// GT and prediction as TrackSets (xyz, occluded; GT valid and query_frame). Throws
// InvalidArgument when the shapes differ.
Seed3dResult ComputeSeed3d(const TrackSet& gt, const TrackSet& pred, const Seed3dOptions& options);

}  // namespace lt3d::metrics
