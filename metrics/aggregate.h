// Aggregation of per-video metric values into benchmark numbers: the mean over videos (the number a
// paper reports), the pooled value (from summed counts, computed by the caller with each result's
// FromCounts), and a seeded percentile-bootstrap confidence interval over videos. TAPVid-3D
// averages within each data source first, then over the source means.
//
// A video whose value of a metric is NaN (e.g. no visible point) is left out of that metric's mean
// and bootstrap, and the count of videos used is reported with it.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "metrics/common.h"

namespace lt3d::metrics {

struct AggregateOptions {
  int bootstrap_resamples = 1000;
  double confidence = 0.95;
  uint64_t seed = 0;

  void Validate() const;
};

struct MetricSummary {
  double mean = NaN();    // mean over the videos where the metric is defined
  double pooled = NaN();  // from the summed counts; NaN when the caller gave none
  double ci_low = NaN();  // bootstrap percentile interval of the mean
  double ci_high = NaN();
  int num_videos = 0;  // videos where the metric is defined
};

struct AggregateResult {
  std::map<std::string, MetricSummary> metrics;

  // {name: {mean, pooled, ci_low, ci_high, num_videos}}, NaN as null.
  nlohmann::json ToJson() const;
  // name -> mean over videos.
  MetricMap Means() const;
};

// Summaries of every metric named in any video. `pooled` (may be empty) gives the pooled values.
// The bootstrap draws the same video indices for every metric, from a generator seeded by
// options.seed, so the result is reproducible.
AggregateResult AggregateVideos(const std::vector<MetricMap>& per_video,
                                const MetricMap& pooled,
                                const AggregateOptions& options);

// The pieces of AggregateVideos' interval, public so that they can be checked against numpy.
//
// numpy.percentile(sorted, 100 * fraction) with its default linear interpolation, of values in
// ascending order; NaN when there are none.
double Percentile(const std::vector<double>& sorted, double fraction);
// `resamples` draws of `num_videos` video indices each, uniform in [0, num_videos), from
// std::mt19937_64 seeded by `seed` (none when num_videos is 0).
std::vector<std::vector<int>> BootstrapDraws(int num_videos, int resamples, uint64_t seed);
struct Interval {
  double low = NaN();
  double high = NaN();
};
// The percentile interval at `confidence` of the mean of `values` over each draw (the NaN values
// of a draw are left out of its mean; a draw of only NaN is left out). {NaN, NaN} with no draws.
Interval BootstrapInterval(const std::vector<double>& values,
                           const std::vector<std::vector<int>>& draws,
                           double confidence);

// TAPVid-3D's benchmark number: per metric, the mean over the videos of each source (adt,
// drivetrack, pstudio...), then the mean of those source means. `sources[v]` names video v's
// source.
struct SourceMeans {
  std::map<std::string, MetricMap> per_source;  // source -> metric -> mean over its videos
  MetricMap overall;                            // metric -> mean of the source means
};
SourceMeans MeanOfSourceMeans(const std::vector<MetricMap>& per_video,
                              const std::vector<std::string>& sources);

}  // namespace lt3d::metrics
