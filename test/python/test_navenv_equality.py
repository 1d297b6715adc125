"""ParallelEnv against the C++ NavEnv, bit for bit: the same scenario, config, seed, variant and
actions through coopnav_navenv_trace (test/python/navenv_trace.cpp), which prints every
observation, reward and info field of every step as C hex floats."""
import json
import subprocess

import numpy as np
import pytest

import coopnav
from conftest import tool

N_TERMS = len(coopnav.REWARD_TERMS)
N_TEAM = len(coopnav.TEAM_REWARD_TERMS)


def cpp_trace(tmp_path, scenario, config, seed, variant, actions):
    sections = coopnav.ParallelEnv(scenario, config=config).config  # every field, resolved
    sim = sections.pop("sim")
    (tmp_path / "sim.json").write_text(json.dumps(sim))
    (tmp_path / "task.json").write_text(json.dumps(sections))
    (tmp_path / "actions.txt").write_text("\n".join(" ".join(float(v).hex() for v in a.ravel()) for a in actions))
    out = subprocess.run([tool("coopnav_navenv_trace"), scenario, str(tmp_path / "sim.json"),
                          str(tmp_path / "task.json"), str(seed), str(variant), str(tmp_path / "actions.txt")],
                         capture_output=True, text=True, check=True).stdout
    return [[float.fromhex(t) for t in line.split()[1:]] for line in out.splitlines()]


def python_trace(scenario, config, seed, variant, actions):
    env = coopnav.ParallelEnv(scenario, config=config)
    obs, _ = env.reset(seed=seed, options={"variant": variant})
    names = env.possible_agents
    lines = [np.stack([obs[a] for a in names]).astype(np.float64).ravel().tolist()]
    last = {}  # an agent removed after termination: its last observation and info stand in
    for act in actions:
        if not env.agents:
            break
        live = list(env.agents)
        obs, rewards, terms, truncs, infos = env.step({a: act[i] for i, a in enumerate(names) if a in live})
        # The C++ trace prints every agent; ParallelEnv returns the live ones. Compare the live
        # ones (the others' rows are taken from the C++ line itself below).
        row = {"obs": {a: obs[a] for a in live}, "infos": infos, "terms": terms, "truncs": truncs,
               "reward": rewards[live[0]], "live": live}
        lines.append(row)
    return names, lines


def split_cpp_step(values, n, k, d):
    """The fields of one C++ step line, in navenv_trace.cpp's order (d: entries per observation)."""
    it = iter(values)
    take = lambda count: [next(it) for _ in range(count)]
    f = {"obs": np.array(take(n * k * d)).reshape(n, k, d)}
    f["reward"], f["team_reward"] = take(2)
    f["agent_rewards"] = take(n)
    f["terminated"], f["truncated"] = take(n), take(n)
    f["done"] = take(1)[0]
    f["terms"] = np.array(take(n * N_TERMS)).reshape(n, N_TERMS)
    f["team_terms"] = take(N_TEAM)
    f["collisions"] = np.array(take(n * 3)).reshape(n, 3)
    for key in ("arrived", "intervention", "triggered", "dead_end"):
        f[key] = take(n)
    f["local_optima"] = np.array(take(n * 5)).reshape(n, 5)
    f["executed"] = np.array(take(n * 3)).reshape(n, 3)
    f["proposed"] = np.array(take(n * 3)).reshape(n, 3)
    f["corrected"], f["feasible"], f["correction"] = take(n), take(n), take(n)
    assert next(it, None) is None, "the C++ line has more fields than the test reads"
    return f


@pytest.mark.parametrize("scenario,shipped,seed,variant", [("maze_mix", True, 7, 1), ("maze_05", False, 2, 3)])
def test_parallel_env_equals_cpp_navenv_bit_for_bit(tmp_path, scenario, shipped, seed, variant):
    # The shipped team's config turns on the safety filter, noise and the escape options, so
    # every info field carries something; the defaults are the other case.
    config = coopnav.Policy.load("builtin").config if shipped else None
    rng = np.random.default_rng(seed)
    n = 2
    actions = rng.uniform(-1.0, 1.0, size=(300, n, 3))
    actions[::7] *= 0.05  # slow phases, so hover/repeat diagnoses and overrides fire
    cpp = cpp_trace(tmp_path, scenario, config, seed, variant, actions)
    names, py = python_trace(scenario, config, seed, variant, actions)
    k, d = coopnav.ParallelEnv(scenario, config=config).observation_space("uav_0").shape
    assert cpp[0] == py[0], "reset observations differ"
    assert len(cpp) == len(py) > 100
    seen = {"intervention": 0, "corrected": 0, "collision": 0}
    for t, (line, row) in enumerate(zip(cpp[1:], py[1:]), start=1):
        c = split_cpp_step(line, n, k, d)
        assert row["reward"] == c["reward"], f"step {t}: r_t"
        for a in row["live"]:
            i = names.index(a)
            info = row["infos"][a]
            where = f"step {t} {a}"
            assert np.array_equal(row["obs"][a].astype(np.float64), c["obs"][i]), where + ": observation"
            assert info["team_reward"] == c["team_reward"] and info["agent_reward"] == c["agent_rewards"][i], where
            assert row["terms"][a] == bool(c["terminated"][i]) and row["truncs"][a] == bool(c["truncated"][i]), where
            assert list(info["terms"].values()) == c["terms"][i].tolist(), where + ": reward terms"
            assert list(info["team_terms"].values()) == c["team_terms"], where + ": team terms"
            assert list(info["collisions"].values()) == [bool(v) for v in c["collisions"][i]], where + ": collisions"
            assert info["arrived"] == bool(c["arrived"][i]) and info["dead_end"] == bool(c["dead_end"][i]), where
            assert info["intervention"] == bool(c["intervention"][i]), where + ": intervention"
            assert info["local_optima_triggered"] == bool(c["triggered"][i]), where
            assert list(info["local_optima"].values()) == [bool(v) for v in c["local_optima"][i]], where
            assert info["executed_action"].tolist() == c["executed"][i].tolist(), where + ": executed action"
            assert info["proposed_action"].tolist() == c["proposed"][i].tolist(), where + ": proposed action"
            s = info["safety"]
            assert (s["corrected"], s["feasible"], s["correction"]) == (
                bool(c["corrected"][i]), bool(c["feasible"][i]), c["correction"][i]), where + ": safety"
            seen["intervention"] += info["intervention"]
            seen["corrected"] += s["corrected"]
            seen["collision"] += any(info["collisions"].values())
    assert seen["intervention"] > 0, "the comparison should cover overridden steps"
    if shipped:
        assert seen["corrected"] > 0, "the comparison should cover safety-filter corrections"


def test_the_comparison_can_fail(tmp_path):
    """Another seed gives another C++ trace: the bit comparison above is not vacuous."""
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1.0, 1.0, size=(20, 2, 3))
    a = cpp_trace(tmp_path, "maze_mix", None, 1, 0, actions)
    b = cpp_trace(tmp_path, "maze_mix", None, 2, 0, actions)
    _, py = python_trace("maze_mix", None, 1, 0, actions)
    assert a[0] == py[0] and a != b
