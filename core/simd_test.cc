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
  setenv("LT3D_SIMD", "avx1024", 1);
  CHECK_THROWS_WITH(
      simd::ActiveLevel(),
      Catch::Contains("LT3D_SIMD='avx1024'") && Catch::Contains("expected sse2, avx2 or avx512"));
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
  if (simd::Avx512Available()) {
    CHECK(simd::Avx2Available());
    simd::SetLevel(simd::Level::kAvx512);
    CHECK(simd::ActiveLevel() == simd::Level::kAvx512);
  } else {
    CHECK_THROWS_WITH(simd::SetLevel(simd::Level::kAvx512), Catch::Contains("no AVX-512"));
  }
}

// avx2 caps the level at AVX2 on a CPU with AVX-512 (this test case's own process under ctest).
TEST_CASE("simd: LT3D_SIMD=avx2 caps the level at AVX2", "[simd]") {
  setenv("LT3D_SIMD", "avx2", 1);
  const simd::Level expected = simd::Avx2Available() ? simd::Level::kAvx2 : simd::Level::kSse2;
  CHECK(simd::ActiveLevel() == expected);
  unsetenv("LT3D_SIMD");
}

}  // namespace
}  // namespace lt3d
