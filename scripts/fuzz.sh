#!/usr/bin/env bash
# Builds the libFuzzer targets of fuzz/ with clang (-fsanitize=fuzzer,address,undefined), writes
# their seed corpora with the project's own writers, and runs each target for FUZZ_SECONDS
# (default 60), JOBS (default 2) targets at a time. Fails on any finding: a crash, a non-lt3d
# exception, a leak, a sanitizer report, a hang (an input taking longer than FUZZ_TIMEOUT
# seconds) or running out of FUZZ_RSS_MB memory.
# The input of a finding is left in ARTIFACTS (default BUILD_DIR/fuzz-artifacts). Leaks inside
# the third-party libraries listed in fuzz/lsan_suppressions.txt are not findings.
#
# Usage: scripts/fuzz.sh [BUILD_DIR] [TARGET...]   (default build-fuzz, every target)
# Needs: clang, libclang-rt-<version>-dev (libFuzzer and the sanitizer runtimes).
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${1:-${root}/build-fuzz}"
shift || true
seconds="${FUZZ_SECONDS:-60}"
timeout="${FUZZ_TIMEOUT:-10}"
rss_mb="${FUZZ_RSS_MB:-2048}"
jobs="${JOBS:-2}"
artifacts="${ARTIFACTS:-${build}/fuzz-artifacts}"
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  targets=(fuzz_npy fuzz_npz fuzz_pfm fuzz_flo fuzz_kubric_metadata fuzz_flyingthings_camera
           fuzz_tapvid3d fuzz_prediction_hdf5)
fi

CC="${CC:-clang}" CXX="${CXX:-clang++}" cmake -S "${root}" -B "${build}" \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS=-fsanitize=fuzzer-no-link \
  -DCMAKE_C_FLAGS=-fsanitize=fuzzer-no-link \
  -DLT3D_SANITIZE=address,undefined \
  -DLT3D_WITH_TORCH=OFF -DLT3D_BUILD_BENCH=OFF -DLT3D_BUILD_PYTHON=OFF -DLT3D_BUILD_FUZZ=ON \
  -DLT3D_BUILD_TESTS=ON  # (tests are configured, not built: loaders/ needs them configured)
cmake --build "${build}" -j"${jobs}" --target "${targets[@]}" lt3d_make_seed_corpus

export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1}"
export LSAN_OPTIONS="${LSAN_OPTIONS:-suppressions=${root}/fuzz/lsan_suppressions.txt:print_suppressions=0}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
seeds="${build}/fuzz-seeds"
rm -rf "${seeds}"
"${build}/fuzz/lt3d_make_seed_corpus" "${seeds}"
mkdir -p "${artifacts}"

# Runs one target; its output goes to BUILD_DIR/<target>.log.
fuzz_one() {
  local target="$1"
  local corpus="${build}/fuzz-corpus/${target}"
  mkdir -p "${corpus}"
  # The corpus folder comes first so that new coverage accumulates there between runs; the
  # seeds are read only.
  "${build}/fuzz/${target}" "${corpus}" "${seeds}/${target}" \
    -max_total_time="${seconds}" -timeout="${timeout}" -rss_limit_mb="${rss_mb}" \
    -max_len=65536 -print_final_stats=1 -artifact_prefix="${artifacts}/${target}-" \
    > "${build}/${target}.log" 2>&1
}

# JOBS targets at a time (each libFuzzer run is one process on one core).
failed=()
for ((first = 0; first < ${#targets[@]}; first += jobs)); do
  batch=("${targets[@]:first:jobs}")
  pids=()
  for target in "${batch[@]}"; do
    echo "== ${target}: ${seconds} s"
    fuzz_one "${target}" &
    pids+=($!)
  done
  for i in "${!batch[@]}"; do
    target="${batch[$i]}"
    if ! wait "${pids[$i]}"; then
      failed+=("${target}")
      tail -n 40 "${build}/${target}.log"
    fi
    echo "-- ${target}: $(grep -E "^stat::(number_of_executed_units|peak_rss_mb)" \
      "${build}/${target}.log" | tr -s ' ' | tr '\n' ' ')"
  done
done

if [ ${#failed[@]} -gt 0 ]; then
  echo "fuzz.sh: findings in: ${failed[*]} (inputs in ${artifacts})"
  exit 1
fi
echo "fuzz.sh: no findings in ${#targets[@]} targets, ${seconds} s each, ${jobs} at a time"
