#include "metrics/aggregate.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <set>

#include "core/error.h"

namespace lt3d::metrics {

namespace {

std::set<std::string> MetricNames(const std::vector<MetricMap>& maps) {
  std::set<std::string> names;
  for (const MetricMap& m : maps) {
    for (const auto& entry : m) names.insert(entry.first);
  }
  return names;
}

double ValueOf(const MetricMap& m, const std::string& name) {
  auto it = m.find(name);
  return it == m.end() ? NaN() : it->second;
}

// Mean of the non-NaN values.
double DefinedMean(const std::vector<double>& values, int* count) {
  double sum = 0;
  int n = 0;
  for (double v : values) {
    if (std::isnan(v)) continue;
    sum += v;
    ++n;
  }
  if (count) *count = n;
  return Ratio(sum, n);
}

}  // namespace

double Percentile(const std::vector<double>& sorted, double fraction) {
  if (sorted.empty()) return NaN();
  const double position = fraction * static_cast<double>(sorted.size() - 1);
  const size_t below = static_cast<size_t>(std::floor(position));
  const size_t above = std::min(below + 1, sorted.size() - 1);
  const double w = position - static_cast<double>(below);
  return sorted[below] + w * (sorted[above] - sorted[below]);
}

std::vector<std::vector<int>> BootstrapDraws(int num_videos, int resamples, uint64_t seed) {
  std::vector<std::vector<int>> draws(num_videos > 0 ? resamples : 0);
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> pick(0, std::max(0, num_videos - 1));
  for (auto& draw : draws) {
    draw.resize(num_videos);
    for (int& v : draw) v = pick(rng);
  }
  return draws;
}

Interval BootstrapInterval(const std::vector<double>& values,
                           const std::vector<std::vector<int>>& draws,
                           double confidence) {
  std::vector<double> means;
  means.reserve(draws.size());
  std::vector<double> sample;
  for (const auto& draw : draws) {
    sample.resize(draw.size());
    for (size_t i = 0; i < draw.size(); ++i) sample[i] = values.at(draw[i]);
    const double m = DefinedMean(sample, nullptr);
    if (!std::isnan(m)) means.push_back(m);
  }
  std::sort(means.begin(), means.end());
  const double tail = (1 - confidence) / 2;
  return {Percentile(means, tail), Percentile(means, 1 - tail)};
}

void AggregateOptions::Validate() const {
  LT3D_CHECK_INPUT(bootstrap_resamples >= 0,
                   InvalidArgument,
                   "aggregate: bootstrap_resamples must be >= 0, got {}",
                   bootstrap_resamples);
  LT3D_CHECK_INPUT(confidence > 0 && confidence < 1,
                   InvalidArgument,
                   "aggregate: confidence must be in (0, 1), got {}",
                   confidence);
}

nlohmann::json AggregateResult::ToJson() const {
  nlohmann::json out = nlohmann::json::object();
  for (const auto& [name, s] : metrics) {
    out[name] = {{"mean", JsonNumber(s.mean)},
                 {"pooled", JsonNumber(s.pooled)},
                 {"ci_low", JsonNumber(s.ci_low)},
                 {"ci_high", JsonNumber(s.ci_high)},
                 {"num_videos", s.num_videos}};
  }
  return out;
}

MetricMap AggregateResult::Means() const {
  MetricMap out;
  for (const auto& [name, s] : metrics) out[name] = s.mean;
  return out;
}

AggregateResult AggregateVideos(const std::vector<MetricMap>& per_video,
                                const MetricMap& pooled,
                                const AggregateOptions& options) {
  options.Validate();
  const int V = static_cast<int>(per_video.size());
  // One shared set of resamples keeps the intervals of different metrics comparable.
  const std::vector<std::vector<int>> draws =
      BootstrapDraws(V, options.bootstrap_resamples, options.seed);

  AggregateResult result;
  for (const std::string& name : MetricNames(per_video)) {
    std::vector<double> values(V);
    for (int v = 0; v < V; ++v) values[v] = ValueOf(per_video[v], name);
    MetricSummary s;
    s.mean = DefinedMean(values, &s.num_videos);
    s.pooled = ValueOf(pooled, name);
    const Interval interval = BootstrapInterval(values, draws, options.confidence);
    s.ci_low = interval.low;
    s.ci_high = interval.high;
    result.metrics[name] = s;
  }
  return result;
}

SourceMeans MeanOfSourceMeans(const std::vector<MetricMap>& per_video,
                              const std::vector<std::string>& sources) {
  LT3D_CHECK_INPUT(per_video.size() == sources.size(),
                   InvalidArgument,
                   "source means: {} videos but {} source names",
                   per_video.size(),
                   sources.size());
  SourceMeans out;
  const std::set<std::string> source_names(sources.begin(), sources.end());
  const std::set<std::string> names = MetricNames(per_video);
  for (const std::string& source : source_names) {
    for (const std::string& name : names) {
      std::vector<double> values;
      for (size_t v = 0; v < per_video.size(); ++v) {
        if (sources[v] == source) values.push_back(ValueOf(per_video[v], name));
      }
      out.per_source[source][name] = DefinedMean(values, nullptr);
    }
  }
  for (const std::string& name : names) {
    std::vector<double> source_means;
    for (const auto& entry : out.per_source) source_means.push_back(entry.second.at(name));
    out.overall[name] = DefinedMean(source_means, nullptr);
  }
  return out;
}

}  // namespace lt3d::metrics
