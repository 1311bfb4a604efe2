#include "core/parallel.h"

#include <dlfcn.h>

#include <algorithm>
#include <atomic>
#include <exception>
#include <memory>
#include <vector>
#include <thread>

#include <tbb/global_control.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>

namespace lt3d {

namespace {
std::unique_ptr<tbb::global_control> g_control;
int g_threads = 0;
}  // namespace

void SingleThreadedBlas() {
  static const bool done = [] {
    using SetThreads = void (*)(int);
    // Present when a BLAS that is OpenBLAS is loaded (LibTorch's, through libblas.so.3).
    if (void* f = dlsym(RTLD_DEFAULT, "openblas_set_num_threads")) reinterpret_cast<SetThreads>(f)(1);
    return true;
  }();
  (void)done;
}

int SetNumThreads(int n) {
  SingleThreadedBlas();
  const int hw = tbb::info::default_concurrency();
  g_threads = n > 0 ? n : hw;
  g_control = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                    static_cast<size_t>(g_threads));
  return g_threads;
}

int NumThreads() {
  return g_threads > 0 ? g_threads : tbb::info::default_concurrency();
}

void ParallelFor(std::ptrdiff_t begin, std::ptrdiff_t end, const std::function<void(std::ptrdiff_t)>& fn) {
  if (end <= begin) return;
  tbb::parallel_for(tbb::blocked_range<std::ptrdiff_t>(begin, end),
                    [&](const tbb::blocked_range<std::ptrdiff_t>& r) {
                      for (std::ptrdiff_t i = r.begin(); i != r.end(); ++i) fn(i);
                    });
}

void ParallelForRethrow(int n, const std::function<void(int)>& fn) {
  if (n <= 0) return;
  std::vector<std::exception_ptr> errors(n);
  // Greedy list scheduling: each worker takes the next index when it is free, so one long item
  // (a 600-frame video among 24-frame clips) holds up only its own worker. tbb::parallel_for
  // would give each worker a block of indices that the other cannot take once it has started.
  std::atomic<int> next{0};
  const int workers = std::min(n, NumThreads());
  tbb::parallel_for(0, workers, 1, [&](int) {
    for (int i = next.fetch_add(1); i < n; i = next.fetch_add(1)) {
      try {
        fn(i);
      } catch (...) {
        errors[i] = std::current_exception();
      }
    }
  }, tbb::simple_partitioner());
  for (const auto& e : errors) {
    if (e) std::rethrow_exception(e);
  }
}

}  // namespace lt3d
