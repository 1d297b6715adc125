#!/usr/bin/env python3
"""Alternating rounds of one coopnav-bench suite with two builds, and their medians.

The comparisons in docs/performance.md are made this way: build A, build B, A, B, ... (so a busy
host slows both alike), each round's load average noted, then per metric the median of each
build's rounds and the median and range of the per-round ratios A / B.

Usage:
  python3 bench/ab_rounds.py REF_APPS NEW_APPS --suite nn --rounds 9 [--metric actor_infer_us]
      [--repeats 7] [--ref-env COOPNAV_ISA=x86-64-v3] [--new-env COOPNAV_ISA=x86-64-v3] [--json F]

REF_APPS and NEW_APPS are the apps/ directories of two builds (a reference build of a commit:
git worktree add ../ref SHA && cmake -S ../ref -B ../ref/build -G Ninja -DCMAKE_BUILD_TYPE=Release
&& ninja -C ../ref/build, then ../ref/build/apps). Without --metric every numeric figure of the
suite's JSON is listed.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile


def leaves(x, prefix=""):
    """Every numeric leaf of a JSON value, by its dotted path."""
    if isinstance(x, dict):
        for k, v in x.items():
            yield from leaves(v, f"{prefix}.{k}" if prefix else k)
    elif isinstance(x, (int, float)) and not isinstance(x, bool):
        yield prefix, float(x)


def run(apps, suite, repeats, env_pairs):
    env = dict(os.environ)
    for pair in env_pairs:
        key, _, value = pair.partition("=")
        env[key] = value
    with tempfile.NamedTemporaryFile(suffix=".json") as f:
        cmd = [os.path.join(apps, "coopnav-bench"), suite, "--json", f.name]
        if repeats:
            cmd += ["--repeats", str(repeats)]
        subprocess.run(cmd, env=env, check=True, stdout=subprocess.DEVNULL)
        return dict(leaves(json.load(open(f.name))))


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("ref_apps")
    p.add_argument("new_apps")
    p.add_argument("--suite", required=True, choices=["env", "nn", "update", "train"])
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--repeats", type=int, default=0, help="coopnav-bench --repeats (0: its default)")
    p.add_argument("--metric", action="append", default=[], help="a key (the last part of its path) to report")
    p.add_argument("--ref-env", action="append", default=[], help="KEY=VALUE for the reference build's runs")
    p.add_argument("--new-env", action="append", default=[], help="KEY=VALUE for the new build's runs")
    p.add_argument("--json", help="write every round's figures here")
    a = p.parse_args()

    rounds = []
    for r in range(a.rounds):
        load = os.getloadavg()[0]
        ref = run(a.ref_apps, a.suite, a.repeats, a.ref_env)
        new = run(a.new_apps, a.suite, a.repeats, a.new_env)
        rounds.append({"load": load, "ref": ref, "new": new})
        print(f"round {r + 1}/{a.rounds}: load {load:.2f}", file=sys.stderr)

    keys = [k for k in rounds[0]["ref"] if k in rounds[0]["new"]]
    if a.metric:
        keys = [k for k in keys if k.split(".")[-1] in a.metric or k in a.metric]
    loads = [x["load"] for x in rounds]
    print(f"{a.rounds} alternating rounds of coopnav-bench {a.suite}, load {min(loads):.2f}-{max(loads):.2f}")
    print(f"{'metric':48s} {'ref median':>12s} {'new median':>12s} {'ref/new':>8s} {'range':>14s}")
    for k in keys:
        ref = [x["ref"][k] for x in rounds]
        new = [x["new"][k] for x in rounds]
        ratios = [r / n for r, n in zip(ref, new) if n != 0]
        span = f"[{min(ratios):.2f}, {max(ratios):.2f}]" if ratios else "-"
        ratio = f"{statistics.median(ratios):.2f}" if ratios else "-"
        print(f"{k:48s} {statistics.median(ref):12.4g} {statistics.median(new):12.4g} {ratio:>8s} {span:>14s}")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rounds, f, indent=1)


if __name__ == "__main__":
    main()
