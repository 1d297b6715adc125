#!/usr/bin/env python3
"""Evaluates one team on every built-in maze under the evaluation protocols of docs/results.md and
prints a markdown table beside the paper's values (paper Table "Evaluation results").

  bench/eval_table.py BUILD_APPS_DIR --team=TEAM [--protocols off,on] [--safety default|on|off]
                      [--episodes 20] [--seed 100] [--scenarios maze_01,...] [--heldout]
                      [--heldout-seeds 1001-1020] [--task T.json] [--json OUT.json]

TEAM is what coopnav-eval takes as its policy flag: "--policy builtin", "--run runs/S-s1",
"--checkpoint runs/S-s1/passes/maze_07-episode-N.safetensors", or "greedy+intervention" and
"greedy+intervention+safety" for the scripted baselines. Protocol "off" evaluates with
data/configs/eval/noise_off.json (no start jitter, command or LiDAR noise: deterministic on the
static mazes, comparable with every earlier measurement), "on" with noise_on.json (20 distinct
flights per maze). "--safety off" reports a filter-trained team's own xi without the filter.
--scenarios takes any coopnav-eval scenario, pools included (--heldout adds the four held-out
generated pools generated:<type>:1001-1020, never used by a training config: 20 episodes = 20
different mazes; --heldout-seeds picks another range). --task passes coopnav-eval's --task (fields
of the team's task sections to change). The last line is the mean eta over maze_01..07 and the
held-out pools (maze_mix excluded): the rule docs/results.md uses to choose the shipped team.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

PAPER = {  # eta, xi (paper Table "Evaluation results")
    "maze_01": (0.95, 0.05), "maze_02": (1.00, 0.00), "maze_03": (0.90, 0.15), "maze_04": (0.80, 0.40),
    "maze_05": (0.80, 0.05), "maze_06": (1.00, 0.00), "maze_07": (0.80, 0.20), "maze_mix": (0.75, 0.10),
}
HERE = os.path.dirname(os.path.abspath(__file__))
NOISE = {p: os.path.join(HERE, "..", "data", "configs", "eval", f"noise_{p}.json") for p in ("off", "on")}


def team_args(team):
    if team == "greedy+intervention":
        return ["--policy", "greedy", "--intervention", "on"]
    if team == "greedy+intervention+safety":
        return ["--policy", "greedy", "--intervention", "on", "--safety", "on"]
    return team.split()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("apps")
    ap.add_argument("--team", required=True, help='e.g. --team="--run runs/S-s1"')
    ap.add_argument("--protocols", default="off,on")
    ap.add_argument("--safety", default="default", choices=["default", "on", "off"])
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--seed", type=int, default=100)
    ap.add_argument("--scenarios", default=",".join(PAPER))
    ap.add_argument("--heldout", action="store_true", help="also the held-out pools generated:<type>:1001-1020")
    ap.add_argument("--heldout-seeds", default="1001-1020", help="seed range of the --heldout pools")
    ap.add_argument("--task", help="coopnav-eval --task FILE")
    ap.add_argument("--json")
    a = ap.parse_args()
    if a.heldout:
        a.scenarios += "," + ",".join(f"generated:{t}:{a.heldout_seeds}"
                                      for t in ("basic", "local_optima", "dynamic", "test"))
    team = a.team
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        for protocol in a.protocols.split(","):
            for m in a.scenarios.split(","):
                path = os.path.join(tmp, "e.json")
                cmd = [os.path.join(a.apps, "coopnav-eval"), *team_args(team), "--scenario", m, "--episodes",
                       str(a.episodes), "--seed", str(a.seed), "--sim", NOISE[protocol], "--json", path]
                if a.safety != "default":
                    cmd += ["--safety", a.safety]
                if a.task:
                    cmd += ["--task", a.task]
                subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
                d = json.load(open(path))
                out[f"{protocol}/{m}"] = {k: d[k] for k in ("eta", "xi", "spl", "arrival_gap", "terminal_distance",
                                                             "intervention_rate", "safety", "xi_by_type")}
    protocols = a.protocols.split(",")
    print(f"`{team}`" + (f", safety {a.safety}" if a.safety != "default" else "") +
          (f", task {a.task}" if a.task else "") +
          f": {a.episodes} episodes, seed {a.seed}; eta / xi (SPL) per protocol\n")
    print("| maze | paper | " + " | ".join(f"noise {p}" for p in protocols) + " |")
    print("|---|---|" + "---|" * len(protocols))
    for m in a.scenarios.split(","):
        cells = []
        for p in protocols:
            d = out[f"{p}/{m}"]
            cells.append(f"{d['eta']:.2f} / {d['xi']:.2f} ({d['spl']:.2f})")
        paper = f"{PAPER[m][0]:.2f} / {PAPER[m][1]:.2f}" if m in PAPER else "-"
        print(f"| {m} | {paper} | " + " | ".join(cells) + " |")
    ruled = [m for m in a.scenarios.split(",") if m != "maze_mix"]
    print("\nmean eta without maze_mix: " +
          ", ".join(f"noise {p} {sum(out[f'{p}/{m}']['eta'] for m in ruled) / len(ruled):.3f}" for p in protocols))
    if a.json:
        json.dump({"team": team, "safety": a.safety, "episodes": a.episodes, "seed": a.seed, "results": out},
                  open(a.json, "w"), indent=1)


if __name__ == "__main__":
    sys.exit(main())
