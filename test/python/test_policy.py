"""Trained teams from Python: Policy.load("builtin") and a tiny MAPPO run, evaluated and flown
through ParallelEnv by a loop in Python, against the coopnav-eval CLI's own numbers; and the
PyTorch actor against the C++ actor."""
import json
import os
import subprocess
import sys

import numpy as np
import pytest

import coopnav
from conftest import BUILD_DIR, SOURCE_DIR, tool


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


def cli_eval(tmp_path, team_args, scenario, episodes, seed):
    out = tmp_path / "eval.json"
    subprocess.run([tool("coopnav-eval")] + team_args + ["--scenario", scenario, "--episodes", str(episodes),
                    "--seed", str(seed), "--json", str(out)], check=True, capture_output=True)
    return json.loads(out.read_text())


def python_loop_report(policy, scenario, episodes, seed):
    """The evaluation protocol written out in Python: ParallelEnv's resets (seed, then the stream
    and the round robin), Policy.act on every window, the records the library keeps."""
    env = policy.make_env(scenario, seed=seed, render_mode=None)
    records = []
    for e in range(episodes):
        env.reset(seed=seed if e == 0 else None)
        while env.agents:
            actions = policy.act(env.team_history())
            if policy.gate_weights is not None:
                env.record_gate_weights(policy.gate_weights)
            env.step({a: actions[i] for i, a in enumerate(env.possible_agents) if a in env.agents})
        records.append(env.episode_record())
    config = env.config
    return json.loads(coopnav._coopnav.evaluation_report(records, scenario, policy.name,
                                                         config["intervention"]["enabled"], config["safety"]["enabled"]))


def test_a_python_loop_over_parallel_env_flies_coopnav_eval_episodes(tmp_path):
    scenario, episodes, seed = "maze_mix", 4, 5
    cli = cli_eval(tmp_path, ["--policy", "builtin"], scenario, episodes, seed)
    ours = python_loop_report(coopnav.Policy.load("builtin"), scenario, episodes, seed)
    assert ours == cli


@pytest.fixture(scope="module")
def mappo_run(tmp_path_factory):
    """A MAPPO run of data/configs/mappo.json trained for 2 episodes (one update: 2 episodes per rollout)."""
    d = tmp_path_factory.mktemp("mappo")
    config = d / "mappo_tiny.json"
    config.write_text(json.dumps({"base": os.path.join(SOURCE_DIR, "data", "configs", "mappo.json"),
                                  "rl": {"rollout_episodes": 2}}))
    run = d / "run"
    subprocess.run([tool("coopnav-train"), "--config", str(config), "--episodes", "2", "--out", str(run)], check=True,
                   capture_output=True)
    return run


def test_a_mappo_team_loads_acts_and_evaluates_as_coopnav_eval(mappo_run, tmp_path):
    policy = coopnav.Policy.load(mappo_run)
    assert (policy.algorithm, policy.name, policy.num_agents, policy.window) == ("mappo", "mappo", 2, 16)
    assert policy.config["intervention"]["enabled"] is False  # MAPPO is evaluated as trained
    env = policy.make_env("maze_03", seed=1)
    env.reset()
    history = env.team_history()
    a = policy.act(history)
    assert a.shape == (2, 3) and a.dtype == np.float32 and np.all(np.abs(a) <= 1)
    assert policy.gate_weights is None  # no gate
    assert np.array_equal(policy.act(history), a)
    assert not np.array_equal(policy.act(history, deterministic=False), a)
    scenario, episodes, seed = "maze_01", 2, 3
    cli = cli_eval(tmp_path, ["--run", str(mappo_run)], scenario, episodes, seed)
    assert coopnav.evaluate(coopnav.Policy.load(mappo_run), scenario, episodes=episodes, seed=seed) == cli
    assert python_loop_report(coopnav.Policy.load(mappo_run), scenario, episodes, seed) == cli
    assert cli["policy"] == "mappo" and len(cli["records"]) == episodes


def test_policy_act_shapes_and_gate_weights():
    policy = coopnav.Policy.load("builtin")
    assert policy.num_agents == 2 and policy.window == 8 and policy.name == "builtin"
    env = policy.make_env("maze_02", seed=1)
    env.reset()
    history = env.team_history()
    assert history.shape == (2, 8, policy.obs_dim)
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
    windows += [rng.uniform(-1, 1, size=(2, 8, policy.obs_dim)).astype(np.float32) for _ in range(10)]
    worst = 0.0
    with torch.no_grad():
        for h in windows:
            actions, gates = team(torch.from_numpy(h))
            c_actions = policy.act(h)
            worst = max(worst, float(np.abs(actions.numpy() - c_actions).max()),
                        float(np.abs(gates.numpy() - policy.gate_weights).max()))
    print(f"max |torch - C++| over {len(windows)} windows (actions, gates): {worst:.2e}")
    assert worst < 1e-5


def test_torch_peer_checks_the_nn_checkpoint_with_the_packages_actor():
    """bench/torch_peer.py flies coopnav.torch_moe's actor (the one PyTorch copy) on the checkpoint
    the nn tests leave in the build directory."""
    try:
        import torch  # noqa: F401
    except ImportError:
        pytest.skip("torch is not installed (Debian: python3-torch): the benchmark peer is not run")
    if not os.path.exists(os.path.join(BUILD_DIR, "nn_moe_actor_reference.safetensors")):
        pytest.skip("no nn_moe_actor*.safetensors in the build directory (coopnav_test_nn writes them)")
    out = subprocess.run([sys.executable, os.path.join(SOURCE_DIR, "bench", "torch_peer.py"), "--check-checkpoint",
                          BUILD_DIR], capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "OK" in out.stdout
    from coopnav import torch_actor, torch_moe
    assert issubclass(torch_actor.MoeActor, torch_moe.MoeActor)
