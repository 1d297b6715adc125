#!/usr/bin/env python3
"""The shipped team on maze_mix from Python, printed as coopnav-eval prints it; the same numbers as
`coopnav-eval --policy builtin --scenario maze_mix --episodes 20 --seed 0` (test/python/test_policy.py).

    PYTHONPATH=build/python python3 examples/python/eval_builtin.py [--scenario maze_mix] [--episodes 20] [--seed 0]
"""
import argparse

import coopnav

ap = argparse.ArgumentParser()
ap.add_argument("--scenario", default="maze_mix")
ap.add_argument("--episodes", type=int, default=20)
ap.add_argument("--seed", type=int, default=0)
args = ap.parse_args()

policy = coopnav.Policy.load("builtin")
# coopnav.evaluate is this loop, plus the records and report that coopnav-eval writes:
#   env = policy.make_env(scenario, seed=seed); env.reset()
#   while env.agents: a = policy.act(env.team_history()); env.step({x: a[i] for i, x in ...})
r = coopnav.evaluate(policy, args.scenario, episodes=args.episodes, seed=args.seed)
gap = f"{r['arrival_gap']:.3f} steps" if r["arrival_gap"] is not None else "none (no episode all arrived)"
ci = r["ci"]
print(f"{r['scenario']} policy={policy.name} episodes={r['episodes']}")
print(f"  eta {r['eta']:.3f} [{ci['eta'][0]:.3f}, {ci['eta'][1]:.3f}]  xi {r['xi']:.3f} [{ci['xi'][0]:.3f}, "
      f"{ci['xi'][1]:.3f}]  terminal_distance {r['terminal_distance']:.3f} m  arrival_gap {gap}  spl {r['spl']:.3f}"
      f"  intervention_rate {r['intervention_rate']:.3f}")
t = r["xi_by_type"]
print(f"  collision episodes by type: static {t['static']:.3f}  agent {t['agent']:.3f}  dynamic {t['dynamic']:.3f}"
      f"  (events while overridden: {r['overridden_collision_share']:.3f})")
if r["safety"]["enabled"]:
    print(f"  safety filter: corrected {r['safety']['rate']:.3f} of agent-steps, mean correction "
          f"{r['safety']['correction']:.3f}")
