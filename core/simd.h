// Which instruction set lt3d's kernels with an AVX2 path run (metrics/tapvid3d_avx2.cc; lifting's
// bilinear sampling, back-projection and world-cloud rows). The shipped build targets baseline
// x86-64 (SSE2); each AVX2 kernel is chosen at run time, gives the baseline kernel's bits (no
// FMA) and is tested against it.
//
// The level is read once: AVX2 where the CPU has it (and popcnt), unless the environment variable
// LT3D_SIMD=sse2 forces the baseline kernels everywhere (to time both, or for a CPU whose AVX2 is
// slow); any other value than sse2, avx2 or empty is an InvalidArgument naming the variable.
#pragma once

namespace lt3d::simd {

enum class Level { kSse2, kAvx2 };

// Whether this CPU runs AVX2 (and popcnt); false off x86-64.
bool Avx2Available();

// The level the kernels use now: the environment's choice at the first call, or SetLevel's.
Level ActiveLevel();

// For tests: switches the level (kAvx2 only where Avx2Available()); returns the previous one.
// Not to be called while another thread runs a kernel.
Level SetLevel(Level level);

}  // namespace lt3d::simd
