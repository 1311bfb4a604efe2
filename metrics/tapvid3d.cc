#include "metrics/tapvid3d.h"

#include <cmath>

#include "core/error.h"

namespace lt3d::metrics {

namespace {

struct ScalingName {
  Tapvid3dScaling scaling;
  const char* name;
};
constexpr ScalingName kScalingNames[] = {
    {Tapvid3dScaling::kNone, "none"},
    {Tapvid3dScaling::kMedian, "median"},
    {Tapvid3dScaling::kMean, "mean"},
    {Tapvid3dScaling::kPerTrajectory, "per_trajectory"},
    {Tapvid3dScaling::kMedianOnQueries, "median_on_queries"},
    {Tapvid3dScaling::kReproduce2d, "reproduce_2d"},
    {Tapvid3dScaling::kLocalNeighborhood, "local_neighborhood"},
};

// sqrt(max(1e-12, squared_norm)) with NaN kept NaN (np.maximum propagates NaN, std::max does not).
double FlooredNorm(double squared_norm) {
  return std::isnan(squared_norm) ? NaN() : std::sqrt(std::max(1e-12, squared_norm));
}

double FlooredDepth(double z) { return std::isnan(z) ? NaN() : std::max(z, 1e-12); }

template <typename Real>
double SquaredNorm(const Real* x) {
  return static_cast<double>(x[0]) * x[0] + static_cast<double>(x[1]) * x[1] +
         static_cast<double>(x[2]) * x[2];
}

template <typename Real>
bool IsValid(const Tapvid3dInput<Real>& in, size_t index) {
  return !in.valid || in.valid[index];
}

template <typename Real>
bool BothVisible(const Tapvid3dInput<Real>& in, size_t index) {
  return IsValid(in, index) && !in.gt_occluded[index] && !in.pred_occluded[index];
}

double NanMean(const std::vector<double>& values) {
  double sum = 0;
  int64_t n = 0;
  for (double v : values) {
    if (std::isnan(v)) continue;
    sum += v;
    ++n;
  }
  return Ratio(sum, static_cast<double>(n));
}

// Per-trajectory scale: floored GT depth over floored predicted depth at the query frame.
template <typename Real>
double QueryDepthScale(const Tapvid3dInput<Real>& in, int i) {
  const int q = in.query_frame[i];
  if (q < 0 || q >= in.num_frames) return NaN();
  const size_t index = static_cast<size_t>(i) * in.num_frames + q;
  return FlooredDepth(in.gt_xyz[3 * index + 2]) / FlooredDepth(in.pred_xyz[3 * index + 2]);
}

}  // namespace

Tapvid3dScaling ParseTapvid3dScaling(const std::string& name) {
  for (const auto& entry : kScalingNames) {
    if (name == entry.name) return entry.scaling;
  }
  throw InvalidArgument(fmt::format(
      "tapvid3d scaling '{}': expected none, median, mean, per_trajectory, median_on_queries, "
      "reproduce_2d or local_neighborhood",
      name));
}

std::string Tapvid3dScalingName(Tapvid3dScaling scaling) {
  for (const auto& entry : kScalingNames) {
    if (scaling == entry.scaling) return entry.name;
  }
  return "unknown";
}

void Tapvid3dOptions::Validate() const {
  LT3D_CHECK_INPUT(local_neighborhood_thresh_m > 0,
                   InvalidArgument,
                   "tapvid3d: local_neighborhood_thresh_m must be positive, got {}",
                   local_neighborhood_thresh_m);
}

template <typename Real>
std::vector<double> Tapvid3dTrackScales(const Tapvid3dInput<Real>& in, Tapvid3dScaling scaling) {
  const int N = in.num_tracks, T = in.num_frames;
  const size_t NT = static_cast<size_t>(N) * T;
  switch (scaling) {
    case Tapvid3dScaling::kReproduce2d:
      return {};
    case Tapvid3dScaling::kNone:
      return std::vector<double>(N, 1.0);
    case Tapvid3dScaling::kPerTrajectory:
    case Tapvid3dScaling::kLocalNeighborhood: {
      std::vector<double> scales(N);
      for (int i = 0; i < N; ++i) scales[i] = QueryDepthScale(in, i);
      return scales;
    }
    case Tapvid3dScaling::kMedian:
    case Tapvid3dScaling::kMean:
    case Tapvid3dScaling::kMedianOnQueries: {
      std::vector<double> gt_norms, pred_norms;
      auto add = [&](size_t index) {
        if (!BothVisible(in, index)) return;
        gt_norms.push_back(FlooredNorm(SquaredNorm(in.gt_xyz + 3 * index)));
        pred_norms.push_back(FlooredNorm(SquaredNorm(in.pred_xyz + 3 * index)));
      };
      if (scaling == Tapvid3dScaling::kMedianOnQueries) {
        for (int i = 0; i < N; ++i) {
          const int q = in.query_frame[i];
          if (q >= 0 && q < T) add(static_cast<size_t>(i) * T + q);
        }
      } else {
        gt_norms.reserve(NT);
        pred_norms.reserve(NT);
        for (size_t index = 0; index < NT; ++index) add(index);
      }
      const double scale = scaling == Tapvid3dScaling::kMean
                               ? NanMean(gt_norms) / NanMean(pred_norms)
                               : NanMedian(gt_norms) / NanMedian(pred_norms);
      return std::vector<double>(N, scale);
    }
  }
  return {};
}

namespace {

// The squared threshold of each pixel threshold at a point of GT depth z.
struct Thresholds {
  bool fixed = false;
  std::array<double, kNumThresholds> fixed2{};
  double mean_focal = 0;

  Thresholds(const Tapvid3dOptions& options, double fx, double fy)
      : fixed(options.use_fixed_metric_threshold), mean_focal(std::sqrt(fx * fy)) {
    for (int k = 0; k < kNumThresholds; ++k) {
      fixed2[k] = kTapvid3dFixedThresholdsM[k] * kTapvid3dFixedThresholdsM[k];
    }
  }
};

// Adds one point's indicators, unweighted, into integer counters.
struct PointCounter {
  int64_t evaluated = 0, correct = 0, visible = 0;
  int64_t within[kNumThresholds] = {}, tp[kNumThresholds] = {}, fp[kNumThresholds] = {};

  template <typename Real>
  void Add(const Real* g, const Real* p, Real scale, bool gt_vis, bool pred_vis, const Thresholds& thr) {
    const Real dx = p[0] * scale - g[0];
    const Real dy = p[1] * scale - g[1];
    const Real dz = p[2] * scale - g[2];
    const Real d2 = dx * dx + dy * dy + dz * dz;
    ++evaluated;
    correct += gt_vis == pred_vis;
    visible += gt_vis;
    // (x * m)^2 == x^2 * m^2 exactly for the power-of-two x, so one product per point suffices.
    const Real m = static_cast<Real>(g[2] / thr.mean_focal);
    const Real m2 = m * m;
    for (int k = 0; k < kNumThresholds; ++k) {
      const Real t2 = thr.fixed ? static_cast<Real>(thr.fixed2[k])
                                : static_cast<Real>(kThresholds[k] * kThresholds[k]) * m2;
      const bool close = d2 < t2;
      within[k] += close && gt_vis;
      tp[k] += close && gt_vis && pred_vis;
      fp[k] += pred_vis && (!gt_vis || !close);
    }
  }

  TapvidCounts Weighted(double weight) const {
    TapvidCounts c;
    c.evaluated = weight * evaluated;
    c.occlusion_correct = weight * correct;
    c.visible = weight * visible;
    for (int k = 0; k < kNumThresholds; ++k) {
      c.within[k] = weight * within[k];
      c.true_positives[k] = weight * tp[k];
      c.false_positives[k] = weight * fp[k];
    }
    return c;
  }
};

template <typename Real>
TapvidCounts AccumulateTrack(const Tapvid3dInput<Real>& in,
                             const Thresholds& thr,
                             bool per_point_scale,
                             double scale,
                             int i) {
  const int T = in.num_frames;
  const size_t row = static_cast<size_t>(i) * T;
  PointCounter counter;
  const Real s = static_cast<Real>(scale);
  for (int t = 0; t < T; ++t) {
    const size_t index = row + t;
    if (!IsValid(in, index)) continue;
    const Real* g = in.gt_xyz + 3 * index;
    const Real* p = in.pred_xyz + 3 * index;
    const Real point_scale = per_point_scale ? g[2] / p[2] : s;
    counter.Add(g, p, point_scale, !in.gt_occluded[index], !in.pred_occluded[index], thr);
  }
  return counter.Weighted(1.0);
}

// The reference's local neighbourhood: track i is scored on every (j, t) whose GT lies within the
// radius of its own GT at t, predictions scaled by track i's scale, weighted by
// #visible(i) / max(1, #visible neighbours).
template <typename Real>
TapvidCounts AccumulateNeighborhood(const Tapvid3dInput<Real>& in,
                                    const Thresholds& thr,
                                    double radius,
                                    double scale,
                                    int i) {
  const int N = in.num_tracks, T = in.num_frames;
  const double radius2 = radius * radius;
  const Real s = static_cast<Real>(scale);
  PointCounter counter;
  int64_t own_visible = 0, neighbours_visible = 0;
  for (int t = 0; t < T; ++t) {
    const size_t centre = static_cast<size_t>(i) * T + t;
    if (!IsValid(in, centre)) continue;
    own_visible += !in.gt_occluded[centre];
    const Real* gc = in.gt_xyz + 3 * centre;
    for (int j = 0; j < N; ++j) {
      const size_t index = static_cast<size_t>(j) * T + t;
      if (!IsValid(in, index)) continue;
      const Real* g = in.gt_xyz + 3 * index;
      const double dx = g[0] - gc[0], dy = g[1] - gc[1], dz = g[2] - gc[2];
      if (!(dx * dx + dy * dy + dz * dz < radius2)) continue;
      const bool gt_vis = !in.gt_occluded[index];
      neighbours_visible += gt_vis;
      counter.Add(g, in.pred_xyz + 3 * index, s, gt_vis, !in.pred_occluded[index], thr);
    }
  }
  const double weight =
      static_cast<double>(own_visible) / std::max<double>(1.0, static_cast<double>(neighbours_visible));
  return counter.Weighted(weight);
}

}  // namespace

template <typename Real>
TapvidCounts AccumulateTapvid3dTrack(const Tapvid3dInput<Real>& in,
                                     const Tapvid3dOptions& options,
                                     double scale,
                                     int track) {
  const Thresholds thr(options, in.fx, in.fy);
  if (options.scaling == Tapvid3dScaling::kLocalNeighborhood) {
    return AccumulateNeighborhood(in, thr, options.local_neighborhood_thresh_m, scale, track);
  }
  return AccumulateTrack(in, thr, options.scaling == Tapvid3dScaling::kReproduce2d, scale, track);
}

namespace {

template <typename Real>
void CheckInput(const Tapvid3dInput<Real>& in, const Tapvid3dOptions& options) {
  options.Validate();
  LT3D_CHECK_INPUT(options.use_fixed_metric_threshold || (in.fx > 0 && in.fy > 0),
                   InvalidArgument,
                   "tapvid3d: focal lengths must be positive, got fx={} fy={}",
                   in.fx,
                   in.fy);
  const bool needs_queries = options.scaling == Tapvid3dScaling::kPerTrajectory ||
                             options.scaling == Tapvid3dScaling::kMedianOnQueries ||
                             options.scaling == Tapvid3dScaling::kLocalNeighborhood;
  LT3D_CHECK_INPUT(!needs_queries || in.num_tracks == 0 || in.query_frame,
                   InvalidArgument,
                   "tapvid3d: scaling '{}' needs query frames",
                   Tapvid3dScalingName(options.scaling));
}

}  // namespace

template <typename Real>
TapvidResult ComputeTapvid3d(const Tapvid3dInput<Real>& in, const Tapvid3dOptions& options) {
  CheckInput(in, options);
  LT3D_CHECK_INPUT(options.scaling != Tapvid3dScaling::kLocalNeighborhood,
                   InvalidArgument,
                   "tapvid3d: local_neighborhood scaling is defined per track only (use the trackwise "
                   "metrics)");
  const std::vector<double> scales = Tapvid3dTrackScales(in, options.scaling);
  const Thresholds thr(options, in.fx, in.fy);
  const bool per_point = options.scaling == Tapvid3dScaling::kReproduce2d;
  return TapvidResult::FromCounts(
      SumOverTrackBlocks<TapvidCounts>(in.num_tracks, [&](int begin, int end) {
        TapvidCounts c;
        for (int i = begin; i < end; ++i) {
          c += AccumulateTrack(in, thr, per_point, per_point ? 1.0 : scales[i], i);
        }
        return c;
      }));
}

template <typename Real>
std::vector<TapvidResult> ComputeTapvid3dTrackwise(const Tapvid3dInput<Real>& in,
                                                   const Tapvid3dOptions& options) {
  CheckInput(in, options);
  const std::vector<double> scales = Tapvid3dTrackScales(in, options.scaling);
  const bool per_point = options.scaling == Tapvid3dScaling::kReproduce2d;
  std::vector<TapvidResult> out(in.num_tracks);
  ParallelFor(0, in.num_tracks, [&](std::ptrdiff_t i) {
    const int track = static_cast<int>(i);
    out[i] = TapvidResult::FromCounts(
        AccumulateTapvid3dTrack(in, options, per_point ? 1.0 : scales[i], track));
  });
  return out;
}

namespace {

Tapvid3dInput<float> MakeInput(const TrackSet& gt, const TrackSet& pred, const Intrinsics& intrinsics) {
  CheckSameShape(gt, pred, "tapvid3d");
  Tapvid3dInput<float> in;
  in.num_tracks = gt.num_tracks;
  in.num_frames = gt.num_frames;
  in.gt_xyz = gt.xyz.data();
  in.pred_xyz = pred.xyz.data();
  in.gt_occluded = gt.occluded.data();
  in.pred_occluded = pred.occluded.data();
  in.valid = gt.valid.data();
  in.query_frame = gt.query_frame.data();
  in.fx = intrinsics.fx;
  in.fy = intrinsics.fy;
  return in;
}

}  // namespace

TapvidResult ComputeTapvid3d(const TrackSet& gt,
                             const TrackSet& pred,
                             const Intrinsics& intrinsics,
                             const Tapvid3dOptions& options) {
  return ComputeTapvid3d(MakeInput(gt, pred, intrinsics), options);
}

std::vector<TapvidResult> ComputeTapvid3dTrackwise(const TrackSet& gt,
                                                   const TrackSet& pred,
                                                   const Intrinsics& intrinsics,
                                                   const Tapvid3dOptions& options) {
  return ComputeTapvid3dTrackwise(MakeInput(gt, pred, intrinsics), options);
}

TrackSet TracksInCameraFrames(const TrackSet& tracks, const std::vector<Rigid3>& cams_from_world) {
  const std::string error = tracks.Validate();
  LT3D_CHECK_INPUT(error.empty(), InvalidArgument, "tracks: {}", error);
  LT3D_CHECK_INPUT(cams_from_world.size() == 1 ||
                       cams_from_world.size() == static_cast<size_t>(tracks.num_frames),
                   InvalidArgument,
                   "{} camera poses for {} frames: give one per frame or one for all",
                   cams_from_world.size(),
                   tracks.num_frames);
  auto pose = [&](int t) -> const Rigid3& {
    return cams_from_world.size() == 1 ? cams_from_world[0] : cams_from_world[t];
  };
  TrackSet out = tracks;
  for (int i = 0; i < tracks.num_tracks; ++i) {
    for (int t = 0; t < tracks.num_frames; ++t) {
      out.Xyz(i, t) = (pose(t) * tracks.Xyz(i, t).cast<double>()).cast<float>();
    }
    const int q = tracks.query_frame[i];
    if (q >= 0) {
      Eigen::Map<Eigen::Vector3f> query(&out.query_xyz[3 * i]);
      query = (pose(q) * query.cast<double>()).cast<float>();
    }
  }
  return out;
}

template std::vector<double> Tapvid3dTrackScales(const Tapvid3dInput<float>&, Tapvid3dScaling);
template std::vector<double> Tapvid3dTrackScales(const Tapvid3dInput<double>&, Tapvid3dScaling);
template TapvidCounts AccumulateTapvid3dTrack(const Tapvid3dInput<float>&, const Tapvid3dOptions&, double, int);
template TapvidCounts AccumulateTapvid3dTrack(const Tapvid3dInput<double>&, const Tapvid3dOptions&, double, int);
template TapvidResult ComputeTapvid3d(const Tapvid3dInput<float>&, const Tapvid3dOptions&);
template TapvidResult ComputeTapvid3d(const Tapvid3dInput<double>&, const Tapvid3dOptions&);
template std::vector<TapvidResult> ComputeTapvid3dTrackwise(const Tapvid3dInput<float>&, const Tapvid3dOptions&);
template std::vector<TapvidResult> ComputeTapvid3dTrackwise(const Tapvid3dInput<double>&, const Tapvid3dOptions&);

}  // namespace lt3d::metrics
