// Parallelism through TBB. All parallel loops in lt3d write to disjoint, index-addressed
// outputs (never order-dependent reductions), so results are bit-identical on any thread count.
#pragma once

#include <cstddef>
#include <functional>

namespace lt3d {

// Limits the worker threads of every later parallel loop (0 = all cores). Returns the count in use.
int SetNumThreads(int n);
int NumThreads();

// Keeps OpenBLAS (Debian's libopenblas0-pthread, where LibTorch's BLAS calls land) on the calling
// thread. Its pthread pool busy-waits in sched_yield after every call: measured behind a
// one-thread `lt3d train`, the pool kept the second core 100% busy (mostly system time), and the
// tracker's inference beside it ran at 2.8 instead of 4.3 frames/s. lt3d's matrix products are
// small, and its parallelism is TBB's and LibTorch's. Called by SetNumThreads and by the LibTorch
// entry points; harmless without OpenBLAS.
void SingleThreadedBlas();

// Calls fn(i) for i in [begin, end) in parallel.
void ParallelFor(std::ptrdiff_t begin, std::ptrdiff_t end, const std::function<void(std::ptrdiff_t)>& fn);

// For coarse items (videos, jobs, frames): each free worker takes the next index in order, so
// items put first start first and a long item holds up only its own worker. Lets every call
// finish, then rethrows the exception of the lowest index (deterministic whichever thread failed
// first).
void ParallelForRethrow(int n, const std::function<void(int)>& fn);

}  // namespace lt3d
