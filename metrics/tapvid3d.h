// TAPVid-3D metrics (spec/metrics.md section 3, tapnet `compute_tapvid3d_metrics`): 3D-AJ, APD
// (average_pts_within_thresh), occlusion accuracy and the per-threshold values, with every scaling
// mode of the reference.
//
// Conventions: xyz in each frame's camera frame (OpenCV, metres; z is depth), so that norms and
// depths are camera-relative. Every frame counts, the query frame too (unlike 2D TAP-Vid); the mask
// is only `valid`. A point is within threshold x when ||s*p - g||^2 < thr^2 (strict), thr =
// x * z_gt / sqrt(fx*fy), or the fixed metric bubble of `use_fixed_metric_threshold`.
// `per_trajectory` uses each track's own query frame (the upstream driver passes query points of
// the wrong rank there and silently scores zero; this implementation does not reproduce that).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/geometry.h"
#include "core/tracks.h"
#include "metrics/common.h"
#include "metrics/tapvid.h"

namespace lt3d::metrics {

enum class Tapvid3dScaling {
  kNone,           // s = 1
  kMedian,         // s = nanmedian ||g|| / nanmedian ||p|| over points visible in GT and prediction
  kMean,           // the same with means
  kPerTrajectory,  // per track: z_gt / z_pred at its query frame
  kMedianOnQueries,    // kMedian restricted to each track's query frame
  kReproduce2d,        // per point: z_gt / z_pred (reproduces the 2D reprojection)
  kLocalNeighborhood,  // per-trajectory scale, each track scored on its 3D neighbourhood
                       // (trackwise)
};

Tapvid3dScaling ParseTapvid3dScaling(const std::string& name);  // the reference's names
std::string Tapvid3dScalingName(Tapvid3dScaling scaling);

// Fixed thresholds (metres) of `use_fixed_metric_threshold`, per pixel threshold 1..16.
inline constexpr std::array<double, kNumThresholds> kTapvid3dFixedThresholdsM = {
    0.01, 0.04, 0.16, 0.64, 2.56};

struct Tapvid3dOptions {
  Tapvid3dScaling scaling = Tapvid3dScaling::kMedian;
  bool use_fixed_metric_threshold = false;
  // Neighbourhood radius of kLocalNeighborhood (metres).
  double local_neighborhood_thresh_m = 0.05;

  void Validate() const;
};

// Track-major views: xyz [N][T][3] in camera frames; flags [N][T]; query_frame [N].
template <typename Real>
struct Tapvid3dInput {
  int num_tracks = 0;
  int num_frames = 0;
  const Real* gt_xyz = nullptr;
  const Real* pred_xyz = nullptr;
  const uint8_t* gt_occluded = nullptr;
  const uint8_t* pred_occluded = nullptr;
  const uint8_t* valid = nullptr;        // null: every point valid
  const int32_t* query_frame = nullptr;  // needed by the query-based scalings
  double fx = 0;
  double fy = 0;
};

// The scale applied to each track's prediction (one value repeated for the video-wide modes);
// empty for kReproduce2d, whose scale is per point. NaN where it is undefined (no point visible
// in both, NaN depth), which makes those predictions misses.
template <typename Real>
std::vector<double> Tapvid3dTrackScales(const Tapvid3dInput<Real>& input, Tapvid3dScaling scaling);

// Counts of one track with its prediction scaled by `scale` (ignored for kReproduce2d).
template <typename Real>
TapvidCounts AccumulateTapvid3dTrack(const Tapvid3dInput<Real>& input,
                                     const Tapvid3dOptions& options,
                                     double scale,
                                     int track);

// Per video. Throws InvalidArgument for kLocalNeighborhood, which the reference defines per track.
template <typename Real>
TapvidResult ComputeTapvid3d(const Tapvid3dInput<Real>& input, const Tapvid3dOptions& options);
template <typename Real>
std::vector<TapvidResult> ComputeTapvid3dTrackwise(const Tapvid3dInput<Real>& input,
                                                   const Tapvid3dOptions& options);

// From TrackSets whose xyz are already in each frame's camera frame (TAPVid-3D's own convention;
// see TracksInCameraFrames for world-frame tracks). Uses GT valid and query_frame.
TapvidResult ComputeTapvid3d(const TrackSet& gt,
                             const TrackSet& pred,
                             const Intrinsics& intrinsics,
                             const Tapvid3dOptions& options);
std::vector<TapvidResult> ComputeTapvid3dTrackwise(const TrackSet& gt,
                                                   const TrackSet& pred,
                                                   const Intrinsics& intrinsics,
                                                   const Tapvid3dOptions& options);

// A copy of `tracks` with xyz (and query_xyz) moved from the world frame into the camera frame of
// their frame: cams_from_world has one pose per frame, or one pose for every frame.
TrackSet TracksInCameraFrames(const TrackSet& tracks, const std::vector<Rigid3>& cams_from_world);

}  // namespace lt3d::metrics
