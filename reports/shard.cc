#include "reports/shard.h"

#include <algorithm>
#include <cstdlib>
#include <numeric>

#include <fmt/format.h>

#include "core/error.h"

namespace lt3d::reports {

namespace {

// A whole non-negative number, or -1.
long ParseCount(const std::string& text) {
  if (text.empty() || text.size() > 9 || !std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; })) {
    return -1;
  }
  return std::stol(text);
}

}  // namespace

ShardSpec ShardSpec::Parse(const std::string& text) {
  ShardSpec spec;
  if (text == "auto") {
    const char* id = std::getenv("SLURM_ARRAY_TASK_ID");
    const char* count = std::getenv("SLURM_ARRAY_TASK_COUNT");
    const char* min = std::getenv("SLURM_ARRAY_TASK_MIN");
    LT3D_CHECK_INPUT(id != nullptr && count != nullptr, InvalidArgument,
                     "--shard auto: SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT are not set (run it in a Slurm job "
                     "array, sbatch --array=0-<N-1>, or give --shard K/N)");
    const long task = ParseCount(id), n = ParseCount(count), first = min == nullptr ? 0 : ParseCount(min);
    LT3D_CHECK_INPUT(task >= 0 && n > 0 && first >= 0 && task >= first && task - first < n, InvalidArgument,
                     "--shard auto: SLURM_ARRAY_TASK_ID={} SLURM_ARRAY_TASK_COUNT={} SLURM_ARRAY_TASK_MIN={} do not name "
                     "one of N shards (expected a contiguous array, sbatch --array=0-<N-1>)",
                     id, count, min == nullptr ? "(unset)" : min);
    spec.index = static_cast<int>(task - first);
    spec.count = static_cast<int>(n);
    return spec;
  }
  const auto slash = text.find('/');
  const long k = slash == std::string::npos ? -1 : ParseCount(text.substr(0, slash));
  const long n = slash == std::string::npos ? -1 : ParseCount(text.substr(slash + 1));
  LT3D_CHECK_INPUT(k >= 0 && n > 0 && k < n, InvalidArgument,
                   "--shard '{}': expected K/N with 0 <= K < N (e.g. 0/4), or auto (a Slurm job array)", text);
  spec.index = static_cast<int>(k);
  spec.count = static_cast<int>(n);
  return spec;
}

std::string ShardSpec::Name() const { return fmt::format("{}/{}", index, count); }

std::vector<int> AssignShards(const std::vector<double>& costs, int num_shards) {
  LT3D_ASSERT(num_shards > 0);
  std::vector<size_t> order(costs.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return costs[a] > costs[b]; });
  std::vector<double> load(static_cast<size_t>(num_shards), 0.0);
  std::vector<int> owner(costs.size(), 0);
  for (size_t i : order) {
    const auto least = std::min_element(load.begin(), load.end());  // the first of equal loads
    owner[i] = static_cast<int>(least - load.begin());
    *least += costs[i];
  }
  return owner;
}

}  // namespace lt3d::reports
