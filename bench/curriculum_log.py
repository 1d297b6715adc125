#!/usr/bin/env python3
"""Tallies the retrospective checks of a training run by the condition that failed.

Every passed evaluation re-checks the mastered stages (events.jsonl, field "retrospective"); a
check fails on eta (eta < tau_eta), on xi (xi > tau_xi) or on both. The thresholds are read from
each stage's scenario file (curriculum.tau_eta / tau_xi, default 0.80 / 0.20, SPEC S11).
docs/results.md ("Full curriculum", item 17) quotes it.

  bench/retrospective_tally.py RUN_DIR...
"""
import json
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def thresholds(stage):
    path = stage if stage.endswith(".json") else os.path.join(ROOT, "data", "scenarios", stage + ".json")
    with open(path) as f:
        curriculum = json.load(f).get("curriculum", {})
    return curriculum.get("tau_eta", 0.80), curriculum.get("tau_xi", 0.20)


def main(runs):
    if not runs:
        sys.exit(__doc__)
    print("run\tchecks\tpassed\tfailed on xi only\ton eta only\ton both")
    for run in runs:
        # A run resumed before resumes trimmed events.jsonl may list an evaluation twice: the last
        # one at an (episode, stage) is the one the run's state continued from.
        passes = {}
        with open(os.path.join(run, "events.jsonl")) as f:
            for line in f:
                e = json.loads(line)
                if e.get("event") == "evaluation":
                    passes[(e["episode"], e["stage"])] = e
        counts = {"passed": 0, "xi": 0, "eta": 0, "both": 0}
        for e in passes.values():
            if e.get("passed"):
                for check in e.get("retrospective", []):
                    tau_eta, tau_xi = thresholds(check["stage"])
                    low_eta = check["eta"] < tau_eta - 1e-9
                    high_xi = check["xi"] > tau_xi + 1e-9
                    counts["both" if low_eta and high_xi else "eta" if low_eta else "xi" if high_xi else "passed"] += 1
        checks = sum(counts.values())
        print(f"{run}\t{checks}\t{counts['passed']}\t{counts['xi']}\t{counts['eta']}\t{counts['both']}")


if __name__ == "__main__":
    main(sys.argv[1:])
