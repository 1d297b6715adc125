#!/usr/bin/env bash
# Sanitizer runs, niced, at most 2 jobs:
#   1. the whole test suite (ctest) built with -DCOOPNAV_SANITIZE=address,undefined (gcc) in build-asan;
#   2. coopnav_test_rl (the threaded MASAC update, rl.threads = 2) and coopnav_test_train (trainer
#      runs at rl.threads = 2: resume equivalence, parameter traces) built with
#      -DCOOPNAV_SANITIZE=thread in build-tsan.
#   test/sanitizers.sh [asan|tsan|all]        (default all)
# Environment: JOBS (default 2), ASAN_BUILD_DIR (build-asan), TSAN_BUILD_DIR (build-tsan).
# Any sanitizer report fails the run (halt_on_error / exitcode), and the script exits non-zero.
set -uo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"
mode="${1:-all}"
jobs="${JOBS:-2}"
status=0
stamp() { date +%s; }

if [ "$mode" = all ] || [ "$mode" = asan ]; then
  b="${ASAN_BUILD_DIR:-build-asan}"
  t0=$(stamp)
  nice -n 19 cmake -S . -B "$b" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCOOPNAV_SANITIZE=address,undefined >/dev/null || exit 2
  nice -n 19 cmake --build "$b" -j "$jobs" || exit 2
  t1=$(stamp)
  # Leak checking on; UBSan findings are fatal so ctest sees them.
  ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1}" \
  UBSAN_OPTIONS="${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}" \
    nice -n 19 ctest --test-dir "$b" --output-on-failure -j "$jobs" || status=1
  t2=$(stamp)
  echo "[sanitizers] asan+ubsan: build $((t1 - t0)) s, ctest $((t2 - t1)) s, status $status"
fi

if [ "$mode" = all ] || [ "$mode" = tsan ]; then
  b="${TSAN_BUILD_DIR:-build-tsan}"
  t0=$(stamp)
  nice -n 19 cmake -S . -B "$b" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCOOPNAV_SANITIZE=thread \
    -DCOOPNAV_BUILD_APPS=OFF -DCOOPNAV_BUILD_EXAMPLES=OFF >/dev/null || exit 2
  nice -n 19 cmake --build "$b" -j "$jobs" --target coopnav_test_rl coopnav_test_train || exit 2
  t1=$(stamp)
  for prog in coopnav_test_rl coopnav_test_train; do
    TSAN_OPTIONS="${TSAN_OPTIONS:-halt_on_error=1:second_deadlock_stack=1}" \
      nice -n 19 "$b/test/$prog" || status=1
  done
  t2=$(stamp)
  echo "[sanitizers] tsan coopnav_test_rl + coopnav_test_train: build $((t1 - t0)) s, run $((t2 - t1)) s, status $status"
fi
exit $status
