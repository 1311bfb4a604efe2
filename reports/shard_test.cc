#include "reports/shard.h"

#include <stdlib.h>

#include <algorithm>
#include <numeric>

#include <catch2/catch.hpp>

#include "core/error.h"

namespace lt3d::reports {
namespace {

std::vector<double> Loads(const std::vector<double>& costs, const std::vector<int>& owner, int n) {
  std::vector<double> load(n, 0.0);
  for (size_t i = 0; i < costs.size(); ++i) load[owner[i]] += costs[i];
  return load;
}

TEST_CASE("shard assignment: the long jobs spread over the shards, balanced better than dealing in order") {
  // Two long odyssey tracker jobs first in the list, then 20 kubric tracker jobs and 60 cheap ones,
  // as reproduce lists them.
  std::vector<double> costs = {600 * 256 * 50.0, 600 * 256 * 50.0};
  for (int i = 0; i < 20; ++i) costs.push_back(24 * 256 * 50.0);
  for (int i = 0; i < 60; ++i) costs.push_back(24 * 256 * 1.3);
  const int n = 4;
  const std::vector<int> owner = AssignShards(costs, n);
  REQUIRE(owner.size() == costs.size());
  for (int k : owner) CHECK((k >= 0 && k < n));
  CHECK(owner[0] != owner[1]);
  const auto load = Loads(costs, owner, n);
  const double total = std::accumulate(costs.begin(), costs.end(), 0.0);
  const double lpt_max = *std::max_element(load.begin(), load.end());
  // LPT is within 4/3 of the optimum, which is at least max(total / n, the longest job).
  CHECK(lpt_max <= 4.0 / 3.0 * std::max(total / n, costs[0]));
  // The wrong answer it must beat: dealing the list in order (job i to shard i mod n) puts both
  // long jobs on shards 0 and 1 with their share of the rest.
  std::vector<int> dealt(costs.size());
  for (size_t i = 0; i < costs.size(); ++i) dealt[i] = static_cast<int>(i % n);
  const auto dealt_load = Loads(costs, dealt, n);
  CHECK(lpt_max < *std::max_element(dealt_load.begin(), dealt_load.end()));
  // Deterministic: the same list gives the same owners.
  CHECK(AssignShards(costs, n) == owner);
  // One shard takes everything.
  const auto one = AssignShards(costs, 1);
  CHECK(std::all_of(one.begin(), one.end(), [](int k) { return k == 0; }));
}

TEST_CASE("shard spec: K/N and auto from a Slurm job array, one clear line otherwise") {
  const ShardSpec s = ShardSpec::Parse("1/3");
  CHECK(s.index == 1);
  CHECK(s.count == 3);
  CHECK(s.Name() == "1/3");
  for (const char* bad : {"3/3", "-1/2", "1/0", "1", "a/b", "1/2/3", ""}) {
    INFO(bad);
    CHECK_THROWS_WITH(ShardSpec::Parse(bad), Catch::Contains("expected K/N with 0 <= K < N"));
  }
  ::unsetenv("SLURM_ARRAY_TASK_ID");
  ::unsetenv("SLURM_ARRAY_TASK_COUNT");
  ::unsetenv("SLURM_ARRAY_TASK_MIN");
  CHECK_THROWS_WITH(ShardSpec::Parse("auto"), Catch::Contains("SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT are not set"));
  ::setenv("SLURM_ARRAY_TASK_ID", "2", 1);
  ::setenv("SLURM_ARRAY_TASK_COUNT", "4", 1);
  CHECK(ShardSpec::Parse("auto").Name() == "2/4");
  // An array numbered from 1 (--array=1-4): task 4 is shard 3.
  ::setenv("SLURM_ARRAY_TASK_ID", "4", 1);
  ::setenv("SLURM_ARRAY_TASK_MIN", "1", 1);
  CHECK(ShardSpec::Parse("auto").Name() == "3/4");
  // A stepped array (--array=0-6:2) has ids past the count.
  ::setenv("SLURM_ARRAY_TASK_ID", "6", 1);
  ::setenv("SLURM_ARRAY_TASK_MIN", "0", 1);
  CHECK_THROWS_WITH(ShardSpec::Parse("auto"), Catch::Contains("expected a contiguous array"));
  ::unsetenv("SLURM_ARRAY_TASK_ID");
  ::unsetenv("SLURM_ARRAY_TASK_COUNT");
  ::unsetenv("SLURM_ARRAY_TASK_MIN");
}

}  // namespace
}  // namespace lt3d::reports
