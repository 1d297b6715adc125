#!/usr/bin/env bash
# Bit-for-bit comparison of two builds' training runs (docs/performance.md, "ISA dispatch"): the
# same short runs with each build's coopnav-train, compared with cmp.
#   1. data/configs/quick.json --seed 1 --episodes 30: policy.safetensors, every checkpoint file,
#      events.jsonl and episodes.csv without their wall-clock fields;
#   2. test/data/configs/smoke.json with train.trace_params at rl.threads 1 and 2 (the runs of
#      test/determinism_trace.sh): param_trace.csv, a hash of every learner tensor after each update.
# The NEW build runs with COOPNAV_ISA=${NEW_ISA:-x86-64-v3} (its forced-portable kernels), the
# REFERENCE build with the environment as it is (an older build has no dispatch).
#   bench/cross_build_identity.sh REFERENCE_APPS_DIR NEW_APPS_DIR [WORK_DIR]
# Exit status 0 when every file is identical. About 3 minutes on 2 cores.
set -euo pipefail
ref="$1"
new="$2"
work="${3:-$(mktemp -d)}"
src="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
isa="${NEW_ISA:-x86-64-v3}"
mkdir -p "$work"
status=0
same() {  # same LABEL FILE_A FILE_B
  if cmp -s "$2" "$3"; then echo "identical: $1"; else echo "DIFFERENT: $1"; status=1; fi
}
no_seconds_events() { sed -E 's/"seconds":[0-9.e+-]+//' "$1"; }
no_seconds_csv() { sed -E 's/,[^,]*$//' "$1"; }  # the last column of episodes.csv is seconds

for side in ref new; do
  apps=$ref; envs=()
  if [ $side = new ]; then apps=$new; envs=(COOPNAV_ISA="$isa"); fi
  rm -rf "$work/quick-$side"
  env "${envs[@]}" "$apps/coopnav-train" --config "$src/data/configs/quick.json" --seed 1 --episodes 30 \
    --out "$work/quick-$side" > "$work/quick-$side.log" 2>&1
  for threads in 1 2; do
    python3 - "$src/test/data/configs/smoke.json" "$work/smoke-t$threads.json" "$threads" <<'PY'
import json, sys
c = json.load(open(sys.argv[1]))
c["rl"]["threads"] = int(sys.argv[3])
c.setdefault("train", {})["trace_params"] = True
json.dump(c, open(sys.argv[2], "w"))
PY
    rm -rf "$work/smoke-t$threads-$side"
    env "${envs[@]}" "$apps/coopnav-train" --config "$work/smoke-t$threads.json" --episodes 3 \
      --out "$work/smoke-t$threads-$side" > /dev/null
  done
done

q="$work/quick"
same "quick.json policy.safetensors" "$q-ref/policy.safetensors" "$q-new/policy.safetensors"
for f in $(cd "$q-ref" && ls checkpoint-*/*); do same "quick.json $f" "$q-ref/$f" "$q-new/$f"; done
same "quick.json events.jsonl (without seconds)" <(no_seconds_events "$q-ref/events.jsonl") <(no_seconds_events "$q-new/events.jsonl")
same "quick.json episodes.csv (without seconds, $(($(wc -l < "$q-ref/episodes.csv") - 1)) episodes)" \
  <(no_seconds_csv "$q-ref/episodes.csv") <(no_seconds_csv "$q-new/episodes.csv")
for threads in 1 2; do
  s="$work/smoke-t$threads"
  same "smoke.json rl.threads $threads param_trace.csv ($(($(wc -l < "$s-ref/param_trace.csv") - 1)) updates)" \
    "$s-ref/param_trace.csv" "$s-new/param_trace.csv"
done
echo "new build on COOPNAV_ISA=$isa; outputs in $work"
exit $status
