#include "core/simd.h"

#include <cstdlib>

#include <catch2/catch.hpp>

#include "core/error.h"

namespace lt3d {
namespace {

// The environment is read at the first call (each test case runs in its own process under
// ctest). A value that is neither sse2 nor avx2 is refused with one line naming the variable;
// sse2 forces the baseline level even on an AVX2 CPU.
TEST_CASE("simd: LT3D_SIMD picks the level, a bad value fails naming the variable", "[simd]") {
  setenv("LT3D_SIMD", "avx512", 1);
  CHECK_THROWS_WITH(simd::ActiveLevel(),
                    Catch::Contains("LT3D_SIMD='avx512'") && Catch::Contains("expected sse2 or avx2"));
  setenv("LT3D_SIMD", "sse2", 1);
  CHECK(simd::ActiveLevel() == simd::Level::kSse2);
  unsetenv("LT3D_SIMD");
  // Read once: the level stays the first successful reading's.
  CHECK(simd::ActiveLevel() == simd::Level::kSse2);
  if (simd::Avx2Available()) {
    CHECK(simd::SetLevel(simd::Level::kAvx2) == simd::Level::kSse2);
    CHECK(simd::ActiveLevel() == simd::Level::kAvx2);
  } else {
    CHECK_THROWS_AS(simd::SetLevel(simd::Level::kAvx2), InvalidArgument);
  }
}

}  // namespace
}  // namespace lt3d
