#!/usr/bin/env python3
"""A minimal PPO on coopnav.VecEnv, to show the API fits a PyTorch training loop (not a tuned
learner: the project's own trainers are coopnav-train's MASAC and MAPPO). One MLP actor-critic
shared by the agents, on each agent's newest observation; the team's r_t as every agent's reward.
Needs torch (Debian: python3-torch).

    PYTHONPATH=build/python python3 examples/python/train_ppo.py [--scenario maze_01] [--iterations 20]
"""
import argparse

import numpy as np
import torch
from torch import nn

import coopnav

ap = argparse.ArgumentParser()
ap.add_argument("--scenario", default="maze_01")
ap.add_argument("--envs", type=int, default=8)
ap.add_argument("--horizon", type=int, default=64)
ap.add_argument("--iterations", type=int, default=20)
ap.add_argument("--seed", type=int, default=0)
args = ap.parse_args()
torch.manual_seed(args.seed)

vec = coopnav.VecEnv(args.scenario, args.envs, seed=args.seed, threads=2)
net = nn.Sequential(nn.Linear(33, 64), nn.Tanh(), nn.Linear(64, 64), nn.Tanh(), nn.Linear(64, 3 + 1))
log_std = nn.Parameter(torch.full((3,), -0.5))
opt = torch.optim.Adam(list(net.parameters()) + [log_std], lr=3e-4)
obs, _ = vec.reset()
returns = []
for it in range(args.iterations):
    batch = []
    for _ in range(args.horizon):  # rollout: (E, N) agents acting on their newest observation
        x = torch.from_numpy(obs[:, :, -1])
        with torch.no_grad():
            out = net(x)
            dist = torch.distributions.Normal(out[..., :3], log_std.exp())
            u = dist.sample()
        obs, rew, term, trunc, info = vec.step(torch.tanh(u).numpy())
        batch.append((x, u, dist.log_prob(u).sum(-1), out[..., 3], torch.from_numpy(rew).float(),
                      torch.from_numpy(info["done"]).float()[:, None].expand(-1, vec.num_agents)))
        returns += info["episode_return"][info["done"]].tolist() if "episode_return" in info else []
    x, u, logp, v, r, d = map(torch.stack, zip(*batch))
    with torch.no_grad():  # GAE(0.99, 0.95), bootstrapped from the last observation
        adv, last, nxt = torch.zeros_like(r), 0.0, net(torch.from_numpy(obs[:, :, -1]))[..., 3]
        for t in reversed(range(len(batch))):
            delta = r[t] + 0.99 * nxt * (1 - d[t]) - v[t]
            last = delta + 0.99 * 0.95 * (1 - d[t]) * last
            adv[t], nxt = last, v[t]
        target = adv + v
    for _ in range(4):  # the clipped PPO objective, value loss and entropy bonus
        out = net(x)
        dist = torch.distributions.Normal(out[..., :3], log_std.exp())
        ratio = (dist.log_prob(u).sum(-1) - logp).exp()
        a = (adv - adv.mean()) / (adv.std() + 1e-8)
        loss = (-torch.min(ratio * a, ratio.clamp(0.8, 1.2) * a).mean() + 0.5 * ((out[..., 3] - target) ** 2).mean()
                - 0.001 * dist.entropy().sum(-1).mean())
        opt.zero_grad()
        loss.backward()
        opt.step()
    recent = f"{np.mean(returns[-20:]):.1f}" if returns else "none yet"
    print(f"iteration {it + 1}: mean r_t per step {r.mean().item():.3f}, {len(returns)} episodes ended, "
          f"mean team return of the last 20: {recent}")
