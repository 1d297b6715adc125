#!/usr/bin/env python3
"""Random actions through coopnav.ParallelEnv, PettingZoo style; saves the last top view as PPM.

    PYTHONPATH=build/python python3 examples/python/random_rollout.py [SCENARIO] [--seed N] [--ppm OUT.ppm]
"""
import argparse

import numpy as np

import coopnav

ap = argparse.ArgumentParser()
ap.add_argument("scenario", nargs="?", default="maze_05")
ap.add_argument("--seed", type=int, default=0)
ap.add_argument("--ppm", help="write the final top view here (binary PPM)")
args = ap.parse_args()

env = coopnav.ParallelEnv(args.scenario, seed=args.seed)
rng = np.random.default_rng(args.seed)  # the actions' own generator
observations, infos = env.reset()
print(f"{env.scenario}: agents {env.possible_agents}, observation {env.observation_space('uav_0').shape}, "
      f"variant {infos['uav_0']['variant']}, episode seed {infos['uav_0']['seed']}")
team_return, steps, collisions, overridden = 0.0, 0, 0, 0
while env.agents:
    actions = {agent: env.action_space(agent).sample(rng) for agent in env.agents}
    observations, rewards, terminations, truncations, infos = env.step(actions)
    team_return += next(iter(rewards.values()))
    steps += 1
    collisions += sum(any(i["collisions"].values()) for i in infos.values())
    overridden += sum(i["intervention"] for i in infos.values())
print(f"{steps} steps, team return {team_return:.2f}, agent-steps with a collision {collisions}, "
      f"overridden by the intervention {overridden}")
if args.ppm:
    image = env.render()
    with open(args.ppm, "wb") as f:
        f.write(b"P6 %d %d 255\n" % (image.shape[1], image.shape[0]) + image.tobytes())
    print(f"top view {image.shape[1]}x{image.shape[0]} -> {args.ppm}")
