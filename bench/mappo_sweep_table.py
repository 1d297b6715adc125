#!/usr/bin/env python3
"""The recurrent MAPPO sweep's table (docs/mappo.md, "Sweep") from the cells of
coopnav-experiment --plan data/experiments/mappo_sweep.json --out OUT.

    python3 bench/mappo_sweep_table.py [OUT]      (default runs/mappo_sweep)

Per point and seed: the final evaluation (20 deterministic episodes on maze_05), the mean of the
last five training evaluations (episodes 1100-1500, every 100 episodes) and the best one. The
choice rule: the highest mean eta of the last five evaluations over the seeds run, then the lower
mean xi.
"""
import collections
import glob
import json
import os
import sys

root = sys.argv[1] if len(sys.argv) > 1 else "runs/mappo_sweep"
here = os.path.dirname(os.path.abspath(__file__))
plan = json.load(open(os.path.join(here, "..", "data", "experiments", "mappo_sweep.json")))
labels = collections.OrderedDict((v["name"], v["label"]) for v in plan["variants"])
score = {}
print("| point | seed | final evaluation eta / xi | last 5 evaluations: mean eta / mean xi | best evaluation eta (episode) | training s |")
print("|---|---|---|---|---|---|")
for name, label in labels.items():
    for cell in sorted(glob.glob(f"{root}/cells/{name}/seed-*")):
        if not os.path.exists(cell + "/result.json"):
            continue
        seed = cell.rsplit("-", 1)[1]
        evals = [json.loads(line) for line in open(cell + "/run/events.jsonl") if '"evaluation"' in line]
        result = json.load(open(cell + "/result.json"))
        final = result["evaluations"][0]
        last = evals[-5:]
        eta = sum(e["eta"] for e in last) / len(last)
        xi = sum(e["xi"] for e in last) / len(last)
        score.setdefault(name, []).append((eta, xi))
        best = max(evals, key=lambda e: e["eta"])
        best_text = f"{best['eta']:.2f} ({best['episode']})" if best["eta"] > 0 else "0.00 throughout"
        print(f"| {label} | {seed} | {final['eta']:.2f} / {final['xi']:.2f} | {eta:.2f} / {xi:.2f} | {best_text} | "
              f"{result['train']['seconds']:.0f} |")
print()
ranked = sorted(score.items(), key=lambda kv: (-sum(e for e, _ in kv[1]) / len(kv[1]), sum(x for _, x in kv[1]) / len(kv[1])))
for name, s in ranked:
    n = len(s)
    print(f"{name}: {n} seed(s), mean eta {sum(e for e, _ in s) / n:.3f}, mean xi {sum(x for _, x in s) / n:.3f}")
