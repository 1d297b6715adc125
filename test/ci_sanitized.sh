#!/usr/bin/env bash
# The CI test command's sanitizer step (scripts/run.sh test): one clang build with ASan + UBSan
# (the library instrumented, with libFuzzer coverage) serves both
#   1. a subset of the unit tests under ASan + UBSan: core, nn, obs, env (the modules that parse
#      input and index memory: JSON, safetensors, the autodiff tape and ops, LiDAR, the world);
#      the whole suite under ASan is test/sanitizers.sh (about 35 minutes with its build);
#   2. a short libFuzzer run of each loader (test/fuzz/run_fuzzers.sh SECONDS).
#   test/ci_sanitized.sh [SECONDS=60]
# Environment: FUZZ_BUILD_DIR (default build-fuzz), JOBS (default nproc).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"
seconds="${1:-60}"
build="${FUZZ_BUILD_DIR:-build-fuzz}"
jobs="${JOBS:-$(nproc)}"
modules=(core nn obs env)

start=$SECONDS
bash test/fuzz/configure.sh "$build" ON
cmake --build "$build" -j "$jobs" --target "${modules[@]/#/coopnav_test_}"
echo "[sanitized] build of the library and the ${modules[*]} tests: $((SECONDS - start)) s"

start=$SECONDS
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}"
# A test program that cannot even list its tests registers none: that must fail, not pass empty.
for m in "${modules[@]}"; do
  n=$(ctest --test-dir "$build" -N -R "^$m:" | grep -c "Test *#" || true)
  [ "$n" -gt 0 ] || { echo "[sanitized] no $m tests were discovered in $build (does coopnav_test_$m start?)" >&2; exit 1; }
done
pattern="^($(IFS='|'; echo "${modules[*]}")):"
ctest --test-dir "$build" -R "$pattern" --output-on-failure -j "$jobs"
echo "[sanitized] ${modules[*]} tests under ASan + UBSan: $((SECONDS - start)) s"

FUZZ_BUILD_DIR="$build" FUZZ_JOBS="$jobs" FUZZ_BUILD_JOBS="$jobs" bash test/fuzz/run_fuzzers.sh "$seconds"
