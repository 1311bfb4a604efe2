// Data-parallel training across processes (`lt3d train` under torchrun-style environment
// variables or srun): where this process sits in the job, read from the environment. No LibTorch
// types here; the process group itself (c10d ProcessGroupGloo over a TCPStore rendezvous) lives in
// tracker/distributed.cc behind tracker/internal.h.
#pragma once

#include <functional>
#include <string>

namespace lt3d::tracker {

// The default port of the rendezvous under Slurm when MASTER_PORT is unset: every job of a
// cluster may share a first node, so the port is spread by the job id.
constexpr int kSlurmPortBase = 20000;
constexpr int kSlurmPortSpread = 20000;  // port = kSlurmPortBase + SLURM_JOB_ID % kSlurmPortSpread

struct DistributedEnv {
  int rank = 0;
  int world_size = 1;
  std::string master_addr;  // host of rank 0's TCPStore
  int master_port = 0;
  std::string source;  // "torchrun" (RANK/WORLD_SIZE/...), "slurm" (an srun task) or "" (one process)
  bool Active() const { return world_size > 1; }
};

// Reads, in this order:
//  - RANK and WORLD_SIZE (torchrun and any launcher of its kind), with MASTER_ADDR and MASTER_PORT
//    required beside them;
//  - an srun task (SLURM_STEP_ID set; a batch script itself is no task and trains alone):
//    SLURM_PROCID and SLURM_NTASKS, master the first host of SLURM_STEP_NODELIST (else
//    SLURM_JOB_NODELIST), where srun places task 0; MASTER_ADDR / MASTER_PORT override, the port
//    defaulting to kSlurmPortBase + SLURM_JOB_ID % kSlurmPortSpread;
//  - neither: one process (world size 1), which trains exactly as without this module.
// A world size of 1 from either is one process too. Throws InvalidArgument naming the variable
// that is missing or malformed. `getenv` is replaceable for tests.
DistributedEnv ReadDistributedEnv(const std::function<const char*(const char*)>& getenv = nullptr);

// The first host of a Slurm node list ("node[03-05,9],gpu1" -> "node03"; "a-[1-2]-ib[4,5]" ->
// "a-1-ib4"): the first comma-separated entry with every bracket replaced by its first value, as
// `scontrol show hostnames` lists it first. Throws InvalidArgument for an empty or unbalanced list.
std::string FirstSlurmHost(const std::string& nodelist);

}  // namespace lt3d::tracker
