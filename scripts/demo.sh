#!/usr/bin/env bash
# The main job of the README's first command: validate the built-in scenarios, train a team on
# maze_01 with data/configs/quick.json (about 4-5 minutes on 2 cores, docs/results.md), and evaluate it next to
# the scripted baselines. DEMO_EPISODES overrides the training budget.
set -euo pipefail
build_dir="${1:-build}"
bin="$build_dir/apps"
run="${DEMO_RUN:-runs/quick-demo}"
echo "== Built-in scenarios"
"$bin/coopnav-inspect" validate maze_01 maze_02 maze_03 maze_04 maze_05 maze_06 maze_07 maze_mix
echo
echo "== Training on maze_01 (data/configs/quick.json) -> $run"
rm -rf "$run"
"$bin/coopnav-train" --config data/configs/quick.json --out "$run" ${DEMO_EPISODES:+--episodes "$DEMO_EPISODES"}
echo
echo "== Evaluation on maze_01: 20 episodes over the pair variants, seed 100"
printf '%-28s %6s %6s %9s %6s %7s\n' policy eta xi dist_m spl interv
row() {  # row LABEL ARGS...
  local label="$1"
  shift
  "$bin/coopnav-eval" "$@" --scenario maze_01 --episodes 20 --seed 100 --json "$run/eval.json" >/dev/null
  python3 - "$label" "$run/eval.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[2]))
print(f"{sys.argv[1]:<28} {d['eta']:6.2f} {d['xi']:6.2f} {d['terminal_distance']:9.2f} {d['spl']:6.2f} {d['intervention_rate']:7.3f}")
PY
}
row "random"                    --policy random --intervention off
row "greedy"                    --policy greedy --intervention off
row "greedy + intervention"     --policy greedy --intervention on
row "trained now (quick.json)"  --run "$run"
row "shipped builtin policy"   --policy builtin
echo
echo "Per-episode log: $run/episodes.csv; events: $run/events.jsonl"
