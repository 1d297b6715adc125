#!/usr/bin/env python3
"""Throughput of the Python package (docs/python.md, figures in docs/performance.md) beside
`coopnav-bench env`, in alternating rounds on one core, medians over rounds.

    python3 bench/python_env_bench.py --build build [--rounds 5] [--cpu 1] [--json OUT.json]

Each round runs `taskset -c CPU coopnav-bench env --quick --repeats 5` (the simulator alone:
WorldModel::Step under uniform random actions on maze_05, default sim config) and then this
script's worker on the same core, which times on maze_05 with uniform random actions:
- vec16: coopnav.VecEnv with 16 environments, one thread (team-steps/s = environment steps
  summed over the 16), with the intervention off (the simulator plus the observation and the
  rewards: the nearest to what coopnav-bench env times), the same with the guided observation's
  blocks ("guided_off"), and with the task defaults (random
  actions trigger the local-optima override most of the time, and its escape scoring dominates);
- parallel: coopnav.ParallelEnv single steps per second (dict in, five dicts out), the same two
  configurations.
Random actions come from numpy Generators seeded per run and are drawn before the timing.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

OFF = {"intervention": {"enabled": False}}
# The same with the guided observation's three blocks (docs/task.md, "Guided observation"): what
# the path guide, the fine scan and the teammates block add to a step.
GUIDED_OFF = {"intervention": {"enabled": False}, "obs": {"guide": {}, "scan": {}, "teammates": {}}}


def worker(seconds):
    import numpy as np

    import coopnav

    def timed(step, min_steps):
        step(min_steps // 4)  # warm up
        done, start = 0, time.perf_counter()
        while time.perf_counter() - start < seconds or done < min_steps:
            step(min_steps)
            done += min_steps
        return done / (time.perf_counter() - start)

    out = {}
    for label, config in (("off", OFF), ("guided_off", GUIDED_OFF), ("defaults", None)):
        vec = coopnav.VecEnv("maze_05", 16, config=config, seed=1)
        vec.reset()
        actions = np.random.default_rng(1).uniform(-1, 1, size=(64,) + vec.action_shape)

        def vec_steps(k, vec=vec, actions=actions):
            for i in range(k):
                vec.step(actions[i % 64])

        out[f"vec16_{label}_team_steps_per_s"] = 16 * timed(vec_steps, 50)
        env = coopnav.ParallelEnv("maze_05", config=config, seed=1, render_mode=None)
        env.reset()
        flat = np.random.default_rng(2).uniform(-1, 1, size=(256, 2, 3))

        def single_steps(k, env=env, flat=flat):
            for i in range(k):
                if not env.agents:
                    env.reset()
                a = flat[i % 256]
                env.step({agent: a[j] for j, agent in enumerate(env.possible_agents) if agent in env.agents})

        out[f"parallel_{label}_steps_per_s"] = timed(single_steps, 500)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default="build", help="the build directory (apps/coopnav-bench, python/)")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--cpu", default="1", help="the core both sides are pinned to (taskset -c)")
    ap.add_argument("--seconds", type=float, default=2.0, help="timing per measurement in the worker")
    ap.add_argument("--json", help="write the medians here")
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.worker:
        print(json.dumps(worker(args.seconds)))
        return
    bench = os.path.join(args.build, "apps", "coopnav-bench")
    env = dict(os.environ, PYTHONPATH=os.path.join(os.path.abspath(args.build), "python"))
    rows = []
    for r in range(args.rounds):
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "env.json")
            subprocess.run(["taskset", "-c", args.cpu, bench, "env", "--quick", "--repeats", "5", "--json", path],
                           check=True, stdout=subprocess.DEVNULL)
            with open(path) as f:
                row = {"coopnav_bench_env_team_steps_per_s": json.load(f)["env"]["team_steps_per_s"]}
        out = subprocess.run(["taskset", "-c", args.cpu, sys.executable, __file__, "--worker", "--seconds",
                              str(args.seconds)], check=True, capture_output=True, text=True, env=env).stdout
        row.update(json.loads(out))
        rows.append(row)
        print(f"round {r + 1}/{args.rounds}: " + "  ".join(f"{k} {v:,.0f}" for k, v in row.items()), file=sys.stderr)
    result = {k: statistics.median(row[k] for row in rows) for k in rows[0]}
    result["vec16_off_over_bench"] = result["vec16_off_team_steps_per_s"] / result["coopnav_bench_env_team_steps_per_s"]
    result["vec16_guided_off_over_off"] = result["vec16_guided_off_team_steps_per_s"] / result["vec16_off_team_steps_per_s"]
    result["rounds"] = args.rounds
    for k, v in result.items():
        print(f"{k:40s} {v:,.3f}" if isinstance(v, float) and v < 10 else f"{k:40s} {v:,.0f}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(result, f, indent=2)


if __name__ == "__main__":
    main()
