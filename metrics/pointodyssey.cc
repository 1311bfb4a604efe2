#include "metrics/pointodyssey.h"

#include <cmath>
#include <limits>

#include "core/error.h"

namespace lt3d::metrics {

void Pips2Options::Validate() const {
  LT3D_CHECK_INPUT(width > 0 && height > 0,
                   InvalidArgument,
                   "pips2: image size {}x{} must be positive",
                   width,
                   height);
  LT3D_CHECK_INPUT(survival_threshold_px > 0,
                   InvalidArgument,
                   "pips2: survival_threshold_px must be positive, got {}",
                   survival_threshold_px);
}

MetricMap Pips2Result::Values() const {
  MetricMap m;
  for (int k = 0; k < kNumThresholds; ++k) m[fmt::format("d_{}", kThresholds[k])] = d[k];
  m["d_avg"] = d_avg;
  m["survival"] = survival;
  m["median_l2"] = median_l2;
  return m;
}

nlohmann::json Pips2Result::ToJson() const { return MetricMapToJson(Values()); }

template <typename Real>
Pips2Result ComputePips2(const Pips2Input<Real>& in, const Pips2Options& options) {
  options.Validate();
  const int N = in.num_tracks, S = in.num_frames;
  // pips2 divides both tracks by the scale before differencing; so do we.
  const double sx = options.width / 256.0, sy = options.height / 256.0;
  const double survival_threshold = options.survival_threshold_px;

  int64_t valid_after_first = 0;
  std::array<int64_t, kNumThresholds> within{};
  double survived = 0;
  double median_sum = 0;
  int64_t median_tracks = 0;
  std::vector<double> errors;
  errors.reserve(S);
  for (int i = 0; i < N; ++i) {
    const size_t row = static_cast<size_t>(i) * S;
    errors.clear();
    bool alive = true;
    for (int t = 0; t < S; ++t) {
      const size_t index = row + t;
      const double ex = in.pred_uv[2 * index] / sx - in.gt_uv[2 * index] / sx;
      const double ey = in.pred_uv[2 * index + 1] / sy - in.gt_uv[2 * index + 1] / sy;
      const double err = std::sqrt(ex * ex + ey * ey);
      const bool valid = !in.valid || in.valid[index];
      if (valid) {
        if (!(err <= survival_threshold)) alive = false;
        errors.push_back(std::isnan(err) ? std::numeric_limits<double>::infinity() : err);
        if (t > 0) {
          ++valid_after_first;
          for (int k = 0; k < kNumThresholds; ++k) within[k] += err < kThresholds[k];
        }
      }
      survived += alive;
    }
    if (!errors.empty()) {
      median_sum += NanMedian(errors);
      ++median_tracks;
    }
  }

  Pips2Result r;
  double d_sum = 0;
  for (int k = 0; k < kNumThresholds; ++k) {
    r.d[k] = valid_after_first == 0 ? NaN()
                                    : 100.0 * static_cast<double>(within[k]) /
                                          (1e-6 + static_cast<double>(valid_after_first));
    d_sum += r.d[k];
  }
  r.d_avg = d_sum / kNumThresholds;
  r.survival = Ratio(100.0 * survived, static_cast<double>(N) * S);
  r.median_l2 = Ratio(median_sum, static_cast<double>(median_tracks));
  return r;
}

Pips2Result ComputePips2(const TrackSet& gt, const TrackSet& pred, const Pips2Options& options) {
  CheckSameShape(gt, pred, "pips2");
  Pips2Input<float> in;
  in.num_tracks = gt.num_tracks;
  in.num_frames = gt.num_frames;
  in.gt_uv = gt.uv.data();
  in.pred_uv = pred.uv.data();
  in.valid = gt.valid.data();
  return ComputePips2(in, options);
}

void Pips2SelectionOptions::Validate() const {
  LT3D_CHECK_INPUT(width > 3 && height > 3,
                   InvalidArgument,
                   "pips2 selection: image size {}x{} too small",
                   width,
                   height);
  LT3D_CHECK_INPUT(num_points > 0,
                   InvalidArgument,
                   "pips2 selection: num_points must be positive, got {}",
                   num_points);
}

Pips2Selection SelectPips2Points(int num_tracks,
                                 int num_frames,
                                 const float* uv,
                                 const uint8_t* visible,
                                 const uint8_t* valid,
                                 const Pips2SelectionOptions& options) {
  options.Validate();
  const int N = num_tracks, S = num_frames;
  const float W = static_cast<float>(options.width), H = static_cast<float>(options.height);
  std::vector<float> clean_uv(uv, uv + static_cast<size_t>(N) * S * 2);
  std::vector<uint8_t> clean_vis(visible, visible + static_cast<size_t>(N) * S);
  std::vector<uint8_t> clean_valid(valid, valid + static_cast<size_t>(N) * S);

  std::vector<int> kept;
  for (int i = 0; i < N; ++i) {
    int good_frames = 0;
    double max_motion = 0;
    for (int t = 0; t < S; ++t) {
      const size_t index = static_cast<size_t>(i) * S + t;
      float& x = clean_uv[2 * index];
      float& y = clean_uv[2 * index + 1];
      const bool finite = std::isfinite(x) && std::isfinite(y);
      if (!std::isfinite(x)) x = 0;
      if (!std::isfinite(y)) y = 0;
      const bool out_of_bounds = x < 1 || x > W - 2 || y < 1 || y > H - 2;
      if (!finite || out_of_bounds) {
        clean_vis[index] = 0;
        clean_valid[index] = 0;
      }
      good_frames += clean_vis[index] && clean_valid[index];
      if (t > 0) {
        // Motion of the cleaned coordinates, as the loader measures it (before clamping).
        const double dx = static_cast<double>(x) - clean_uv[2 * (index - 1)];
        const double dy = static_cast<double>(y) - clean_uv[2 * (index - 1) + 1];
        max_motion = std::max(max_motion, std::sqrt(dx * dx + dy * dy));
      }
    }
    const size_t first = static_cast<size_t>(i) * S;
    const bool good_at_first = S > 0 && clean_vis[first] && clean_valid[first];
    if (good_at_first && good_frames >= options.min_visible_frames &&
        max_motion < options.max_motion_px) {
      kept.push_back(i);
    }
  }

  Pips2Selection out;
  out.num_frames = S;
  const int n = static_cast<int>(kept.size());
  const int take = std::min(n, options.num_points);
  // numpy's linspace(0, n-1, take) truncated to int: k * step, the last one exactly n-1.
  const double step = take > 1 ? static_cast<double>(n - 1) / (take - 1) : 0;
  for (int k = 0; k < take; ++k) {
    const int pick = (k == take - 1 && take > 1) ? n - 1 : static_cast<int>(k * step);
    out.track_ids.push_back(kept[pick]);
  }
  for (int id : out.track_ids) {
    for (int t = 0; t < S; ++t) {
      const size_t index = static_cast<size_t>(id) * S + t;
      out.uv.push_back(std::clamp(clean_uv[2 * index], -32.f, W + 32));
      out.uv.push_back(std::clamp(clean_uv[2 * index + 1], -32.f, H + 32));
      out.visible.push_back(clean_vis[index]);
      out.valid.push_back(clean_valid[index]);
    }
  }
  return out;
}

template Pips2Result ComputePips2(const Pips2Input<float>&, const Pips2Options&);
template Pips2Result ComputePips2(const Pips2Input<double>&, const Pips2Options&);

}  // namespace lt3d::metrics
