"""The MoE-LSTM actor (coopnav::nn::MoeActor, docs/nn.md) in PyTorch, loading our safetensors.

Imported on demand (`import coopnav.torch_actor`); needs torch, which the rest of the package
does not. The actor and the safetensors reader are coopnav.torch_moe's (the one copy, which
bench/torch_peer.py shares); this module adds the observation layout's defaults and the teams.
The module's state_dict has exactly the C++ parameter names and shapes, so a team's weights
load with load_state_dict(strict=True):

    window (B, K, 33) -> relu(proj) at every step -> LSTM, last hidden -> relu(fc) = h
    omega (B, 4) = window[:, -1, 29:33] -> gate MLP (ReLU hidden) -> softmax = g (B, N_e)
    mu = sum_k g_k mu_k(h);  log_sigma = clamp(sum_k g_k log_sigma_k(h), -5, 2)
    deterministic action = tanh(mu)

    team = coopnav.torch_actor.load_team("builtin")     # one actor per agent
    actions, gates = team(torch.from_numpy(history))    # history (agents, K, 33)
"""
import json
import os

import torch
from torch import nn

from . import OBS_DIM, OMEGA_BEGIN, Error, builtin_policy_dir
from . import torch_moe
from .torch_moe import ExpertHead

__all__ = ["MoeActor", "ExpertHead", "TorchTeam", "load_team", "read_safetensors", "OMEGA_DIM", "ACTION_DIM"]

OMEGA_DIM = 4
ACTION_DIM = 3


class MoeActor(torch_moe.MoeActor):
    """torch_moe.MoeActor with the observation's size by default and omega, when not given, taken
    from the newest row's indices 29-32, as the C++ policy takes it."""

    def __init__(self, obs_dim=OBS_DIM, hidden=128, omega_dim=OMEGA_DIM, num_experts=4, action_dim=ACTION_DIM,
                 use_moe=True, log_sigma_min=-5.0, log_sigma_max=2.0):
        super().__init__(obs_dim, hidden, omega_dim, num_experts, action_dim, use_moe, log_sigma_min, log_sigma_max)

    def forward(self, window, omega=None):
        """window (B, K, obs_dim), oldest first; omega (B, 4) defaults to the newest row's
        indices 29-32. Returns mu, log_sigma (B, A) and the gate (B, N_e); ones (B, 1) for the
        single-head variant."""
        if omega is None:
            omega = window[:, -1, OMEGA_BEGIN:OMEGA_BEGIN + OMEGA_DIM]
        return super().forward(window, omega)


class TorchTeam(nn.Module):
    """One MoeActor per agent; forward(history (agents, K, 33)) -> (tanh(mu) (agents, 3), gates)."""

    def __init__(self, actors, window):
        super().__init__()
        self.actors = nn.ModuleList(actors)
        self.window = window

    def forward(self, history):
        actions, gates = [], []
        for i, actor in enumerate(self.actors):
            mu, _, gate = actor(history[i:i + 1])
            actions.append(torch.tanh(mu)[0])
            gates.append(gate[0])
        return torch.stack(actions), torch.stack(gates)


def read_safetensors(path):
    """(tensors {name: float32 ndarray}, metadata) of a safetensors file of F32 tensors
    (torch_moe.read_safetensors, raising coopnav.Error)."""
    return torch_moe.read_safetensors(path, Error)


def _team_files(path):
    """(weights, config.json) of a team directory, or of a .safetensors file with config.json beside it."""
    if path == "builtin":
        path = builtin_policy_dir()
    path = os.fspath(path)
    if os.path.isdir(path):
        weights, directory = os.path.join(path, "policy.safetensors"), path
    else:
        weights, directory = path, os.path.dirname(path) or "."
    config = os.path.join(directory, "config.json")
    if not os.path.exists(config):
        config = os.path.join(directory, "..", "config.json")
    for f in (weights, config):
        if not os.path.exists(f):
            raise Error(f"{f}: missing (a team needs its weights and the config it was trained with)")
    return weights, config


def load_team(path="builtin", averaged=True):
    """The team's actors from a MASAC policy/learner file (names agent<i>.actor.*; with
    rl.actor_polyak > 0 also agent<i>.actor_avg.*, which deterministic acting flies in C++ and
    is taken here unless averaged=False). Sizes from the config's rl section, d_obs from the weights."""
    weights, config_path = _team_files(path)
    with open(config_path, encoding="utf-8") as f:
        rl = json.load(f).get("rl", {})
    tensors, metadata = read_safetensors(weights)
    num_agents = int(metadata.get("num_agents", 0))
    if num_agents <= 0:
        raise Error(f"{weights}: no num_agents in the metadata (not a MASAC learner or policy file)")
    actors = []
    for i in range(num_agents):
        prefix = f"agent{i}.actor_avg." if averaged and f"agent{i}.actor_avg.proj.weight" in tensors else f"agent{i}.actor."
        # d_obs from the input projection (the guided observation's layouts are wider than 33).
        obs_dim = int(tensors[prefix + "proj.weight"].shape[1])
        actor = MoeActor(obs_dim=obs_dim, hidden=int(rl.get("hidden", 128)), num_experts=int(rl.get("num_experts", 4)),
                         use_moe=bool(rl.get("moe", True)))
        state = {k[len(prefix):]: torch.from_numpy(v) for k, v in tensors.items() if k.startswith(prefix)}
        actor.load_state_dict(state, strict=True)
        actor.eval()
        actors.append(actor)
    return TorchTeam(actors, int(rl.get("window", 16)))
