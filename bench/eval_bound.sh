#!/usr/bin/env bash
# The evaluation's bound at the scenario limits (docs/task.md, "Metrics"): 20 episodes of
# coopnav-eval on the largest scenarios the limits allow (bench/worst_case_scenarios.py: a 1 km
# arena, 64 agents x 256 pairs, without obstacles and with 4096 static + 4096 moving ones) take at
# most LIMIT seconds of CPU time (user + sys, default 60), with and without the safety filter.
# CPU time rather than wall time: on the shared 2-core machine the wall time depends on the other
# jobs; alone on a core the two agree within a second or two.
#   bash bench/eval_bound.sh BUILD_APPS_DIR [LIMIT]
set -euo pipefail
apps="$1"
limit="${2:-60}"
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
fail=0
for kind in "agents 64 256" "full 64 256 4096 4096"; do
  # shellcheck disable=SC2086
  python3 "$here/worst_case_scenarios.py" $kind >"$tmp/s.json"
  for safety in off on; do
    /usr/bin/time -f "%e %U %S %M" -o "$tmp/time" "$apps/coopnav-eval" --policy greedy --safety "$safety" \
      --scenario "$tmp/s.json" --episodes 20 --seed 100 --json "$tmp/e.json" >/dev/null
    read -r wall user sys kb <"$tmp/time"
    cpu=$(python3 -c "print(f'{$user + $sys:.1f}')")
    verdict=ok
    python3 -c "import sys; sys.exit(0 if $user + $sys <= $limit else 1)" || { verdict="FAIL (over $limit s)"; fail=1; }
    echo "$kind, safety $safety: $cpu s CPU, $wall s wall, $((kb / 1024)) MB: $verdict"
  done
done
exit "$fail"
