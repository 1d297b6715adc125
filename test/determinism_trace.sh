#!/usr/bin/env bash
# Determinism across processes (docs/reliability.md, section 6): coopnav-train runs twice, in two
# separate processes, with the same config and seed, at rl.threads 1 and 2; the per-update
# parameter traces (train.trace_params -> param_trace.csv) must be identical, row by row, and the
# same across the two thread counts (test/data/configs/smoke_trace_t{1,2}.json).
#   test/determinism_trace.sh BUILD_APPS_DIR SOURCE_DIR
set -euo pipefail
apps="$1"
src="$2"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
for threads in 1 2; do
  for run in a b; do
    "$apps/coopnav-train" --config "$src/test/data/configs/smoke_trace_t$threads.json" --out "$work/$run$threads" --episodes 1 >/dev/null
  done
done
rows=$(($(wc -l < "$work/a1/param_trace.csv") - 1))
if [ "$rows" -lt 4 ]; then echo "determinism_trace: only $rows updates traced"; exit 1; fi
for f in b1 a2 b2; do
  if ! cmp -s "$work/a1/param_trace.csv" "$work/$f/param_trace.csv"; then
    echo "determinism_trace: $f differs from a1:"
    diff "$work/a1/param_trace.csv" "$work/$f/param_trace.csv" | head -5
    exit 1
  fi
done
echo "determinism_trace: $rows updates, identical hashes in 4 processes (threads 1 and 2)"
