#include "metrics/seed3d.h"

#include <cmath>
#include <limits>

#include "core/error.h"
#include "metrics/tapvid.h"

namespace lt3d::metrics {

const char* MotionClassName(int motion) { return motion == kMoving ? "moving" : "static"; }

void Seed3dOptions::Validate() const {
  LT3D_CHECK_INPUT(survival_threshold_m > 0 && std::isfinite(survival_threshold_m),
                   InvalidArgument,
                   "seed3d: survival_threshold_m must be a positive number, got {}",
                   survival_threshold_m);
}

Seed3dCounts& Seed3dCounts::operator+=(const Seed3dCounts& other) {
  mask += other.mask;
  occlusion_correct += other.occlusion_correct;
  visible += other.visible;
  occluded += other.occluded;
  for (int k = 0; k < kNumThresholds; ++k) {
    visible_within[k] += other.visible_within[k];
    occluded_within[k] += other.occluded_within[k];
  }
  survival_sum += other.survival_sum;
  survival_tracks += other.survival_tracks;
  for (int m = 0; m < kNumMotionClasses; ++m) {
    visible_by_motion[m] += other.visible_by_motion[m];
    occluded_by_motion[m] += other.occluded_by_motion[m];
    for (int k = 0; k < kNumThresholds; ++k) {
      visible_within_by_motion[m][k] += other.visible_within_by_motion[m][k];
      occluded_within_by_motion[m][k] += other.occluded_within_by_motion[m][k];
    }
  }
  return *this;
}

Seed3dResult Seed3dResult::FromCounts(const Seed3dCounts& counts) {
  Seed3dResult r;
  r.counts = counts;
  r.occlusion_accuracy = Ratio(counts.occlusion_correct, counts.mask);
  for (int k = 0; k < kNumThresholds; ++k) {
    r.delta[k] = Ratio(counts.visible_within[k], counts.visible);
    r.delta_occluded[k] = Ratio(counts.occluded_within[k], counts.occluded);
  }
  r.delta_avg = MeanOf(r.delta);
  r.delta_avg_occluded = MeanOf(r.delta_occluded);
  r.survival_rate = Ratio(counts.survival_sum, counts.survival_tracks);
  for (int m = 0; m < kNumMotionClasses; ++m) {
    for (int k = 0; k < kNumThresholds; ++k) {
      r.delta_by_motion[m][k] =
          Ratio(counts.visible_within_by_motion[m][k], counts.visible_by_motion[m]);
      r.delta_occluded_by_motion[m][k] =
          Ratio(counts.occluded_within_by_motion[m][k], counts.occluded_by_motion[m]);
    }
    r.delta_avg_by_motion[m] = MeanOf(r.delta_by_motion[m]);
    r.delta_avg_occluded_by_motion[m] = MeanOf(r.delta_occluded_by_motion[m]);
  }
  return r;
}

MetricMap Seed3dResult::Values() const {
  MetricMap m;
  m["occlusion_accuracy"] = occlusion_accuracy;
  for (int k = 0; k < kNumThresholds; ++k) {
    m[fmt::format("delta_{}cm", kThresholds[k])] = delta[k];
    m[fmt::format("delta_occluded_{}cm", kThresholds[k])] = delta_occluded[k];
  }
  m["delta_avg"] = delta_avg;
  m["delta_avg_occluded"] = delta_avg_occluded;
  m["survival_rate"] = survival_rate;
  for (int c = 0; c < kNumMotionClasses; ++c) {
    const char* name = MotionClassName(c);
    for (int k = 0; k < kNumThresholds; ++k) {
      m[fmt::format("delta_{}cm_{}", kThresholds[k], name)] = delta_by_motion[c][k];
      m[fmt::format("delta_occluded_{}cm_{}", kThresholds[k], name)] =
          delta_occluded_by_motion[c][k];
    }
    m[fmt::format("delta_avg_{}", name)] = delta_avg_by_motion[c];
    m[fmt::format("delta_avg_occluded_{}", name)] = delta_avg_occluded_by_motion[c];
  }
  return m;
}

nlohmann::json Seed3dResult::ToJson() const { return MetricMapToJson(Values()); }

template <typename Real>
Seed3dCounts AccumulateSeed3d(const Seed3dInput<Real>& in,
                              const Seed3dOptions& options,
                              int track_begin,
                              int track_end) {
  const int T = in.num_frames;
  std::array<Real, kNumThresholds> thr2;
  for (int k = 0; k < kNumThresholds; ++k) {
    thr2[k] = static_cast<Real>(kSeed3dThresholdsM[k] * kSeed3dThresholdsM[k]);
  }
  const Real survival2 =
      static_cast<Real>(options.survival_threshold_m * options.survival_threshold_m);
  const Real moving2 = static_cast<Real>(kMovingThresholdM * kMovingThresholdM);
  // Motion slot of a point: kStatic, kMoving, or 2 when its distance to the query point is NaN.
  constexpr int kMotionSlots = kNumMotionClasses + 1;
  const bool strided = options.query_mode == QueryMode::kStrided;

  Seed3dCounts out;
  for (int i = track_begin; i < track_end; ++i) {
    const int q = in.query_frame[i];
    if (q < 0) continue;
    const size_t row = static_cast<size_t>(i) * T;
    const Real* g = in.gt_xyz + 3 * row;
    const Real* p = in.pred_xyz + 3 * row;
    const uint8_t* go = in.gt_occluded + row;
    const uint8_t* po = in.pred_occluded + row;
    const uint8_t* v = in.valid ? in.valid + row : nullptr;

    // The query point; a query frame outside the video has none (every point unclassified).
    const Real nan = std::numeric_limits<Real>::quiet_NaN();
    const Real qx = q < T ? g[3 * q] : nan, qy = q < T ? g[3 * q + 1] : nan,
               qz = q < T ? g[3 * q + 2] : nan;

    // [GT occluded][motion slot][thresholds passed]: the thresholds increase, so a point within
    // one is within every larger one, and one increment per point records all five tests.
    // Consecutive points go to different lanes so that increments do not chain (see tapvid.h).
    int64_t lanes[kHistogramLanes][2][kMotionSlots][kNumThresholds + 1] = {};
    int64_t correct = 0;
    // Backward walk (strided only): frames survived since the last failure before q.
    int64_t back_run = 0, back_total = 0;
    int64_t fwd_survived = 0, fwd_total = 0;
    bool fwd_alive = true;

    auto score = [&](int t) -> bool {
      const Real dx = p[3 * t] - g[3 * t];
      const Real dy = p[3 * t + 1] - g[3 * t + 1];
      const Real dz = p[3 * t + 2] - g[3 * t + 2];
      const Real d2 = dx * dx + dy * dy + dz * dz;
      const bool o = go[t] != 0;
      correct += (po[t] != 0) == o;
      int passed = 0;
      for (int k = 0; k < kNumThresholds; ++k) passed += d2 < thr2[k];
      const Real mx = g[3 * t] - qx, my = g[3 * t + 1] - qy, mz = g[3 * t + 2] - qz;
      const Real m2 = mx * mx + my * my + mz * mz;
      const int motion = m2 > moving2 ? kMoving : (m2 <= moving2 ? kStatic : kNumMotionClasses);
      ++lanes[t % kHistogramLanes][o][motion][passed];
      // Written so that a NaN error fails the walk.
      return !(d2 <= survival2);
    };

    if (strided) {
      for (int t = 0; t < std::min(q, T); ++t) {
        if (v && !v[t]) continue;
        const bool fail = score(t);
        back_run = fail ? 0 : back_run + 1;
        ++back_total;
      }
    }
    for (int t = q + 1; t < T; ++t) {
      if (v && !v[t]) continue;
      const bool fail = score(t);
      fwd_alive = fwd_alive && !fail;
      fwd_survived += fwd_alive;
      ++fwd_total;
    }

    int64_t levels[2][kNumThresholds + 1] = {};
    int64_t motion_levels[2][kNumMotionClasses][kNumThresholds + 1] = {};
    for (const auto& lane : lanes) {
      for (int o = 0; o < 2; ++o) {
        for (int m = 0; m < kMotionSlots; ++m) {
          for (int passed = 0; passed <= kNumThresholds; ++passed) {
            levels[o][passed] += lane[o][m][passed];
            if (m < kNumMotionClasses) motion_levels[o][m][passed] += lane[o][m][passed];
          }
        }
      }
    }
    int64_t n = 0;
    for (int passed = 0; passed <= kNumThresholds; ++passed) {
      n += levels[0][passed] + levels[1][passed];
      out.visible += levels[0][passed];
      out.occluded += levels[1][passed];
      // Within threshold k <=> passed >= kNumThresholds - k.
      for (int k = kNumThresholds - passed; k < kNumThresholds; ++k) {
        out.visible_within[k] += levels[0][passed];
        out.occluded_within[k] += levels[1][passed];
      }
      for (int m = 0; m < kNumMotionClasses; ++m) {
        out.visible_by_motion[m] += motion_levels[0][m][passed];
        out.occluded_by_motion[m] += motion_levels[1][m][passed];
        for (int k = kNumThresholds - passed; k < kNumThresholds; ++k) {
          out.visible_within_by_motion[m][k] += motion_levels[0][m][passed];
          out.occluded_within_by_motion[m][k] += motion_levels[1][m][passed];
        }
      }
    }
    out.mask += n;
    out.occlusion_correct += correct;
    if (n > 0) {
      out.survival_sum += static_cast<double>(back_run + fwd_survived) /
                          static_cast<double>(back_total + fwd_total);
      ++out.survival_tracks;
    }
  }
  return out;
}

template <typename Real>
Seed3dResult ComputeSeed3d(const Seed3dInput<Real>& input, const Seed3dOptions& options) {
  options.Validate();
  return Seed3dResult::FromCounts(SumOverTrackBlocks<Seed3dCounts>(
      input.num_tracks,
      [&](int begin, int end) { return AccumulateSeed3d(input, options, begin, end); }));
}

Seed3dResult ComputeSeed3d(const TrackSet& gt, const TrackSet& pred, const Seed3dOptions& options) {
  CheckSameShape(gt, pred, "seed3d");
  Seed3dInput<float> in;
  in.num_tracks = gt.num_tracks;
  in.num_frames = gt.num_frames;
  in.gt_xyz = gt.xyz.data();
  in.pred_xyz = pred.xyz.data();
  in.gt_occluded = gt.occluded.data();
  in.pred_occluded = pred.occluded.data();
  in.valid = gt.valid.data();
  in.query_frame = gt.query_frame.data();
  return ComputeSeed3d(in, options);
}

template Seed3dCounts AccumulateSeed3d(const Seed3dInput<float>&, const Seed3dOptions&, int, int);
template Seed3dCounts AccumulateSeed3d(const Seed3dInput<double>&, const Seed3dOptions&, int, int);
template Seed3dResult ComputeSeed3d(const Seed3dInput<float>&, const Seed3dOptions&);
template Seed3dResult ComputeSeed3d(const Seed3dInput<double>&, const Seed3dOptions&);

}  // namespace lt3d::metrics
