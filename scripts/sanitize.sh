#!/usr/bin/env bash
# Builds the non-LibTorch modules and their tests with AddressSanitizer + UndefinedBehaviorSanitizer
# and runs every test. Any sanitizer report aborts the test that triggered it (the build uses
# -fno-sanitize-recover=all), so a clean exit means no report.
#
# Usage: scripts/sanitize.sh [BUILD_DIR]   (default build-asan; JOBS=N sets the build parallelism)
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${1:-${root}/build-asan}"
jobs="${JOBS:-2}"

# detect_leaks: leaks are findings too. halt_on_error is implied by -fno-sanitize-recover.
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=0:strict_string_checks=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"

start=$(date +%s)
cmake -S "${root}" -B "${build}" \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DLT3D_SANITIZE=address,undefined \
  -DLT3D_WITH_TORCH=OFF \
  -DLT3D_BUILD_BENCH=OFF \
  -DLT3D_BUILD_FUZZ=OFF
cmake --build "${build}" -j"${jobs}"
ctest --test-dir "${build}" --output-on-failure -j"${jobs}"
echo "sanitize.sh: all tests passed under address,undefined in $(( $(date +%s) - start )) s"
