"""VecEnv against num_envs single ParallelEnvs: same seeds, same actions, the same numbers,
through auto-resets; and the threaded step equal to the serial one."""
import numpy as np
import pytest

import coopnav


def test_vec_env_equals_single_envs_through_auto_resets():
    num_envs, steps, seed = 3, 260, 9
    config = {"sim": {"max_steps": 120}}  # short episodes: every environment auto-resets twice
    vec = coopnav.VecEnv("maze_mix", num_envs, config=config, seed=seed)
    obs, info = vec.reset()
    assert obs.shape == vec.observation_shape == (num_envs, 2, 16, 33) and obs.dtype == np.float32
    singles = [coopnav.ParallelEnv("maze_mix", config=config) for _ in range(num_envs)]
    streams = coopnav.seed_sequence(seed, num_envs)
    v = singles[0].num_variants
    for e, env in enumerate(singles):
        o, i = env.reset(seed=streams[e], options={"variant": e % v})
        assert np.array_equal(np.stack(list(o.values())), obs[e])
        assert i["uav_0"]["seed"] == info["seed"][e] and i["uav_0"]["variant"] == info["variant"][e]
    rng = np.random.default_rng(4)
    resets = 0
    for t in range(steps):
        actions = rng.uniform(-1, 1, size=vec.action_shape).astype(np.float32)
        obs, rewards, terms, truncs, infos = vec.step(actions)
        assert rewards.shape == terms.shape == truncs.shape == (num_envs, 2)
        for e, env in enumerate(singles):
            o, r, te, tr, inf = env.step({a: actions[e, i] for i, a in enumerate(env.possible_agents) if a in env.agents})
            done = not env.agents
            assert bool(infos["done"][e]) == done
            last = np.stack([env.team_history()[i] for i in range(2)])
            if done:
                assert np.array_equal(infos["final_observation"][e], last)
                record = env.episode_record()
                assert infos["episode_length"][e] == record.steps
                assert infos["episode_return"][e] == record.team_return
                o, _ = env.reset()
                resets += 1
                assert np.array_equal(np.stack(list(o.values())), obs[e])
            else:
                assert np.array_equal(last, obs[e])
            for a in r:
                i = env.possible_agents.index(a)
                assert rewards[e, i] == r[a] and infos["agent_rewards"][e, i] == inf[a]["agent_reward"]
                assert terms[e, i] == te[a] and truncs[e, i] == tr[a]
                assert infos["intervention"][e, i] == inf[a]["intervention"]
                assert np.array_equal(infos["omega"][e, i], inf[a]["omega"])
    assert resets >= 2 * num_envs


def test_threads_give_the_serial_numbers():
    a = coopnav.VecEnv("maze_05", 4, seed=1, threads=1)
    b = coopnav.VecEnv("maze_05", 4, seed=1, threads=2)
    oa, _ = a.reset()
    ob, _ = b.reset()
    assert np.array_equal(oa, ob)
    rng = np.random.default_rng(0)
    for _ in range(50):
        actions = rng.uniform(-1, 1, size=a.action_shape)
        ra, rb = a.step(actions), b.step(actions)
        for x, y in zip(ra[:4], rb[:4]):
            assert np.array_equal(x, y)
        assert all(np.array_equal(ra[4][k], rb[4][k]) for k in ra[4])
