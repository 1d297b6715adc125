#!/usr/bin/env bash
# The main job of the README's first command: validate the built-in scenarios, train a team from
# scratch on maze_01 for 250 episodes with data/configs/demo.json (quick.json stopped early; its
# measured time is in the README's Quick start), evaluate it next to the scripted baselines, then
# fly the shipped team (data/policies/builtin, trained through the full curriculum with the safety
# filter) beside it on the unseen maze_mix. DEMO_CONFIG chooses another config
# (data/configs/quick.json trains until maze_01's dual condition holds, about 6 minutes),
# DEMO_EPISODES overrides the budget.
set -euo pipefail
build_dir="${1:-build}"
bin="$build_dir/apps"
run="${DEMO_RUN:-runs/quick-demo}"
config="${DEMO_CONFIG:-data/configs/demo.json}"
echo "== Built-in scenarios"
"$bin/coopnav-inspect" validate maze_01 maze_02 maze_03 maze_04 maze_05 maze_06 maze_07 maze_mix
echo
echo "== Training on maze_01 from scratch ($config) -> $run"
rm -rf "$run"
"$bin/coopnav-train" --config "$config" --out "$run" ${DEMO_EPISODES:+--episodes "$DEMO_EPISODES"}
# The row's label says how far this team trained (the budget, or the episode it passed at).
episodes="$(python3 -c 'import json, sys; print([e for e in map(json.loads, open(sys.argv[1])) if e["event"] == "end"][-1]["episode"])' "$run/events.jsonl")"
label="trained now, $episodes episodes"
echo
row() {  # row SCENARIO LABEL ARGS...
  local scenario="$1" label="$2"
  shift 2
  "$bin/coopnav-eval" "$@" --scenario "$scenario" --episodes 20 --seed 100 --json "$run/eval.json" >/dev/null
  python3 - "$label" "$run/eval.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[2]))
print(f"{sys.argv[1]:<34} {d['eta']:6.2f} {d['xi']:6.2f} {d['terminal_distance']:9.2f} {d['spl']:6.2f} {d['intervention_rate']:7.3f} {d['safety']['rate']:7.3f}")
PY
}
header() { printf '%-34s %6s %6s %9s %6s %7s %7s\n' policy eta xi dist_m spl interv safety; }
echo "== Evaluation on maze_01: 20 episodes over the pair variants, seed 100"
header
row maze_01 "random"                          --policy random --intervention off
row maze_01 "greedy"                          --policy greedy --intervention off
row maze_01 "greedy + intervention"           --policy greedy --intervention on
row maze_01 "greedy + intervention + filter"  --policy greedy --intervention on --safety on
row maze_01 "$label"                          --run "$run"
row maze_01 "shipped builtin team"            --policy builtin
echo
echo "== Zero-shot on maze_mix (unseen: dead ends, narrow door, moving boxes), seed 100"
header
row maze_mix "greedy + intervention + filter" --policy greedy --intervention on --safety on
row maze_mix "$label"                         --run "$run"
row maze_mix "shipped builtin team"           --policy builtin
echo
echo "Per-episode log: $run/episodes.csv; events: $run/events.jsonl"
