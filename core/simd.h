// Which instruction set lt3d's kernels with a vector path run (metrics/tapvid3d_avx2.cc and
// tapvid3d_avx512.cc; lifting's bilinear sampling, back-projection and world-cloud rows). The
// shipped build targets baseline x86-64 (SSE2); each AVX2 or AVX-512 kernel is chosen at run time,
// gives the baseline kernel's bits (no FMA) and is tested against it. The levels are ordered: a
// kernel with an AVX2 path and none for AVX-512 runs its AVX2 path at kAvx512.
//
// The level is read once: the best the CPU has (AVX-512 F, BW, VL and DQ with AVX2 and popcnt,
// else AVX2 and popcnt, else SSE2), unless the environment variable LT3D_SIMD caps it: sse2
// forces the baseline kernels everywhere, avx2 the AVX2 ones (to time each, or for a CPU whose
// wide vectors are slow); avx512 or empty is the best. Any other value is an InvalidArgument
// naming the variable.
#pragma once

namespace lt3d::simd {

enum class Level { kSse2, kAvx2, kAvx512 };

// Whether this CPU runs AVX2 (and popcnt); false off x86-64.
bool Avx2Available();

// Whether this CPU (and its operating system) runs the AVX-512 kernels: AVX-512 F, BW, VL and DQ,
// with AVX2 and popcnt; false off x86-64.
bool Avx512Available();

// The level the kernels use now: the environment's choice at the first call, or SetLevel's.
Level ActiveLevel();

// For tests: switches the level (kAvx2 only where Avx2Available(), kAvx512 only where
// Avx512Available()); returns the previous one.
// Not to be called while another thread runs a kernel.
Level SetLevel(Level level);

}  // namespace lt3d::simd
