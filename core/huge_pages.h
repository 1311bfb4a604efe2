// Large arrays on transparent huge pages. On this project's machines (KVM guests, THP in
// `madvise` mode) the first touch of each 4 KiB page costs about 5 us of the touching thread's
// CPU time: 100 MB of fresh zeroed memory took 114-139 ms, and 18 ms with the huge-page hint
// (measured once with a plain allocate-and-memset loop, best of 7). Kernels that return or use
// arrays of tens of megabytes (lifting/lift.cc) spend more on those faults than on their work,
// so they allocate through these helpers. Where the hint is unknown it does nothing.
#pragma once

#include <cstddef>
#include <memory>
#include <vector>

namespace lt3d {

// Asks the kernel to back the 2 MiB-aligned pages inside [data, data + bytes) with huge pages.
// Call it before those pages are first written; it never fails (the hint may be ignored).
void AdviseHugePages(void* data, size_t bytes);

// v = n copies of `value`, its storage reserved and advised before it is first written.
template <typename T>
void AssignOnHugePages(std::vector<T>& v, size_t n, const T& value) {
  v.clear();
  v.reserve(n);
  AdviseHugePages(v.data(), n * sizeof(T));
  v.assign(n, value);
}

// v empty, with capacity for n elements, reserved and advised: for a vector that grows by
// appends or resizes into that capacity.
template <typename T>
void ReserveOnHugePages(std::vector<T>& v, size_t n) {
  v.clear();
  v.reserve(n);
  AdviseHugePages(v.data(), n * sizeof(T));
}

// n default-initialised elements (for arithmetic types: not written), advised: for scratch
// arrays whose every element is written before it is read, where a zero fill would be a wasted
// pass over memory.
template <typename T>
std::unique_ptr<T[]> UninitialisedOnHugePages(size_t n) {
  std::unique_ptr<T[]> p(new T[n]);
  AdviseHugePages(p.get(), n * sizeof(T));
  return p;
}

// v = a copy of `source`, likewise.
template <typename T>
void CopyOnHugePages(std::vector<T>& v, const std::vector<T>& source) {
  v.clear();
  v.reserve(source.size());
  AdviseHugePages(v.data(), source.size() * sizeof(T));
  v.assign(source.begin(), source.end());
}

}  // namespace lt3d
