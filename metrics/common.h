// Shared pieces of the metrics module (lt3d_metrics): the TAP-Vid evaluation mask, the NaN
// convention, name -> value maps and their JSON form.
//
// Conventions of every metric in this module (spec/metrics.md):
// - Array-level kernels read flat, track-major arrays [N][T][...] through small view structs;
//   occlusion and validity flags are uint8 (1 = occluded / valid), a null `valid` means all valid.
// - A ratio whose denominator is zero is NaN in memory and `null` in JSON, never 0.
// - A NaN prediction is a miss: every "within threshold" test is written so NaN fails it.
// - Counts are kept apart from the ratios so that videos can be pooled by summing counts.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/parallel.h"
#include "core/tracks.h"

namespace lt3d::metrics {

inline constexpr int kNumThresholds = 5;
// TAP-Vid pixel thresholds (also the seed paper's centimetre thresholds and the pips2 d_x).
inline constexpr std::array<int, kNumThresholds> kThresholds = {1, 2, 4, 8, 16};

inline double NaN() { return std::numeric_limits<double>::quiet_NaN(); }

// num / den, NaN when den is 0.
inline double Ratio(double num, double den) { return den == 0 ? NaN() : num / den; }

// Mean of the values, NaN as soon as one is NaN (numpy's np.mean, as the references use it).
template <size_t K>
double MeanOf(const std::array<double, K>& values) {
  double sum = 0;
  for (double v : values) sum += v;
  return sum / static_cast<double>(K);
}

// numpy's median of the non-NaN values (mean of the two middle ones for an even count), NaN
// when there are none. Reorders `values`.
double NanMedian(std::vector<double>& values);

// Whether frame t of a track queried at frame q is scored (TAP-Vid convention): 'first' scores
// t > q, 'strided' every t != q. A track with q < 0 was never queried and scores nothing.
inline bool InEvalMask(QueryMode mode, int t, int q) {
  if (q < 0) return false;
  return mode == QueryMode::kFirst ? t > q : t != q;
}

QueryMode ParseQueryMode(const std::string& name);  // "first" | "strided"
std::string QueryModeName(QueryMode mode);

// Tracks per parallel work item; fixed so that sums are added in the same order on any thread
// count.
inline constexpr int kTrackBlock = 64;

// Calls block_fn(begin, end) -> Counts over fixed blocks of tracks in parallel and adds the
// block results in block order.
template <typename Counts, typename BlockFn>
Counts SumOverTrackBlocks(int num_tracks, const BlockFn& block_fn) {
  const int num_blocks = (num_tracks + kTrackBlock - 1) / kTrackBlock;
  std::vector<Counts> partial(num_blocks);
  ParallelFor(0, num_blocks, [&](std::ptrdiff_t b) {
    const int begin = static_cast<int>(b) * kTrackBlock;
    partial[b] = block_fn(begin, std::min(num_tracks, begin + kTrackBlock));
  });
  Counts total;
  for (const Counts& c : partial) total += c;
  return total;
}

// Throws InvalidArgument naming `what` unless both track sets are well formed and of the same
// shape.
void CheckSameShape(const TrackSet& gt, const TrackSet& pred, const char* what);

// A flat view of a result: reference metric name -> value (NaN allowed).
using MetricMap = std::map<std::string, double>;

// JSON object with NaN written as null.
nlohmann::json MetricMapToJson(const MetricMap& values);
// JSON object name -> array over tracks, NaN written as null.
nlohmann::json TrackwiseToJson(const std::map<std::string, std::vector<double>>& values);

// Writes a double as JSON, NaN and infinities as null.
nlohmann::json JsonNumber(double value);

}  // namespace lt3d::metrics
