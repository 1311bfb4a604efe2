// Helpers shared by the tracker's training and inference code (LibTorch; tracker/ only).
#pragma once

#include <chrono>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "tracker/distributed.h"
#include "tracker/model.h"
#include "tracker/tracker.h"

namespace lt3d::tracker {

// A [N,3] float tensor copy of an Eigen point matrix.
torch::Tensor ToTensor(const PointMatrix& points);

// The device training and inference run on: "cpu" or "cuda" (InvalidArgument when this LibTorch
// build has no CUDA or no GPU is visible, or for any other name).
torch::Device PickDevice(const std::string& name);

// Prepares the calling thread for LibTorch work on the CPU: OpenBLAS on this thread
// (SingleThreadedBlas), `threads` intra-op threads (0: leave the count as it is), and denormal
// floats flushed to zero (the setting is per thread). Measured: without the flush, stage-1 training
// slowed from 1.2 to 0.33 samples/s over its first thousand steps as values drifted into the
// denormal range; flushed, the same run gave the same logged losses at 1.1-1.25 samples/s.
void SetUpCpuThread(int threads);

// config.json of a checkpoint folder.
TrackerConfig ReadFolderConfig(const std::filesystem::path& dir);

// torch::save / torch::load through a temporary file, with errors naming the file.
void SaveModule(const TrackerNet& net, const std::filesystem::path& path);
// allow_missing_gate: a checkpoint written without the static gate (a stage-1 checkpoint, or one
// trained before the gate existed) loads into a net that has one, whose gate keeps its initial
// weights; for stage-2 initialisation and chaining, which never use the gate.
void LoadModule(TrackerNet& net, const std::filesystem::path& path, bool allow_missing_gate = false);

// The collectives of data-parallel training: a c10d ProcessGroupGloo (CPU tensors) over a
// TCPStore rendezvous at env.master_addr:master_port that rank 0 serves. Every collective waits at
// most `timeout`; one that fails (a rank died, or did not answer in time) throws lt3d::Error with one
// line naming this rank, the collective, the step and the timeout. Collectives must be called in
// the same order on every rank.
class DataParallel {
 public:
  DataParallel(const DistributedEnv& env, std::chrono::seconds timeout);  // joins the group
  ~DataParallel();
  DataParallel(const DataParallel&) = delete;
  DataParallel& operator=(const DataParallel&) = delete;
  int Rank() const { return env_.rank; }
  int WorldSize() const { return env_.world_size; }
  // Rank 0's values into every rank's tensors, in place. `what` names the collective in errors.
  void Broadcast(std::vector<torch::Tensor>& tensors, const std::string& what);
  // Sums `tensor` over the ranks, in place.
  void SumInPlace(torch::Tensor& tensor, const std::string& what);
  // Sums the gradients of `params` over the ranks in one collective. A parameter whose gradient is
  // undefined on every rank keeps it undefined (Adam then skips it, as in one process); one that
  // some rank left undefined counts zeros there.
  void SumGradients(const std::vector<torch::Tensor>& params, const std::string& what);

 private:
  struct Impl;
  DistributedEnv env_;
  std::chrono::seconds timeout_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace lt3d::tracker
