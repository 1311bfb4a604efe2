#include "core/simd.h"

#include <atomic>
#include <cstdlib>
#include <string>

#include "core/error.h"

namespace lt3d::simd {

namespace {

// LT3D_SIMD: unset, empty or "avx2" (the best the CPU has), or "sse2".
Level LevelFromEnvironment() {
  const char* env = std::getenv("LT3D_SIMD");
  const std::string name = env ? env : "";
  LT3D_CHECK_INPUT(name.empty() || name == "avx2" || name == "sse2",
                   InvalidArgument,
                   "environment variable LT3D_SIMD='{}': expected sse2 or avx2 (or unset)",
                   name);
  return name == "sse2" || !Avx2Available() ? Level::kSse2 : Level::kAvx2;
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
  level_override.store(static_cast<int>(level), std::memory_order_relaxed);
  return previous;
}

}  // namespace lt3d::simd
