#include "core/parallel.h"

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <catch2/catch.hpp>

namespace lt3d {
namespace {

// Restores the thread count of the rest of the test binary.
struct ThreadCount {
  explicit ThreadCount(int n) : previous(NumThreads()) { SetNumThreads(n); }
  ~ThreadCount() { SetNumThreads(previous); }
  int previous;
};

TEST_CASE("ParallelForRethrow: a long first item holds up only its own worker", "[parallel]") {
  ThreadCount threads(2);
  if (NumThreads() < 2 || std::thread::hardware_concurrency() < 2) {
    WARN("one core: nothing runs beside the long item");
    return;
  }
  // Item 0 waits until every other item is done (as a 600-frame video among short clips takes
  // longer than all of them). With workers that take the next free index, the second worker runs
  // items 1..n-1 meanwhile. The wrong answer, blocks of indices per worker (tbb::parallel_for's
  // ranges), leaves the items after 0 in its block waiting behind it: item 0 then times out.
  const int n = 64;
  std::atomic<int> others_done{0};
  std::vector<int> calls(n, 0);
  bool others_finished_during_item0 = false;
  ParallelForRethrow(n, [&](int i) {
    ++calls[i];
    if (i == 0) {
      const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
      while (others_done.load() < n - 1 && std::chrono::steady_clock::now() < deadline) {
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
      others_finished_during_item0 = others_done.load() == n - 1;
    } else {
      ++others_done;
    }
  });
  CHECK(others_finished_during_item0);
  for (int i = 0; i < n; ++i) CHECK(calls[i] == 1);
}

TEST_CASE("ParallelForRethrow: one thread runs the items in order, errors rethrow the lowest index",
          "[parallel]") {
  {
    ThreadCount threads(1);
    std::vector<int> order;
    ParallelForRethrow(10, [&](int i) { order.push_back(i); });
    CHECK(order == std::vector<int>({0, 1, 2, 3, 4, 5, 6, 7, 8, 9}));
  }
  ThreadCount threads(2);
  std::atomic<int> calls{0};
  try {
    ParallelForRethrow(40, [&](int i) {
      ++calls;
      if (i == 7 || i == 3 || i == 31) throw std::runtime_error("item " + std::to_string(i));
    });
    FAIL("no exception");
  } catch (const std::runtime_error& e) {
    CHECK(std::string(e.what()) == "item 3");
  }
  CHECK(calls.load() == 40);  // every item ran, the failing ones too
  ParallelForRethrow(0, [&](int) { FAIL("called for n = 0"); });
}

}  // namespace
}  // namespace lt3d
