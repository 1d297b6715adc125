#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, ASan+UBSan, library instrumented too) and runs each for
# SECONDS, niced, one at a time. Seeds: data/scenarios, test/data/bad_scenarios, data/configs,
# test/data/bad_configs, test/data/bad_safetensors, test/fuzz/seeds/safetensors and the
# regression inputs in test/fuzz/regressions/<target>/ (every crash found so far).
#   test/fuzz/run_fuzzers.sh [SECONDS=60] [TARGET...]     TARGET: scenario train_config safetensors
# Environment: FUZZ_BUILD_DIR (default build-fuzz), FUZZ_WORK (default $FUZZ_BUILD_DIR/fuzz-work).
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

nice -n 19 cmake -S . -B "$build" -G Ninja -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCOOPNAV_FUZZ=ON -DCOOPNAV_SANITIZE=address,undefined -DCOOPNAV_BUILD_TESTS=OFF -DCOOPNAV_BUILD_APPS=OFF \
  -DCOOPNAV_BUILD_EXAMPLES=OFF >/dev/null || exit 2
nice -n 19 cmake --build "$build" -j 2 || exit 2

export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:allocator_may_return_null=0}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}"
status=0
for t in "${targets[@]}"; do
  case "$t" in
    scenario) seeds=(data/scenarios test/data/bad_scenarios) ;;
    train_config) seeds=(data/configs test/data/configs test/data/bad_configs) ;;
    safetensors) seeds=(test/fuzz/seeds/safetensors test/data/bad_safetensors) ;;
    *) echo "unknown target $t" >&2; exit 2 ;;
  esac
  [ -d "test/fuzz/regressions/$t" ] && seeds+=("test/fuzz/regressions/$t")
  mkdir -p "$work/$t/corpus"
  log="$work/$t/fuzz.log"
  echo "[fuzz] $t: ${seconds}s (log $log)"
  # -timeout: one input taking longer than 10 s counts as a hang; -rss_limit_mb bounds memory.
  (cd "$work/$t" && nice -n 19 "$here/$build/test/fuzz/coopnav_fuzz_$t" -max_total_time="$seconds" \
     -timeout=10 -rss_limit_mb=2048 -max_len=65536 -print_final_stats=1 corpus "${seeds[@]/#/$here/}") >"$log" 2>&1
  rc=$?
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1)
  crashes=$(ls "$work/$t" | grep -c -E '^(crash|timeout|oom|leak)-' || true)
  echo "[fuzz] $t: rc=$rc executions=${execs:-?} crashes=$crashes corpus=$(ls "$work/$t/corpus" | wc -l)"
  [ $rc -eq 0 ] || status=1
done
exit $status
