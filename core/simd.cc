#include "core/simd.h"

#include <atomic>
#include <cstdlib>
#include <string>

#include "core/error.h"

namespace lt3d::simd {

namespace {

Level BestAvailable() {
  if (Avx512Available()) return Level::kAvx512;
  return Avx2Available() ? Level::kAvx2 : Level::kSse2;
}

// LT3D_SIMD: unset, empty or "avx512" (the best the CPU has), "avx2" (at most AVX2) or "sse2".
Level LevelFromEnvironment() {
  const char* env = std::getenv("LT3D_SIMD");
  const std::string name = env ? env : "";
  LT3D_CHECK_INPUT(name.empty() || name == "avx512" || name == "avx2" || name == "sse2",
                   InvalidArgument,
                   "environment variable LT3D_SIMD='{}': expected sse2, avx2 or avx512 (or unset)",
                   name);
  const Level best = BestAvailable();
  if (name == "sse2") return Level::kSse2;
  if (name == "avx2" && best == Level::kAvx512) return Level::kAvx2;
  return best;
}

// -1: the environment's level; else SetLevel's.
std::atomic<int> level_override{-1};

}  // namespace

bool Avx2Available() {
#if defined(__x86_64__)
  static const bool available = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("popcnt");
  }();
  return available;
#else
  return false;
#endif
}

bool Avx512Available() {
#if defined(__x86_64__)
  // __builtin_cpu_supports reports an AVX-512 feature only where the operating system saves the
  // mask and 512-bit registers (XCR0), as it does AVX2's only with the YMM state.
  static const bool available = [] {
    __builtin_cpu_init();
    return Avx2Available() && __builtin_cpu_supports("avx512f") &&
           __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512vl") &&
           __builtin_cpu_supports("avx512dq");
  }();
  return available;
#else
  return false;
#endif
}

Level ActiveLevel() {
  const int chosen = level_override.load(std::memory_order_relaxed);
  if (chosen >= 0) return static_cast<Level>(chosen);
  static const Level from_environment = LevelFromEnvironment();
  return from_environment;
}

Level SetLevel(Level level) {
  const Level previous = ActiveLevel();
  LT3D_CHECK_INPUT(level != Level::kAvx2 || Avx2Available(),
                   InvalidArgument,
                   "simd::SetLevel: this CPU has no AVX2");
  LT3D_CHECK_INPUT(level != Level::kAvx512 || Avx512Available(),
                   InvalidArgument,
                   "simd::SetLevel: this CPU has no AVX-512 (F, BW, VL and DQ)");
  level_override.store(static_cast<int>(level), std::memory_order_relaxed);
  return previous;
}

}  // namespace lt3d::simd
