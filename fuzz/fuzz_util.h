// Shared harness of the libFuzzer targets: runs a parser on the fuzzer's bytes and accepts only
// lt3d::Error as the outcome of bad input. Any other exception aborts (libFuzzer reports it as a
// crash with the input that caused it), as do crashes, leaks and sanitizer reports.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/error.h"

namespace lt3d::fuzz {

template <typename Fn>
void ExpectOnlyLt3dErrors(Fn&& fn) {
  try {
    fn();
  } catch (const lt3d::Error&) {
    // The documented outcome of bad input.
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lt3d fuzz: non-lt3d exception escaped: %s\n", e.what());
    std::abort();
  } catch (...) {
    std::fprintf(stderr, "lt3d fuzz: unknown exception escaped\n");
    std::abort();
  }
}

// The readers of zip and HDF5 files take a path: the input goes to one temp file per process
// (named so that parallel fuzzing jobs do not collide), overwritten on every run.
inline std::filesystem::path TempInputPath(const std::string& suffix) {
  return std::filesystem::temp_directory_path() /
         ("lt3d_fuzz_" + std::to_string(::getpid()) + suffix);
}

inline std::filesystem::path WriteTempInput(const uint8_t* data, size_t size, const std::string& suffix) {
  const std::filesystem::path path = TempInputPath(suffix);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return path;
}

}  // namespace lt3d::fuzz
