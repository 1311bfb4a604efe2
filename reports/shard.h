// Sharding `lt3d reproduce` over machines (README, "Sharding and Slurm"): which shard a process
// is, and a deterministic, cost-balanced share of the (method, video) jobs for each shard.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace lt3d::reports {

struct ShardSpec {
  int index = 0;  // K, 0 <= K < count
  int count = 0;  // N; 0: not sharded

  // "K/N" with 0 <= K < N, or "auto": K and N of a Slurm job array (SLURM_ARRAY_TASK_ID less
  // SLURM_ARRAY_TASK_MIN, and SLURM_ARRAY_TASK_COUNT). InvalidArgument with one line otherwise.
  static ShardSpec Parse(const std::string& text);
  std::string Name() const;  // "K/N"
};

// One (method, video) unit of `lt3d reproduce`.
struct ReproduceJob {
  std::string method;  // a 2D tracker ("klt": every interpolation of it at once), a 3D method, ...
  std::string role, video;
  double cost = 0;  // frames x points x a weight of the method's kind (relative, not seconds)
  std::vector<std::filesystem::path> outputs;  // relative to the output folder; all there = done
  int shard = 0;  // its owner among ShardSpec::count shards

  std::string Id() const { return method + "/" + role + "/" + video; }
};

// Longest processing time first: the jobs by falling cost (ties in list order), each to the
// shard with the least cost so far (ties to the lowest index). The same list gives the same
// owners in every process; the costliest jobs land on different shards. Returns each job's shard.
std::vector<int> AssignShards(const std::vector<double>& costs, int num_shards);

}  // namespace lt3d::reports
