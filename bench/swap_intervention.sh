#!/usr/bin/env bash
# Re-evaluates every finished trained cell of an experiment output directory with the
# local-optima intervention switched the other way from the cell's own evaluation (on -> off for
# the full framework, w/o demo and w/o MoE; off -> on for the others), on the cell's evaluation
# scenarios with its evaluation seed and episode count as the runner wrote them in the cell's
# spec.json. It separates what a policy learned from what the execution-level override adds
# (notebook/notebook.md, "Comparison and ablations").
#
#   bench/swap_intervention.sh OUT_DIR [EVAL_BIN] [EPISODES]
#
# OUT_DIR: a coopnav-experiment --out directory; EVAL_BIN: coopnav-eval (default
# build/apps/coopnav-eval); EPISODES: default the cell's own. Prints one TSV row per cell and scenario and
# writes each evaluation's JSON to OUT_DIR/swapped/.
set -euo pipefail

out=${1:?usage: swap_intervention.sh OUT_DIR [EVAL_BIN] [EPISODES]}
eval_bin=${2:-build/apps/coopnav-eval}
episodes_arg=${3:-}
[ -d "$out/cells" ] || { echo "swap_intervention.sh: $out/cells: no such directory" >&2; exit 2; }
[ -x "$eval_bin" ] || { echo "swap_intervention.sh: $eval_bin: not an executable" >&2; exit 2; }
mkdir -p "$out/swapped"

printf 'variant\tseed\tscenario\tintervention\teta\txi\tterminal_distance\n'
for cell in "$out"/cells/*/seed-*; do
  [ -f "$cell/DONE" ] && [ -f "$cell/run/config.json" ] && [ -f "$cell/spec.json" ] || continue
  variant=$(basename "$(dirname "$cell")")
  seed=${cell##*/seed-}
  # The cell's own setting is the run's eval.intervention; the swap flies the other one. The
  # evaluation seed, episodes and scenarios are the runner's, from spec.json.
  read -r own seed_eval episodes scenarios < <(python3 -c '
import json, sys
run = json.load(open(sys.argv[1])); spec = json.load(open(sys.argv[2]))["eval"]
print("on" if run["eval"]["intervention"] else "off", spec["seed"], spec["episodes"], " ".join(spec["scenarios"]))' \
    "$cell/run/config.json" "$cell/spec.json")
  episodes=${episodes_arg:-$episodes}
  swapped=$([ "$own" = on ] && echo off || echo on)
  for scenario in $scenarios; do
    json="$out/swapped/${variant}_seed-${seed}_${scenario}_intervention-${swapped}.json"
    "$eval_bin" --run "$cell/run" --scenario "$scenario" --episodes "$episodes" --seed "$seed_eval" \
      --intervention "$swapped" --json "$json" > /dev/null
    python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); print("\t".join(sys.argv[2:] + ["%.2f" % d["eta"], "%.2f" % d["xi"], "%.2f" % d["terminal_distance"]]))' \
      "$json" "$variant" "$seed" "$scenario" "$swapped"
  done
done
