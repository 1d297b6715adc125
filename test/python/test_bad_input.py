"""Bad input raises coopnav.Error (a ValueError) with the library's message, never a crash."""
import numpy as np
import pytest

import coopnav


@pytest.fixture
def env():
    e = coopnav.ParallelEnv("maze_01", seed=0)
    e.reset()
    return e


def test_wrong_action_shape_dtype_or_key(env):
    with pytest.raises(coopnav.Error, match=r"actions\['uav_0'\]: shape \(2,\), expected \(3,\)"):
        env.step({"uav_0": np.zeros(2), "uav_1": np.zeros(3)})
    with pytest.raises(coopnav.Error, match=r"dtype int64, expected float32 or float64"):
        env.step({"uav_0": np.zeros(3, dtype=np.int64), "uav_1": np.zeros(3)})
    with pytest.raises(coopnav.Error, match=r"unknown agent key 'uav_7'"):
        env.step({"uav_0": np.zeros(3), "uav_1": np.zeros(3), "uav_7": np.zeros(3)})
    with pytest.raises(coopnav.Error, match=r"no action for \['uav_1'\]"):
        env.step({"uav_0": np.zeros(3)})
    with pytest.raises(coopnav.Error, match="unknown agent 'bob'"):
        env.observation_space("bob")


def test_nan_action_names_agent_and_component_and_steps_nothing(env):
    before = env.positions().copy()
    with pytest.raises(coopnav.Error, match=r"actions: agent 1 component 2 is nan \(must be finite\)"):
        env.step({"uav_0": np.zeros(3), "uav_1": np.array([0.0, 0.0, np.nan])})
    assert np.array_equal(env.positions(), before)
    env.step({"uav_0": np.zeros(3), "uav_1": np.zeros(3)})  # still usable


def test_vec_env_actions_are_checked_before_any_environment_steps():
    vec = coopnav.VecEnv("maze_01", 3, seed=0)
    vec.reset()
    with pytest.raises(coopnav.Error, match=r"actions: shape \(3, 2\), expected \(3, 2, 3\)"):
        vec.step(np.zeros((3, 2)))
    with pytest.raises(coopnav.Error, match=r"actions: dtype int32, expected float32 or float64"):
        vec.step(np.zeros((3, 2, 3), dtype=np.int32))
    bad = np.zeros((3, 2, 3))
    bad[2, 0, 1] = np.inf
    with pytest.raises(coopnav.Error, match=r"environment 2 agent 0 component 1 is inf"):
        vec.step(bad)
    with pytest.raises(coopnav.Error, match=r"actions: dtype <U4, expected float32 or float64"):
        vec.step("fast")
    vec.step(np.zeros((3, 2, 3), dtype=np.float32))


def test_bad_scenario_config_policy_and_history(tmp_path):
    with pytest.raises(coopnav.Error, match="maze_99"):
        coopnav.ParallelEnv("maze_99")
    with pytest.raises(coopnav.Error, match="no_such_dir/maze.json"):
        coopnav.ParallelEnv(str(tmp_path / "no_such_dir" / "maze.json"))
    broken = tmp_path / "broken.json"
    broken.write_text('{"name": "x", "bounds": ')
    with pytest.raises(coopnav.Error, match="broken.json"):
        coopnav.ParallelEnv(str(broken))
    with pytest.raises(coopnav.Error, match=r"config: /reward/w_d"):
        coopnav.ParallelEnv("maze_01", config={"reward": {"w_d": "lots"}})
    with pytest.raises(coopnav.Error, match=r"config: /sim.*unknown|config: .*bogus"):
        coopnav.ParallelEnv("maze_01", config={"sim": {"bogus": 1}})
    with pytest.raises(coopnav.Error, match="curriculum"):
        coopnav.ParallelEnv("maze_01", config={"curriculum": {}})
    with pytest.raises(coopnav.Error, match="no trained policy here"):
        coopnav.Policy.load(str(tmp_path))
    policy = coopnav.Policy.load("builtin")
    d = policy.obs_dim
    with pytest.raises(coopnav.Error, match=rf"history: shape \(2, 16, {d}\), expected \(2, 8, {d}\)"):
        policy.act(np.zeros((2, 16, d), dtype=np.float32))
    h = np.zeros((2, 8, d), dtype=np.float32)
    h[1, 3, 5] = np.nan
    with pytest.raises(coopnav.Error, match="history: agent 1 step 3 feature 5 is nan"):
        policy.act(h)


def test_step_before_reset_and_after_the_end():
    env = coopnav.ParallelEnv("maze_01", config={"sim": {"max_steps": 3}})
    with pytest.raises(coopnav.Error, match="no live agents"):
        env.step({})
    vec = coopnav.VecEnv("maze_01", 2)
    with pytest.raises(coopnav.Error, match="step called before reset"):
        vec.step(np.zeros((2, 2, 3)))
    env.reset()
    for _ in range(3):
        env.step({a: np.zeros(3) for a in env.agents})
    assert env.agents == []
    with pytest.raises(coopnav.Error, match="reset: variant 9 is out of range"):
        env.reset(options={"variant": 9})
    with pytest.raises(coopnav.Error, match="unknown options"):
        env.reset(options={"variants": 1})
