// The seed paper's 3D tracking metrics (spec/metrics.md section 1): occlusion accuracy, the
// fraction of points within 1, 2, 4, 8, 16 cm (visible and occluded in GT), their averages and the
// survival rate. Distances in metres, in whatever frame both GT and prediction share.
//
// Moving and static points (docs/metrics.md): a scored GT point (track i, frame t) is moving when
// its GT position is more than kMovingThresholdM from the track's query point (its GT position
// at its query frame), else static. Every delta is also reported over each class alone
// (delta_avg_moving, delta_avg_static, delta_<x>cm_moving, delta_occluded_<x>cm_static, ...),
// since a method that holds every query still is exact on the static points and a table
// without the split hides whether a method tracks anything. A point whose distance to the query
// point is NaN is in neither class.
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

// A GT point farther than this from its track's query point is moving (strictly more).
inline constexpr double kMovingThresholdM = 0.01;

// The two classes of the moving/static split, as array indices.
enum MotionClass : int { kStatic = 0, kMoving = 1 };
inline constexpr int kNumMotionClasses = 2;
// "static", "moving": the suffix of the split metrics' names.
const char* MotionClassName(int motion);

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
  // The same counts split by MotionClass of the GT point.
  std::array<int64_t, kNumMotionClasses> visible_by_motion{};
  std::array<int64_t, kNumMotionClasses> occluded_by_motion{};
  std::array<std::array<int64_t, kNumThresholds>, kNumMotionClasses> visible_within_by_motion{};
  std::array<std::array<int64_t, kNumThresholds>, kNumMotionClasses> occluded_within_by_motion{};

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
  // The deltas over the points of one MotionClass.
  std::array<std::array<double, kNumThresholds>, kNumMotionClasses> delta_by_motion{};
  std::array<std::array<double, kNumThresholds>, kNumMotionClasses> delta_occluded_by_motion{};
  std::array<double, kNumMotionClasses> delta_avg_by_motion{};
  std::array<double, kNumMotionClasses> delta_avg_occluded_by_motion{};

  static Seed3dResult FromCounts(const Seed3dCounts& counts);
  // Reference names: occlusion_accuracy, delta_<x>cm, delta_occluded_<x>cm, delta_avg,
  // delta_avg_occluded, survival_rate; then per class C in {moving, static}: delta_<x>cm_C,
  // delta_occluded_<x>cm_C, delta_avg_C, delta_avg_occluded_C.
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
