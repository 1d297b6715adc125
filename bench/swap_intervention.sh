#!/usr/bin/env bash
# Re-evaluates every finished trained cell of an experiment output directory with the
# local-optima intervention switched the other way from the cell's own evaluation (on -> off for
# the full framework, w/o demo and w/o MoE; off -> on for the others), with the runner's
# evaluation seed (seed * 7919 + 1) and episode count. It separates what a policy learned from
# what the execution-level override adds (docs/results.md, "Comparison and ablations").
#
#   bench/swap_intervention.sh OUT_DIR [EVAL_BIN] [EPISODES]
#
# OUT_DIR: a coopnav-experiment --out directory; EVAL_BIN: coopnav-eval (default
# build/apps/coopnav-eval); EPISODES: default 20. Prints one TSV row per cell and scenario and
# writes each evaluation's JSON to OUT_DIR/swapped/.
set -euo pipefail

out=${1:?usage: swap_intervention.sh OUT_DIR [EVAL_BIN] [EPISODES]}
eval_bin=${2:-build/apps/coopnav-eval}
episodes=${3:-20}
[ -d "$out/cells" ] || { echo "swap_intervention.sh: $out/cells: no such directory" >&2; exit 2; }
[ -x "$eval_bin" ] || { echo "swap_intervention.sh: $eval_bin: not an executable" >&2; exit 2; }
mkdir -p "$out/swapped"

printf 'variant\tseed\tscenario\tintervention\teta\txi\tterminal_distance\n'
for cell in "$out"/cells/*/seed-*; do
  [ -f "$cell/DONE" ] && [ -f "$cell/run/config.json" ] || continue
  variant=$(basename "$(dirname "$cell")")
  seed=${cell##*/seed-}
  # The cell's own setting is the run's eval.intervention; the swap flies the other one.
  own=$(python3 -c 'import json,sys; c=json.load(open(sys.argv[1])); print("on" if c["eval"]["intervention"] else "off")' \
        "$cell/run/config.json")
  swapped=$([ "$own" = on ] && echo off || echo on)
  scenarios=$(python3 -c 'import json,sys; print(" ".join(e["scenario"] for e in json.load(open(sys.argv[1]))["evaluations"]))' \
              "$cell/result.json")
  for scenario in $scenarios; do
    json="$out/swapped/${variant}_seed-${seed}_${scenario}_intervention-${swapped}.json"
    "$eval_bin" --run "$cell/run" --scenario "$scenario" --episodes "$episodes" --seed $((seed * 7919 + 1)) \
      --intervention "$swapped" --json "$json" > /dev/null
    python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); print("\t".join(sys.argv[2:] + ["%.2f" % d["eta"], "%.2f" % d["xi"], "%.2f" % d["terminal_distance"]]))' \
      "$json" "$variant" "$seed" "$scenario" "$swapped"
  done
done
