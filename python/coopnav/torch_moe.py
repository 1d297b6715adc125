"""The one PyTorch copy of the MoE-LSTM actor (coopnav::nn::MoeActor, docs/nn.md) and the one
Python safetensors reader.

Needs torch and numpy and nothing else: no import of the compiled binding or of the rest of the
package, so bench/torch_peer.py loads this file by its path from the source tree, with no build.
coopnav.torch_actor (the package's interface: teams, the default omega slice) builds on it.

    window (B, K, obs_dim) -> relu(proj) at every step -> LSTM, last hidden -> relu(fc) = h
    omega (B, omega_dim) -> gate MLP (ReLU hidden) -> softmax = g (B, N_e)
    mu = sum_k g_k mu_k(h);  log_sigma = clamp(sum_k g_k log_sigma_k(h), -5, 2)

The state_dict has exactly the C++ parameter names and shapes (attribute order = the C++
registry order: proj, lstm, fc, gate, experts), so a checkpoint loads with
load_state_dict(strict=True).
"""
import json
import struct

import numpy as np
import torch
from torch import nn


class ExpertHead(nn.Module):
    def __init__(self, hidden, action_dim):
        super().__init__()
        self.mu = nn.Linear(hidden, action_dim)
        self.log_sigma = nn.Linear(hidden, action_dim)


class MoeActor(nn.Module):
    """The actor of docs/nn.md; sizes as MoeActorConfig names them."""

    def __init__(self, obs_dim, hidden=128, omega_dim=4, num_experts=4, action_dim=3, use_moe=True,
                 log_sigma_min=-5.0, log_sigma_max=2.0):
        super().__init__()
        self.use_moe = use_moe
        self.log_sigma_min, self.log_sigma_max = log_sigma_min, log_sigma_max
        self.proj = nn.Linear(obs_dim, hidden)
        self.lstm = nn.LSTM(hidden, hidden, batch_first=True)
        self.fc = nn.Linear(hidden, hidden)
        if use_moe:
            self.gate = nn.Sequential(nn.Linear(omega_dim, hidden), nn.ReLU(), nn.Linear(hidden, num_experts))
        self.experts = nn.ModuleList([ExpertHead(hidden, action_dim) for _ in range(num_experts if use_moe else 1)])

    def forward(self, window, omega):
        """window (B, K, obs_dim), oldest first; omega (B, omega_dim). Returns mu, log_sigma (B, A)
        and the gate (B, N_e); ones (B, 1) for the single-head variant."""
        p = torch.relu(self.proj(window))
        h = torch.relu(self.fc(self.lstm(p)[0][:, -1]))
        if not self.use_moe:
            head = self.experts[0]
            gate = torch.ones(window.shape[0], 1, dtype=window.dtype)
            return head.mu(h), head.log_sigma(h).clamp(self.log_sigma_min, self.log_sigma_max), gate
        gate = torch.softmax(self.gate(omega), dim=-1)
        mu = (gate.unsqueeze(-1) * torch.stack([e.mu(h) for e in self.experts], 1)).sum(1)
        log_sigma = (gate.unsqueeze(-1) * torch.stack([e.log_sigma(h) for e in self.experts], 1)).sum(1)
        return mu, log_sigma.clamp(self.log_sigma_min, self.log_sigma_max), gate


def read_safetensors(path, error=ValueError):
    """(tensors {name: float32 ndarray}, metadata) of a safetensors file of F32 tensors; a
    malformed file raises `error` naming the path."""
    with open(path, "rb") as f:
        data = f.read()
    if len(data) < 8:
        raise error(f"{path}: header length: the file is shorter than 8 bytes")
    (n,) = struct.unpack("<Q", data[:8])
    if 8 + n > len(data):
        raise error(f"{path}: header length {n} runs past the end of the file")
    header = json.loads(data[8:8 + n].decode("utf-8"))
    metadata = header.pop("__metadata__", {})
    buffer = memoryview(data)[8 + n:]
    tensors = {}
    for name, spec in header.items():
        if spec["dtype"] != "F32":
            raise error(f"{path}: {name}: dtype {spec['dtype']}, only F32 is read")
        begin, end = spec["data_offsets"]
        tensors[name] = np.frombuffer(buffer[begin:end], dtype="<f4").reshape(spec["shape"]).copy()
    return tensors, metadata


def read_torch_tensors(path, error=ValueError):
    """read_safetensors' tensors as torch float32 tensors (the metadata dropped)."""
    tensors, _ = read_safetensors(path, error)
    return {name: torch.from_numpy(array) for name, array in tensors.items()}
