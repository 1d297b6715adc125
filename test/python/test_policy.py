"""The shipped team from Python: Policy.load("builtin") flown through ParallelEnv against the
coopnav-eval CLI's own numbers, and the PyTorch actor against the C++ actor."""
import json
import subprocess

import numpy as np
import pytest

import coopnav
from conftest import tool


def test_builtin_team_in_python_matches_coopnav_eval(tmp_path):
    scenario, episodes, seed = "maze_mix", 8, 5
    out = tmp_path / "eval.json"
    subprocess.run([tool("coopnav-eval"), "--policy", "builtin", "--scenario", scenario, "--episodes", str(episodes),
                    "--seed", str(seed), "--json", str(out)], check=True, capture_output=True)
    cli = json.loads(out.read_text())
    ours = coopnav.evaluate(coopnav.Policy.load("builtin"), scenario, episodes=episodes, seed=seed)
    for key in ("eta", "xi", "terminal_distance", "arrival_gap", "spl", "intervention_rate", "episode_length",
                "xi_by_type", "safety", "gate_weights", "per_agent", "ci"):
        assert ours[key] == cli[key], key
    assert [r["seed"] for r in ours["records"]] == [r["seed"] for r in cli["records"]]
    assert ours["records"] == cli["records"]
    print(f"coopnav-eval and Python: eta {cli['eta']:.3f} xi {cli['xi']:.3f} over {episodes} episodes of {scenario}")


def test_policy_act_shapes_and_gate_weights():
    policy = coopnav.Policy.load("builtin")
    assert policy.num_agents == 2 and policy.window == 8 and policy.name == "builtin"
    env = policy.make_env("maze_02", seed=1)
    env.reset()
    history = env.team_history()
    assert history.shape == (2, 8, 33)
    a = policy.act(history)
    assert a.shape == (2, 3) and a.dtype == np.float32 and np.all(np.abs(a) <= 1)
    g = policy.gate_weights
    assert g.shape == (2, 4) and np.allclose(g.sum(axis=1), 1.0)
    assert np.array_equal(policy.act(history.astype(np.float64)), a)  # float64 windows read the same
    s1 = policy.act(history, deterministic=False)
    s2 = policy.act(history, deterministic=False)
    assert not np.array_equal(s1, s2), "sampled actions draw from the agents' streams"
    assert not np.array_equal(coopnav.Policy.load("builtin").act(history, deterministic=False), s2)


def test_torch_actor_matches_the_cpp_actor():
    try:
        import torch
    except ImportError:
        pytest.skip("torch is not installed (Debian: python3-torch): the PyTorch actor is not compared")
    from coopnav import torch_actor
    team = torch_actor.load_team("builtin")
    policy = coopnav.Policy.load("builtin")
    env = policy.make_env("maze_mix", seed=2)
    env.reset()
    rng = np.random.default_rng(0)
    windows = [env.team_history().copy()]
    for _ in range(60):
        a = policy.act(env.team_history())
        env.step({x: a[i] for i, x in enumerate(env.possible_agents) if x in env.agents})
        windows.append(env.team_history().copy())
    windows += [rng.uniform(-1, 1, size=(2, 8, 33)).astype(np.float32) for _ in range(10)]
    worst = 0.0
    with torch.no_grad():
        for h in windows:
            actions, gates = team(torch.from_numpy(h))
            c_actions = policy.act(h)
            worst = max(worst, float(np.abs(actions.numpy() - c_actions).max()),
                        float(np.abs(gates.numpy() - policy.gate_weights).max()))
    print(f"max |torch - C++| over {len(windows)} windows (actions, gates): {worst:.2e}")
    assert worst < 1e-5
