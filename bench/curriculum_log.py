#!/usr/bin/env python3
"""Reads a training run's curriculum log (events.jsonl, episodes.csv) into the figures that
notebook/notebook.md ("Full curriculum") quotes.

  bench/curriculum_log.py passes RUN_DIR              every passed evaluation: episode, environment
                                                      steps, training seconds, eta / xi, the
                                                      retrospective results and reinstated stages
  bench/curriculum_log.py stage RUN_DIR STAGE [UNTIL] the evaluations of one stage (up to episode
                                                      UNTIL): how many, how many met tau_eta and
                                                      tau_xi, median eta / xi, passes
  bench/curriculum_log.py retrospective RUN_DIR...    every retrospective check, tallied by the
                                                      condition that failed (eta, xi or both)

Thresholds are read from each stage's scenario file (curriculum.tau_eta / tau_xi, default 0.80 /
0.20, SPEC S11). A run resumed before resumes trimmed events.jsonl may list an evaluation twice;
the last one at an (episode, stage) is the one the run's state continued from.
"""
import csv
import json
import os
import statistics
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EPS = 1e-9


def thresholds(stage):
    path = stage if stage.endswith(".json") else os.path.join(ROOT, "data", "scenarios", stage + ".json")
    with open(path) as f:
        curriculum = json.load(f).get("curriculum", {})
    return curriculum.get("tau_eta", 0.80), curriculum.get("tau_xi", 0.20)


def evaluations(run):
    """The run's evaluation events in order, one per (episode, stage)."""
    latest = {}
    with open(os.path.join(run, "events.jsonl")) as f:
        for line in f:
            e = json.loads(line)
            if e.get("event") == "evaluation":
                latest[(e["episode"], e["stage"])] = e
    return sorted(latest.values(), key=lambda e: e["episode"])


def passes(run):
    with open(os.path.join(run, "episodes.csv")) as f:
        seconds = {int(r["episode"]): float(r["seconds"]) for r in csv.DictReader(f)}
    print("episode\tenv_steps\tseconds\tstage\teta / xi\tretrospective (eta / xi)\treinstated")
    for e in evaluations(run):
        if not e.get("passed"):
            continue
        retro = ", ".join(f"{c['stage']}: {c['eta']:.2f} / {c['xi']:.2f}" for c in e.get("retrospective", []))
        print(f"{e['episode']}\t{e['env_steps']}\t{seconds.get(e['episode'], float('nan')):.0f}\t{e['stage']}\t"
              f"{e['eta']:.2f} / {e['xi']:.2f}\t{retro or '-'}\t{', '.join(e.get('reinstated', [])) or '-'}")


def stage(run, name, until=None):
    tau_eta, tau_xi = thresholds(name)
    evs = [e for e in evaluations(run) if e["stage"] == name and (until is None or e["episode"] <= until)]
    if not evs:
        print(f"{run}\t{name}\tno evaluations")
        return
    eta, xi = [e["eta"] for e in evs], [e["xi"] for e in evs]
    print(f"{run}\t{name}\tevaluations {len(evs)}\teta >= {tau_eta:.2f} in {sum(x >= tau_eta - EPS for x in eta)}\t"
          f"xi <= {tau_xi:.2f} in {sum(x <= tau_xi + EPS for x in xi)}\t"
          f"median {statistics.median(eta):.3f} / {statistics.median(xi):.3f}\t"
          f"passed at {[e['episode'] for e in evs if e.get('passed')]}")


def retrospective(runs):
    print("run\tchecks\tpassed\tfailed on xi only\ton eta only\ton both")
    for run in runs:
        counts = {"passed": 0, "xi": 0, "eta": 0, "both": 0}
        for e in evaluations(run):
            for check in e.get("retrospective", []) if e.get("passed") else []:
                tau_eta, tau_xi = thresholds(check["stage"])
                low_eta = check["eta"] < tau_eta - EPS
                high_xi = check["xi"] > tau_xi + EPS
                counts["both" if low_eta and high_xi else "eta" if low_eta else "xi" if high_xi else "passed"] += 1
        print(f"{run}\t{sum(counts.values())}\t{counts['passed']}\t{counts['xi']}\t{counts['eta']}\t{counts['both']}")


def main(argv):
    if len(argv) >= 2 and argv[0] == "passes":
        passes(argv[1])
    elif len(argv) in (3, 4) and argv[0] == "stage":
        stage(argv[1], argv[2], int(argv[3]) if len(argv) == 4 else None)
    elif len(argv) >= 2 and argv[0] == "retrospective":
        retrospective(argv[1:])
    else:
        sys.exit(__doc__)


if __name__ == "__main__":
    main(sys.argv[1:])
