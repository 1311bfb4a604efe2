// Parallelism through TBB. All parallel loops in lt3d write to disjoint, index-addressed
// outputs (never order-dependent reductions), so results are bit-identical on any thread count.
#pragma once

#include <cstddef>
#include <functional>

namespace lt3d {

// Limits the worker threads of every later parallel loop (0 = all cores). Returns the count in use.
int SetNumThreads(int n);
int NumThreads();

// Calls fn(i) for i in [begin, end) in parallel.
void ParallelFor(std::ptrdiff_t begin, std::ptrdiff_t end, const std::function<void(std::ptrdiff_t)>& fn);

// ParallelFor that lets every call finish, then rethrows the exception of the lowest index
// (deterministic whichever thread failed first).
void ParallelForRethrow(int n, const std::function<void(int)>& fn);

}  // namespace lt3d
