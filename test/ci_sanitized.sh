#!/usr/bin/env bash
# The CI test command's sanitizer step (scripts/run.sh test): one clang build with ASan + UBSan
# (the library instrumented, with libFuzzer coverage) serves both
#   1. a subset of the unit tests under ASan + UBSan: core, nn, obs, env (the modules that parse
#      input and index memory: JSON, safetensors, the autodiff tape and ops, LiDAR, the world);
#      the whole suite under ASan is test/sanitizers.sh (about 35 minutes with its build);
#   2. a short libFuzzer run of each loader (test/fuzz/run_fuzzers.sh SECONDS).
#   test/ci_sanitized.sh [SECONDS=60]
# Environment: FUZZ_BUILD_DIR (default build-fuzz), JOBS (default nproc).
#
# Each unit test program runs once, all its test cases in one process (what ctest's one process
# per test case costs under ASan: the env program's 800-maze generator corpus, which its test
# cases share, was rebuilt in three processes; 58 ASan process starts and leak checks). The run
# must report as many test cases as the program lists. With JOBS >= 2 the programs and the three
# fuzz targets run in two lanes, each one process at a time, so every fuzz target still has a
# core for its SECONDS: lane 1 the unit tests then safetensors, lane 2 scenario then train_config.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"
seconds="${1:-60}"
build="${FUZZ_BUILD_DIR:-build-fuzz}"
jobs="${JOBS:-$(nproc)}"
modules=(core nn obs env)
fuzz_targets=(scenario train_config safetensors)

start=$SECONDS
bash test/fuzz/configure.sh "$build" ON
cmake --build "$build" -j "$jobs" --target "${modules[@]/#/coopnav_test_}" "${fuzz_targets[@]/#/coopnav_fuzz_}"
echo "[sanitized] build of the library, the ${modules[*]} tests and the fuzz targets: $((SECONDS - start)) s"

export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}"
logs="$build/sanitized-logs"
mkdir -p "$logs"

# run_tests M...: every test case of coopnav_test_M in one process; fails on a failed case, a
# sanitizer report (halt_on_error / abort_on_error end the process), a program that lists no test
# cases, or a run that covers fewer cases than the program lists.
run_tests() {
  local m prog listed ran rc t0 status=0
  for m in "$@"; do
    prog="$build/test/coopnav_test_$m"
    t0=$SECONDS
    listed=$("$prog" --list-tests 2>/dev/null | sed -n 's/^\([0-9][0-9]*\) test cases*$/\1/p' | tail -1)
    if [ -z "$listed" ] || [ "$listed" -eq 0 ]; then
      echo "[sanitized] $m: $prog lists no test cases (does it start?)" >&2
      status=1
      continue
    fi
    rc=0
    timeout 1200 "$prog" >"$logs/$m.log" 2>&1 || rc=$?
    ran=$(sed -n 's/.* in \([0-9][0-9]*\) test cases*)$/\1/p; s/^test cases: *\([0-9][0-9]*\) .*/\1/p' "$logs/$m.log" | tail -1)
    if [ $rc -ne 0 ] || [ "${ran:-0}" != "$listed" ]; then
      echo "[sanitized] $m: FAILED (exit $rc, $ran of $listed test cases ran; $logs/$m.log):" >&2
      tail -n 60 "$logs/$m.log" >&2
      status=1
    else
      echo "[sanitized] $m: $ran test cases passed under ASan + UBSan ($((SECONDS - t0)) s)"
    fi
  done
  return $status
}

start=$SECONDS
fuzz() { FUZZ_BUILD_DIR="$build" FUZZ_JOBS=1 FUZZ_SKIP_BUILD=1 bash test/fuzz/run_fuzzers.sh "$seconds" "$@"; }
status=0
if [ "$seconds" = 0 ]; then
  run_tests "${modules[@]}" || status=1
elif [ "$jobs" -ge 2 ]; then
  (
    s=0
    run_tests "${modules[@]}" || s=1
    fuzz safetensors || s=1
    exit $s
  ) &
  lane1=$!
  fuzz scenario train_config || status=1
  wait $lane1 || status=1
else
  run_tests "${modules[@]}" || status=1
  fuzz "${fuzz_targets[@]}" || status=1
fi
echo "[sanitized] ${modules[*]} tests under ASan + UBSan and ${seconds} s of fuzzing per target: $((SECONDS - start)) s, status $status"
exit $status
