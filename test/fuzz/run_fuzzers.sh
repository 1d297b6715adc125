#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, ASan+UBSan, library instrumented too) and runs each for
# SECONDS, niced, one at a time (FUZZ_JOBS at once). Seeds: data/scenarios, test/data/bad_scenarios, data/configs,
# test/data/bad_configs, test/data/bad_safetensors, test/fuzz/seeds/safetensors and the
# regression inputs in test/fuzz/regressions/<target>/ (every crash found so far).
#   test/fuzz/run_fuzzers.sh [SECONDS=60] [TARGET...]     TARGET: scenario train_config safetensors
# Environment: FUZZ_BUILD_DIR (default build-fuzz), FUZZ_WORK (default $FUZZ_BUILD_DIR/fuzz-work),
# FUZZ_JOBS (targets fuzzed at once, default 1; the CI step uses one per core), FUZZ_NICE
# (niceness of the build and the fuzzers, default 19), FUZZ_BUILD_JOBS (default 2), FUZZ_SKIP_BUILD
# (1: the targets are built already; neither configure nor build).
# A crash leaves the input as $FUZZ_WORK/<target>/crash-*; the script exits 1 if any target crashed.
set -uo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$here"
seconds="${1:-60}"
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(scenario train_config safetensors)
build="${FUZZ_BUILD_DIR:-build-fuzz}"
work="${FUZZ_WORK:-$build/fuzz-work}"
jobs="${FUZZ_JOBS:-1}"
nice="${FUZZ_NICE:-19}"
# Seed directories of a target (an unknown target is an error).
seeds_of() {
  case "$1" in
    scenario) echo data/scenarios test/data/bad_scenarios ;;
    train_config) echo data/configs test/data/configs test/data/bad_configs ;;
    safetensors) echo test/fuzz/seeds/safetensors test/data/bad_safetensors ;;
    *) return 1 ;;
  esac
}
for t in "${targets[@]}"; do
  seeds_of "$t" >/dev/null || { echo "unknown target $t" >&2; exit 2; }
done

start=$SECONDS
if [ "${FUZZ_SKIP_BUILD:-0}" = 1 ]; then
  # The caller built the targets (test/ci_sanitized.sh, which runs two copies of this script at
  # once: two concurrent configures of one build directory would race).
  for t in "${targets[@]}"; do
    [ -x "$build/test/fuzz/coopnav_fuzz_$t" ] || { echo "[fuzz] FUZZ_SKIP_BUILD=1 but $build/test/fuzz/coopnav_fuzz_$t is not built" >&2; exit 2; }
  done
else
  # Keeps the unit test programs defined if the build directory has them (test/ci_sanitized.sh), so
  # the two scripts never reconfigure each other's build; only the fuzz targets are built here.
  tests=$(grep -s '^COOPNAV_BUILD_TESTS:BOOL=' "$build/CMakeCache.txt" | cut -d= -f2 || true)
  nice -n "$nice" bash test/fuzz/configure.sh "$build" "${tests:-OFF}" || exit 2
  nice -n "$nice" cmake --build "$build" -j "${FUZZ_BUILD_JOBS:-2}" \
    --target coopnav_fuzz_scenario coopnav_fuzz_train_config coopnav_fuzz_safetensors || exit 2
  echo "[fuzz] build: $((SECONDS - start)) s"
fi

export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:allocator_may_return_null=0}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}"

# Fuzzes one target for $seconds and prints one summary line; the exit status is libFuzzer's.
fuzz_one() {
  local t="$1" seeds
  read -r -a seeds <<<"$(seeds_of "$t")"
  [ -d "test/fuzz/regressions/$t" ] && seeds+=("test/fuzz/regressions/$t")
  mkdir -p "$work/$t/corpus"
  local log="$work/$t/fuzz.log"
  echo "[fuzz] $t: ${seconds}s (log $log)"
  # -timeout: one input taking longer than 10 s counts as a hang; -rss_limit_mb bounds memory.
  (cd "$work/$t" && nice -n "$nice" "$here/$build/test/fuzz/coopnav_fuzz_$t" -max_total_time="$seconds" \
     -timeout=10 -rss_limit_mb=2048 -max_len=65536 -print_final_stats=1 corpus "${seeds[@]/#/$here/}") >"$log" 2>&1
  local rc=$?
  local execs crashes
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1)
  crashes=$(ls "$work/$t" | grep -c -E '^(crash|timeout|oom|leak)-' || true)
  echo "[fuzz] $t: rc=$rc executions=${execs:-?} crashes=$crashes corpus=$(ls "$work/$t/corpus" | wc -l)"
  [ $rc -eq 0 ] && [ "$crashes" -eq 0 ]
}

status=0
pids=()
for t in "${targets[@]}"; do
  fuzz_one "$t" &
  pids+=($!)
  if [ ${#pids[@]} -ge "$jobs" ]; then
    wait "${pids[0]}" || status=1
    pids=("${pids[@]:1}")
  fi
done
for p in "${pids[@]}"; do wait "$p" || status=1; done
exit $status
