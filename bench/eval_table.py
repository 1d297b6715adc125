#!/usr/bin/env python3
"""Evaluates one team on every built-in maze under the evaluation protocols of docs/results.md and
prints a markdown table beside the paper's values (paper Table "Evaluation results").

  bench/eval_table.py BUILD_APPS_DIR --team=TEAM [--protocols off,on] [--safety default|on|off]
                      [--episodes 20] [--seed 100] [--scenarios maze_01,...] [--heldout]
                      [--heldout-seeds 1001-1020] [--task T.json] [--json OUT.json]

TEAM is what coopnav-eval takes as its policy flag: "--policy builtin", "--run runs/S-s1",
"--checkpoint runs/S-s1/passes/maze_07-episode-N.safetensors", "--policy follower --safety on", or
"greedy+intervention" and "greedy+intervention+safety" for the scripted baselines, and
"follower+safety" for the planner follower alone behind the filter (override off). Protocol "off"
evaluates with data/configs/eval/noise_off.json (no start jitter, command or LiDAR noise:
deterministic on the static mazes, comparable with every earlier measurement), "on" with
noise_on.json (20 distinct flights per maze), "default" with the team's own simulator config (no
--sim: coopnav-eval's defaults). "--safety off" reports a filter-trained team's own xi without the
filter. A second table gives, per maze and protocol, SCT and who flew the agent-steps (policy /
filter / override shares) with the episodes' outcomes (docs/task.md, "Metrics").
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
NOISE["default"] = None  # the team's own sim config
OUTCOMES = ("arrived", "static", "agent", "dynamic", "deadlock", "timeout")


def team_args(team):
    if team == "greedy+intervention":
        return ["--policy", "greedy", "--intervention", "on"]
    if team == "greedy+intervention+safety":
        return ["--policy", "greedy", "--intervention", "on", "--safety", "on"]
    if team == "follower+safety":
        return ["--policy", "follower", "--intervention", "off", "--safety", "on"]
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
                       str(a.episodes), "--seed", str(a.seed), "--json", path]
                if NOISE[protocol]:
                    cmd += ["--sim", NOISE[protocol]]
                if a.safety != "default":
                    cmd += ["--safety", a.safety]
                if a.task:
                    cmd += ["--task", a.task]
                subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
                d = json.load(open(path))
                out[f"{protocol}/{m}"] = {k: d[k] for k in ("eta", "xi", "spl", "arrival_gap", "terminal_distance",
                                                             "intervention_rate", "safety", "xi_by_type", "sct",
                                                             "makespan", "flown_by", "outcomes", "deadlock_rate")}
    protocols = a.protocols.split(",")
    print(f"`{team}`" + (f", safety {a.safety}" if a.safety != "default" else "") +
          (f", task {a.task}" if a.task else "") +
          f": {a.episodes} episodes, seed {a.seed}; eta / xi (SPL) per protocol\n")
    print("| maze | paper | " + " | ".join("own sim config" if p == "default" else f"noise {p}" for p in protocols) + " |")
    print("|---|---|" + "---|" * len(protocols))
    for m in a.scenarios.split(","):
        cells = []
        for p in protocols:
            d = out[f"{p}/{m}"]
            cells.append(f"{d['eta']:.2f} / {d['xi']:.2f} ({d['spl']:.2f})")
        paper = f"{PAPER[m][0]:.2f} / {PAPER[m][1]:.2f}" if m in PAPER else "-"
        print(f"| {m} | {paper} | " + " | ".join(cells) + " |")
    print("\nSCT and who flew the agent-steps (shares of steps x agents; the rest hovered at the goal), and the "
          "outcome of each episode (arrived, static / agent / dynamic collision, deadlock, timeout; counts):\n")
    print("| maze | protocol | eta / xi | SPL | SCT | policy | filter | override | outcomes (" + " / ".join(OUTCOMES) + ") |")
    print("|---|---|---|---|---|---|---|---|---|")
    for m in a.scenarios.split(","):
        for p in protocols:
            d = out[f"{p}/{m}"]
            f = d["flown_by"]
            counts = " / ".join(str(round(d["outcomes"][o] * a.episodes)) for o in OUTCOMES)
            print(f"| {m} | {p} | {d['eta']:.2f} / {d['xi']:.2f} | {d['spl']:.2f} | {d['sct']:.2f} | {f['policy']:.2f} | "
                  f"{f['filter']:.2f} | {f['override']:.2f} | {counts} |")
    ruled = [m for m in a.scenarios.split(",") if m != "maze_mix"]
    print("\nmean eta without maze_mix: " +
          ", ".join(f"noise {p} {sum(out[f'{p}/{m}']['eta'] for m in ruled) / len(ruled):.3f}" for p in protocols))
    if a.json:
        json.dump({"team": team, "safety": a.safety, "episodes": a.episodes, "seed": a.seed, "results": out},
                  open(a.json, "w"), indent=1)


if __name__ == "__main__":
    sys.exit(main())
