#include "metrics/reference.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/error.h"

namespace lt3d::metrics::reference {

namespace {

template <typename Real>
double Distance(const Real* a, const Real* b, int dims) {
  double sum = 0;
  for (int d = 0; d < dims; ++d)
    sum += (static_cast<double>(a[d]) - b[d]) * (static_cast<double>(a[d]) - b[d]);
  return std::sqrt(sum);
}

bool IsValid(const uint8_t* valid, size_t index) { return valid == nullptr || valid[index] != 0; }

// Median by sorting the non-NaN values.
double SortedMedian(std::vector<double> values) {
  std::vector<double> kept;
  for (double v : values) {
    if (!std::isnan(v)) kept.push_back(v);
  }
  if (kept.empty()) return NaN();
  std::sort(kept.begin(), kept.end());
  const size_t n = kept.size();
  return n % 2 == 1 ? kept[n / 2] : (kept[n / 2 - 1] + kept[n / 2]) / 2;
}

double MeanIgnoringNaN(const std::vector<double>& values) {
  double sum = 0;
  int n = 0;
  for (double v : values) {
    if (std::isnan(v)) continue;
    sum += v;
    ++n;
  }
  return n == 0 ? NaN() : sum / n;
}

}  // namespace

template <typename Real>
Seed3dResult Seed3d(const Seed3dInput<Real>& in, const Seed3dOptions& options) {
  Seed3dCounts c;
  const int T = in.num_frames;
  for (int i = 0; i < in.num_tracks; ++i) {
    const int q = in.query_frame[i];
    std::vector<int> frames;
    for (int t = 0; t < T; ++t) {
      const size_t index = static_cast<size_t>(i) * T + t;
      if (InEvalMask(options.query_mode, t, q) && IsValid(in.valid, index)) frames.push_back(t);
    }
    auto error = [&](int t) {
      const size_t index = static_cast<size_t>(i) * T + t;
      return Distance(in.pred_xyz + 3 * index, in.gt_xyz + 3 * index, 3);
    };
    for (int t : frames) {
      const size_t index = static_cast<size_t>(i) * T + t;
      const bool occluded = in.gt_occluded[index] != 0;
      const double e = error(t);
      ++c.mask;
      if ((in.pred_occluded[index] != 0) == occluded) ++c.occlusion_correct;
      if (occluded) {
        ++c.occluded;
      } else {
        ++c.visible;
      }
      for (int k = 0; k < kNumThresholds; ++k) {
        if (e < kSeed3dThresholdsM[k]) (occluded ? c.occluded_within[k] : c.visible_within[k]) += 1;
      }
      // Moving: the GT point is more than 1 cm from the GT point at the query frame.
      if (q >= T) continue;
      const double from_query = Distance(in.gt_xyz + 3 * index,
                                         in.gt_xyz + 3 * (static_cast<size_t>(i) * T + q), 3);
      if (std::isnan(from_query)) continue;
      const int motion = from_query > kMovingThresholdM ? kMoving : kStatic;
      (occluded ? c.occluded_by_motion : c.visible_by_motion)[motion] += 1;
      for (int k = 0; k < kNumThresholds; ++k) {
        if (e < kSeed3dThresholdsM[k]) {
          (occluded ? c.occluded_within_by_motion : c.visible_within_by_motion)[motion][k] += 1;
        }
      }
    }
    if (frames.empty()) continue;
    std::vector<int> forward, backward;
    for (int t : frames) (t > q ? forward : backward).push_back(t);
    std::reverse(backward.begin(), backward.end());
    int survived = 0;
    for (const std::vector<int>* walk : {&forward, &backward}) {
      for (int t : *walk) {
        if (!(error(t) <= options.survival_threshold_m)) break;
        ++survived;
      }
    }
    c.survival_sum += static_cast<double>(survived) / static_cast<double>(frames.size());
    ++c.survival_tracks;
  }
  return Seed3dResult::FromCounts(c);
}

template <typename Real>
TapvidResult Tapvid2d(const Tapvid2dInput<Real>& in, QueryMode mode) {
  TapvidCounts c;
  const int T = in.num_frames;
  for (int i = 0; i < in.num_tracks; ++i) {
    for (int t = 0; t < T; ++t) {
      const size_t index = static_cast<size_t>(i) * T + t;
      if (!InEvalMask(mode, t, in.query_frame[i]) || !IsValid(in.valid, index)) continue;
      const double dx =
          (static_cast<double>(in.pred_uv[2 * index]) - in.gt_uv[2 * index]) * in.scale_x;
      const double dy =
          (static_cast<double>(in.pred_uv[2 * index + 1]) - in.gt_uv[2 * index + 1]) * in.scale_y;
      const double e = std::sqrt(dx * dx + dy * dy);
      const bool gt_visible = !in.gt_occluded[index], pred_visible = !in.pred_occluded[index];
      c.evaluated += 1;
      c.occlusion_correct += gt_visible == pred_visible;
      c.visible += gt_visible;
      for (int k = 0; k < kNumThresholds; ++k) {
        const bool close = e < kThresholds[k];
        c.within[k] += close && gt_visible;
        c.true_positives[k] += close && gt_visible && pred_visible;
        c.false_positives[k] += (!gt_visible && pred_visible) || (!close && pred_visible);
      }
    }
  }
  return TapvidResult::FromCounts(c);
}

template <typename Real>
TapvidResult Tapvid3d(const Tapvid3dInput<Real>& in, const Tapvid3dOptions& options) {
  LT3D_ASSERT(options.scaling != Tapvid3dScaling::kLocalNeighborhood);
  const int N = in.num_tracks, T = in.num_frames;
  auto norm = [](const Real* x) {
    const double s = static_cast<double>(x[0]) * x[0] + static_cast<double>(x[1]) * x[1] +
                     static_cast<double>(x[2]) * x[2];
    return std::isnan(s) ? NaN() : std::sqrt(std::max(1e-12, s));
  };
  auto floored = [](double z) { return std::isnan(z) ? NaN() : std::max(z, 1e-12); };
  auto both_visible = [&](size_t index) {
    return IsValid(in.valid, index) && !in.gt_occluded[index] && !in.pred_occluded[index];
  };
  // Scale of point (i, t).
  std::vector<double> track_scale(N, 1.0);
  const Tapvid3dScaling mode = options.scaling;
  if (mode == Tapvid3dScaling::kMedian || mode == Tapvid3dScaling::kMean ||
      mode == Tapvid3dScaling::kMedianOnQueries) {
    std::vector<double> gt_norms, pred_norms;
    for (int i = 0; i < N; ++i) {
      for (int t = 0; t < T; ++t) {
        if (mode == Tapvid3dScaling::kMedianOnQueries && t != in.query_frame[i]) continue;
        const size_t index = static_cast<size_t>(i) * T + t;
        if (!both_visible(index)) continue;
        gt_norms.push_back(norm(in.gt_xyz + 3 * index));
        pred_norms.push_back(norm(in.pred_xyz + 3 * index));
      }
    }
    const double s = mode == Tapvid3dScaling::kMean
                         ? MeanIgnoringNaN(gt_norms) / MeanIgnoringNaN(pred_norms)
                         : SortedMedian(gt_norms) / SortedMedian(pred_norms);
    std::fill(track_scale.begin(), track_scale.end(), s);
  } else if (mode == Tapvid3dScaling::kPerTrajectory) {
    for (int i = 0; i < N; ++i) {
      const size_t index = static_cast<size_t>(i) * T + in.query_frame[i];
      track_scale[i] = floored(in.gt_xyz[3 * index + 2]) / floored(in.pred_xyz[3 * index + 2]);
    }
  }

  TapvidCounts c;
  const double mean_focal = std::sqrt(in.fx * in.fy);
  for (int i = 0; i < N; ++i) {
    for (int t = 0; t < T; ++t) {
      const size_t index = static_cast<size_t>(i) * T + t;
      if (!IsValid(in.valid, index)) continue;
      const Real* g = in.gt_xyz + 3 * index;
      const Real* p = in.pred_xyz + 3 * index;
      const double s =
          mode == Tapvid3dScaling::kReproduce2d ? static_cast<double>(g[2]) / p[2] : track_scale[i];
      double e2 = 0;
      for (int d = 0; d < 3; ++d) e2 += (p[d] * s - g[d]) * (p[d] * s - g[d]);
      const double e = std::sqrt(e2);
      const bool gt_visible = !in.gt_occluded[index], pred_visible = !in.pred_occluded[index];
      c.evaluated += 1;
      c.occlusion_correct += gt_visible == pred_visible;
      c.visible += gt_visible;
      for (int k = 0; k < kNumThresholds; ++k) {
        const double threshold = options.use_fixed_metric_threshold
                                     ? kTapvid3dFixedThresholdsM[k]
                                     : kThresholds[k] * g[2] / mean_focal;
        const bool close = e < std::abs(threshold);
        c.within[k] += close && gt_visible;
        c.true_positives[k] += close && gt_visible && pred_visible;
        c.false_positives[k] += (!gt_visible && pred_visible) || (!close && pred_visible);
      }
    }
  }
  return TapvidResult::FromCounts(c);
}

template Seed3dResult Seed3d(const Seed3dInput<float>&, const Seed3dOptions&);
template Seed3dResult Seed3d(const Seed3dInput<double>&, const Seed3dOptions&);
template TapvidResult Tapvid2d(const Tapvid2dInput<float>&, QueryMode);
template TapvidResult Tapvid2d(const Tapvid2dInput<double>&, QueryMode);
template TapvidResult Tapvid3d(const Tapvid3dInput<float>&, const Tapvid3dOptions&);
template TapvidResult Tapvid3d(const Tapvid3dInput<double>&, const Tapvid3dOptions&);

}  // namespace lt3d::metrics::reference
