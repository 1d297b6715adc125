"""The rules PettingZoo's parallel_api_test checks, written out (pettingzoo is not packaged here):
agent lists, dict keys, spaces and dtypes, agents removed after termination, seeding."""
import numpy as np
import pytest

import coopnav


def random_actions(env, rng):
    return {a: env.action_space(a).sample(rng) for a in env.agents}


def test_agents_spaces_and_reset_dicts():
    env = coopnav.ParallelEnv("maze_05", seed=3)
    assert env.possible_agents == ["uav_0", "uav_1"]
    assert env.agents == []
    obs, infos = env.reset()
    assert env.agents == env.possible_agents and env.agents is not env.possible_agents
    assert set(obs) == set(infos) == set(env.agents)
    for a in env.agents:
        space = env.observation_space(a)
        assert space.shape == (16, coopnav.OBS_DIM) and space.dtype == np.float32
        assert obs[a].shape == space.shape and obs[a].dtype == np.float32
        assert np.all(obs[a] >= space.low) and np.all(obs[a] <= space.high)
        act = env.action_space(a)
        assert act.shape == (3,) and act.dtype == np.float32
        assert np.all(act.low == -1) and np.all(act.high == 1)
        # The window starts as copies of the first observation (S6).
        assert np.array_equal(obs[a][0], obs[a][-1])
    assert env.observation_space("uav_0") is env.observation_space("uav_1")
    assert env.state().shape == (2 * coopnav.OBS_DIM,) and env.state().dtype == np.float32
    assert np.array_equal(env.state(), np.concatenate([obs[a][-1] for a in env.possible_agents]))


def test_step_dicts_keys_types_and_infos():
    env = coopnav.ParallelEnv("maze_mix", seed=1)
    env.reset()
    rng = np.random.default_rng(0)
    for _ in range(30):
        live = list(env.agents)
        obs, rewards, terms, truncs, infos = env.step(random_actions(env, rng))
        for d in (obs, rewards, terms, truncs, infos):
            assert set(d) == set(live)
        for a in live:
            assert obs[a].dtype == np.float32 and obs[a].shape == (16, 33)
            assert isinstance(rewards[a], float) and isinstance(terms[a], bool) and isinstance(truncs[a], bool)
            info = infos[a]
            assert set(info["collisions"]) == {"static", "agent", "dynamic"}
            assert isinstance(info["intervention"], bool)
            assert np.array_equal(info["omega"], obs[a][-1, 29:33])
            assert set(info["terms"]) == set(coopnav.REWARD_TERMS)
            assert set(info["team_terms"]) == set(coopnav.TEAM_REWARD_TERMS)
            # r_t = r_team + sum_i r_i, each r_i the sum of its terms.
            assert info["reward"] == rewards[a]
            assert info["agent_reward"] == pytest.approx(sum(info["terms"].values()), abs=1e-12)
            assert info["team_reward"] == pytest.approx(sum(info["team_terms"].values()), abs=1e-12)
        total = infos[live[0]]["team_reward"] + sum(infos[a]["agent_reward"] for a in live)
        assert rewards[live[0]] == pytest.approx(total, abs=1e-9)
    image = env.render()
    assert image.dtype == np.uint8 and image.shape == (300, 300, 3)
    assert len(np.unique(image.reshape(-1, 3), axis=0)) >= 4  # walls, free space, UAVs, goals, boxes
    assert coopnav.ParallelEnv("maze_01", render_mode=None).render() is None


def test_agents_are_removed_after_termination_and_the_episode_ends():
    policy = coopnav.Policy.load("builtin")
    env = policy.make_env("maze_01", seed=0)
    env.reset()
    ended_at = {}
    step = 0
    while env.agents:
        actions = policy.act(env.team_history())
        live = list(env.agents)
        _, _, terms, truncs, _ = env.step({a: actions[int(a[4:])] for a in live})
        step += 1
        for a in live:
            if terms[a] or truncs[a]:
                ended_at[a] = step
                assert a not in env.agents
            else:
                assert a in env.agents
    assert set(ended_at) == set(env.possible_agents)
    assert len(set(ended_at.values())) == 2, "the two UAVs should arrive at different steps"
    with pytest.raises(coopnav.Error, match="no live agents"):
        env.step({})
    first = min(ended_at, key=ended_at.get)
    env.reset()
    env.step({a: np.zeros(3) for a in env.agents})  # a fresh episode takes every agent back


def rollout(env, seed, steps, actions_seed=5):
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(actions_seed)
    trace = [np.stack([obs[a] for a in env.possible_agents])]
    centers = [env.moving_centers()]
    for _ in range(steps):
        obs, rewards, _, _, _ = env.step(random_actions(env, rng))
        trace.append(np.stack([obs[a] for a in sorted(obs)]))
        trace.append(np.array(list(rewards.values())))
        centers.append(env.moving_centers())
    return trace, centers


def test_same_seed_same_trajectory_different_seed_different_moving_obstacle_phases():
    env = coopnav.ParallelEnv("maze_mix")
    a, ca = rollout(env, 11, 40)
    b, cb = rollout(coopnav.ParallelEnv("maze_mix"), 11, 40)
    assert all(np.array_equal(x, y) for x, y in zip(a, b))
    assert all(np.array_equal(x, y) for x, y in zip(ca, cb))
    _, cc = rollout(env, 12, 40)
    assert ca[0].shape == (2, 3)
    assert not np.array_equal(ca[0], cc[0]), "another seed must start the moving obstacles elsewhere"
    # Reset without a seed continues the stream: the next episode differs, and the constructor's
    # seed is the stream's start.
    e1 = coopnav.ParallelEnv("maze_mix", seed=11)
    _, i1 = e1.reset()
    _, i2 = e1.reset()
    assert i1["uav_0"]["seed"] == coopnav.seed_sequence(11, 1)[0]
    assert i2["uav_0"]["seed"] == coopnav.seed_sequence(11, 2)[1]
    assert (i1["uav_0"]["variant"], i2["uav_0"]["variant"]) == ("p1/fwd", "p1/rev")
    _, i3 = e1.reset(seed=11, options={"variant": 2})
    assert i3["uav_0"]["seed"] == i1["uav_0"]["seed"] and i3["uav_0"]["variant"] == "p1/swap"


def test_spaces_are_gymnasium_boxes_when_gymnasium_is_present():
    try:
        import gymnasium
    except ImportError:
        space = coopnav.ParallelEnv("maze_01").action_space("uav_0")
        assert isinstance(space, coopnav.Box)
        print("gymnasium is not installed: the spaces are coopnav.Box")
        return
    space = coopnav.ParallelEnv("maze_01").action_space("uav_0")
    assert isinstance(space, gymnasium.spaces.Box)


def test_guided_observation_spaces_follow_the_layout():
    """obs.guide / scan / teammates append blocks after the paper's 33 (docs/task.md, "Guided
    observation"): the spaces, the windows and the global state grow with them."""
    config = {"obs": {"guide": {}, "scan": {"sectors": 16}, "teammates": {}}}
    env = coopnav.ParallelEnv("maze_05", config=config, seed=3)
    obs, _ = env.reset()
    dim = coopnav.OBS_DIM + 4 + 16 + 7
    space = env.observation_space("uav_0")
    assert space.shape == (16, dim)
    for a in env.agents:
        assert obs[a].shape == (16, dim)
        assert np.all(obs[a] >= space.low) and np.all(obs[a] <= space.high)
    assert env.state().shape == (2 * dim,)
    vec = coopnav.VecEnv("maze_05", 2, config=config, seed=1)
    vobs, _ = vec.reset()
    assert vobs.shape == (2, 2, 16, dim) == vec.observation_shape
