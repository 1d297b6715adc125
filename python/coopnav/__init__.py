"""libcoopnav from Python (docs/python.md).

- ParallelEnv: one NavEnv with PettingZoo's Parallel API (dicts keyed by agent name).
- VecEnv: num_envs NavEnvs stepped together in C++ on numpy arrays (num_envs, agents, ...).
- Policy: a trained MASAC or MAPPO team (a run directory or "builtin"), acting on (agents, K, 33)
  windows.
- evaluate: a team's episodes flown by the library's evaluator, the `coopnav-eval --json` report.
- coopnav.torch_actor (imported on demand, needs torch): the MoE-LSTM actor in PyTorch.

Seeding: one explicit integer. An environment keeps a SplitMix64 stream of episode seeds (the
constructor's seed, default 0, until reset(seed=...) restarts it) and a round robin over the
scenario's pair variants, exactly as `coopnav-eval --seed` does; nothing draws from a global RNG.
"""
import json
import os

import numpy as np

from . import _coopnav
from ._coopnav import (COLLISION_TYPES, LOCAL_OPTIMA_FLAGS, OBS_BLOCKS, OBS_DIM, OMEGA_BEGIN, REWARD_TERMS,
                       STEP_INFO_FIELDS, TEAM_REWARD_TERMS, EpisodeRecord, Error, builtin_policy_dir, seed_sequence)

__version__ = _coopnav.__version__
__all__ = ["ParallelEnv", "VecEnv", "Policy", "Box", "Error", "EpisodeRecord", "evaluate", "seed_sequence",
           "builtin_policy_dir", "OBS_DIM", "OBS_BLOCKS", "OMEGA_BEGIN", "REWARD_TERMS", "TEAM_REWARD_TERMS",
           "COLLISION_TYPES", "STEP_INFO_FIELDS", "LOCAL_OPTIMA_FLAGS"]


def _obs_bounds(blocks=OBS_BLOCKS):
    """Per-index ranges of one observation, from the blocks of its layout (name, first index,
    size, low, high; OBS_BLOCKS is the paper's, coopnav/obs/layout.hpp; an environment's own,
    guided blocks included, are its core's obs_blocks)."""
    dim = sum(size for _, _, size, _, _ in blocks)
    low, high = np.empty(dim, dtype=np.float32), np.empty(dim, dtype=np.float32)
    for _, begin, size, lo, hi in blocks:
        low[begin:begin + size], high[begin:begin + size] = lo, hi
    return low, high


def _window_space(core):
    """The (K, d_obs) observation space of `core`'s config."""
    low, high = _obs_bounds(core.obs_blocks)
    shape = (core.window, core.obs_dim)
    return _box(np.broadcast_to(low, shape), np.broadcast_to(high, shape), shape)


class Box:
    """A box space: shape, low, high, dtype (what gymnasium.spaces.Box has, without gymnasium)."""

    def __init__(self, low, high, shape, dtype=np.float32):
        self.shape = tuple(shape)
        self.dtype = np.dtype(dtype)
        self.low = np.broadcast_to(np.asarray(low, dtype=self.dtype), self.shape).copy()
        self.high = np.broadcast_to(np.asarray(high, dtype=self.dtype), self.shape).copy()

    def contains(self, x):
        x = np.asarray(x)
        return (x.shape == self.shape and x.dtype == self.dtype and bool(np.all(x >= self.low))
                and bool(np.all(x <= self.high)))

    def sample(self, rng):
        """A uniform draw from `rng` (a numpy Generator: the caller owns the randomness)."""
        return rng.uniform(self.low, self.high).astype(self.dtype)

    def __repr__(self):
        return f"Box({float(self.low.min())}, {float(self.high.max())}, {self.shape}, {self.dtype})"


def _box(low, high, shape):
    try:
        import gymnasium
    except ImportError:
        return Box(low, high, shape)
    return gymnasium.spaces.Box(np.broadcast_to(low, shape).astype(np.float32),
                                np.broadcast_to(high, shape).astype(np.float32), shape, np.float32)


def _config_text(config):
    """JSON text of the task and sim sections from None, a dict, JSON text or a file path."""
    if config is None:
        return "{}"
    if isinstance(config, dict):
        return json.dumps(config)
    if isinstance(config, (str, os.PathLike)):
        text = os.fspath(config)
        if text.lstrip().startswith("{"):
            return text
        if os.path.isfile(text):
            with open(text, encoding="utf-8") as f:
                return f.read()
        raise Error(f"config: {text!r} is neither JSON text nor a file")
    raise Error(f"config: expected a dict, JSON text or a path, got {type(config).__name__}")


def _agent_names(n):
    return [f"uav_{i}" for i in range(n)]


def _step_info(out, e, i, omega):
    """The info dict of agent i of environment e from a BatchEnv step's arrays."""
    return {
        "reward": float(out["reward"][e]),
        "team_reward": float(out["team_reward"][e]),
        "agent_reward": float(out["agent_rewards"][e, i]),
        "terms": dict(zip(REWARD_TERMS, out["reward_terms"][e, i].tolist())),
        "team_terms": dict(zip(TEAM_REWARD_TERMS, out["team_terms"][e].tolist())),
        "collisions": dict(zip(COLLISION_TYPES, out["collisions"][e, i].tolist())),
        "intervention": bool(out["intervention"][e, i]),
        "local_optima_triggered": bool(out["local_optima_triggered"][e, i]),
        "local_optima": dict(zip(LOCAL_OPTIMA_FLAGS, out["local_optima"][e, i].tolist())),
        "dead_end": bool(out["dead_end"][e, i]),
        "arrived": bool(out["arrived"][e, i]),
        "omega": omega,
        "executed_action": out["executed_actions"][e, i],
        "proposed_action": out["proposed_actions"][e, i],
        "safety": {"corrected": bool(out["safety_corrected"][e, i]), "feasible": bool(out["safety_feasible"][e, i]),
                   "correction": float(out["safety_correction"][e, i])},
    }


class ParallelEnv:
    """One NavEnv with PettingZoo's Parallel API.

    scenario: a built-in name ("maze_05") or a scenario JSON path. config: the sections obs,
    reward, intervention, safety and sim (a dict, JSON text or a file; None: the defaults).
    seed: the first episode-seed stream (None: 0). Observations are the actor's windows,
    (K, 33) float32, oldest first (row K-1 is the current observation).
    """

    metadata = {"name": "coopnav_parallel_v0", "render_modes": ["rgb_array"], "is_parallelizable": True}

    def __init__(self, scenario, config=None, seed=None, render_mode="rgb_array"):
        if render_mode not in (None, "rgb_array"):
            raise Error(f"render_mode: {render_mode!r}, expected 'rgb_array' or None")
        self._core = _coopnav.BatchEnv(os.fspath(scenario), _config_text(config), 1, 1, False)
        self.render_mode = render_mode
        self.possible_agents = _agent_names(self._core.num_agents)
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        self.agents = []
        self._seed = 0 if seed is None else int(seed)
        self._seeded = False
        self._obs = None
        self._observation_space = _window_space(self._core)
        self._action_space = _box(-1.0, 1.0, (3,))

    @property
    def num_agents(self):
        return len(self.agents)

    @property
    def max_num_agents(self):
        return len(self.possible_agents)

    @property
    def config(self):
        """Every field of the sections this environment runs with (dict)."""
        return json.loads(self._core.config_json)

    @property
    def scenario(self):
        return self._core.scenario_name

    @property
    def num_variants(self):
        return self._core.num_variants

    @property
    def max_steps(self):
        return self._core.max_steps

    def observation_space(self, agent):
        self._check_agent(agent)
        return self._observation_space

    def action_space(self, agent):
        self._check_agent(agent)
        return self._action_space

    def _check_agent(self, agent):
        if agent not in self._index:
            raise Error(f"unknown agent {agent!r}; the agents are {self.possible_agents}")

    def reset(self, seed=None, options=None):
        """seed restarts the episode-seed stream (and the variant round robin); options may set
        "variant" (an index into the scenario's pair variants; the round robin goes on after it)."""
        options = options or {}
        unknown = set(options) - {"variant"}
        if unknown:
            raise Error(f"reset: unknown options {sorted(unknown)} (known: variant)")
        if seed is None and not self._seeded:
            seed = self._seed
        seeds = None if seed is None else [int(seed)]
        self._seeded = True
        out = self._core.reset(seeds, [int(options.get("variant", -1))])
        self._obs = out["obs"][0]
        self.agents = list(self.possible_agents)
        observations = {a: self._obs[i] for i, a in enumerate(self.agents)}
        infos = {a: {"seed": out["seed"][0], "variant": out["variant"][0]} for a in self.agents}
        return observations, infos

    def step(self, actions):
        """actions: {agent: (3,) float32/float64 in [-1, 1]} for every agent in self.agents."""
        if not self.agents:
            raise Error("step called with no live agents (the episode is over or reset was not called)")
        if not isinstance(actions, dict):
            raise Error(f"actions: expected a dict keyed by agent name, got {type(actions).__name__}")
        batch = np.zeros((1, len(self.possible_agents), 3))
        for agent, value in actions.items():
            if agent not in self._index:
                raise Error(f"actions: unknown agent key {agent!r}; the live agents are {self.agents}")
            if agent not in self.agents:
                raise Error(f"actions: agent {agent!r} is done and takes no action; the live agents are {self.agents}")
            a = np.asarray(value)
            if a.dtype not in (np.float32, np.float64):
                raise Error(f"actions[{agent!r}]: dtype {a.dtype}, expected float32 or float64")
            if a.shape != (3,):
                raise Error(f"actions[{agent!r}]: shape {a.shape}, expected (3,)")
            batch[0, self._index[agent]] = a
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise Error(f"actions: no action for {missing} (every live agent acts every step)")
        out = self._core.step(batch)
        self._obs = obs = out["obs"][0]
        live = self.agents
        observations = {a: obs[self._index[a]] for a in live}
        rewards = {a: float(out["reward"][0]) for a in live}
        terminations = {a: bool(out["terminated"][0, self._index[a]]) for a in live}
        truncations = {a: bool(out["truncated"][0, self._index[a]]) for a in live}
        infos = {a: _step_info(out, 0, self._index[a], obs[self._index[a], -1, OMEGA_BEGIN:]) for a in live}
        self.agents = [a for a in live if not (terminations[a] or truncations[a])]
        return observations, rewards, terminations, truncations, infos

    def team_history(self):
        """The latest (agents, K, 33) windows of every possible agent, done ones included (what
        Policy.act takes; coopnav-eval's policies act for arrived agents too, whose actions are ignored)."""
        if self._obs is None:
            raise Error("team_history called before reset")
        return self._obs

    def state(self):
        """The centralised critic's global state [o_1 || ... || o_N], (N * 33,) float32."""
        return self._core.state(0)

    def positions(self):
        """UAV positions (N, 3) in metres."""
        return self._core.positions(0)

    def moving_centers(self):
        """Moving-obstacle centres (M, 3) in metres."""
        return self._core.moving_centers(0)

    def render(self):
        """The top view (H, W, 3) uint8 at 10 pixels per metre, or None with render_mode=None."""
        if self.render_mode is None:
            return None
        return self._core.render(0, 10.0)

    def record_gate_weights(self, gate_weights):
        """Counts the acting team's gate weights (agents, experts) in this episode's record."""
        self._core.decide(0, np.asarray(gate_weights, dtype=np.float64))

    def episode_record(self):
        """The finished episode's record, as coopnav-eval records it (for evaluation_report)."""
        return self._core.episode_record(0)

    def close(self):
        pass


class VecEnv:
    """num_envs NavEnvs on one scenario, stepped together in C++ (threads > 1: across threads).

    reset(seed) -> (obs (E, N, K, 33) float32, infos); step(actions (E, N, 3)) -> (obs, rewards
    (E, N) float64 (the team's r_t for every agent), terminations (E, N), truncations (E, N),
    infos of arrays with leading axis E). Finished environments reset themselves: their last
    observation is in infos["final_observation"] (zeros elsewhere), with infos["done"] the mask
    and infos["episode_return"], infos["episode_length"]. Environment e's episode seeds come from
    the stream seed_sequence(seed, E)[e] and its variants round-robin from e mod V, so environment
    e is ParallelEnv(...).reset(seed=seed_sequence(seed, E)[e], options={"variant": e % V}) and
    reset() after each of its episodes.
    """

    def __init__(self, scenario, num_envs, config=None, seed=None, threads=1):
        self._core = _coopnav.BatchEnv(os.fspath(scenario), _config_text(config), int(num_envs), int(threads), True)
        self.num_envs = self._core.num_envs
        self.num_agents = self._core.num_agents
        self.possible_agents = _agent_names(self.num_agents)
        self._seed = 0 if seed is None else int(seed)
        self._seeded = False
        self.single_observation_space = _window_space(self._core)
        self.single_action_space = _box(-1.0, 1.0, (3,))

    @property
    def config(self):
        return json.loads(self._core.config_json)

    @property
    def observation_shape(self):
        return (self.num_envs, self.num_agents, self._core.window, self._core.obs_dim)

    @property
    def action_shape(self):
        return (self.num_envs, self.num_agents, 3)

    def reset(self, seed=None, options=None):
        if options:
            raise Error(f"reset: VecEnv takes no options, got {sorted(options)}")
        if seed is None and not self._seeded:
            seed = self._seed
        self._seeded = True
        if seed is None:
            out = self._core.reset(None, None)
        else:
            v = self._core.num_variants
            out = self._core.reset(seed_sequence(int(seed), self.num_envs), [e % v for e in range(self.num_envs)])
        return out["obs"], {"seed": out["seed"], "variant": out["variant"]}

    def step(self, actions):
        out = self._core.step(actions)
        obs = out.pop("obs")
        omega = obs[:, :, -1, OMEGA_BEGIN:].copy()
        if "final_observation" in out:
            done = out["done"]
            omega[done] = out["final_observation"][done][:, :, -1, OMEGA_BEGIN:]
        out["omega"] = omega
        rewards = np.repeat(out["reward"][:, None], self.num_agents, axis=1)
        return obs, rewards, out.pop("terminated"), out.pop("truncated"), out

    def state(self, env=0):
        return self._core.state(env)

    def render(self, env=0):
        return self._core.render(env, 10.0)

    def close(self):
        pass


class Policy:
    """A trained MASAC or MAPPO team: Policy.load(run_dir, checkpoint .safetensors or "builtin")."""

    def __init__(self, core):
        self._core = core

    @classmethod
    def load(cls, path="builtin"):
        return cls(_coopnav.TeamPolicy(os.fspath(path)))

    @property
    def num_agents(self):
        return self._core.num_agents

    @property
    def window(self):
        """K, the observations per window the actors read."""
        return self._core.window

    @property
    def obs_dim(self):
        """d_obs, the entries of one observation the actors read (33, or wider with the guided
        observation's blocks)."""
        return self._core.obs_dim

    @property
    def name(self):
        return self._core.name

    @property
    def algorithm(self):
        """"masac" or "mappo"."""
        return self._core.algorithm

    @property
    def path(self):
        return self._core.path

    @property
    def config(self):
        """The sim and task sections the team flies with in evaluation (coopnav-eval's defaults)."""
        return json.loads(self._core.config_json)

    def act(self, history, deterministic=True):
        """history: (agents, K, 33) windows -> (agents, 3) float32 actions in [-1, 1]. Deterministic:
        tanh(mu) of each agent's (averaged) actor; otherwise sampled from the learner's streams
        (MASAC: each agent's own; MAPPO: its acting stream), restored from the file with the weights."""
        return self._core.act(history, deterministic)

    @property
    def gate_weights(self):
        """The gate weights (agents, experts) of the last act; None for actors without a gate (MAPPO)."""
        return self._core.gate_weights

    def make_env(self, scenario, seed=None, **kwargs):
        """A ParallelEnv of `scenario` with the configuration this team flies with."""
        return ParallelEnv(scenario, config=self.config, seed=seed, **kwargs)


def evaluate(policy, scenario, episodes=20, seed=0):
    """`episodes` episodes of `policy` (a Policy) on `scenario`, episode e on pair variant e mod V
    with the episode seeds of seed_sequence(seed, episodes), flown by the library's evaluator
    (EvalTeam::Evaluate, RunRollouts) with the team's configs: `coopnav-eval --policy ... --seed SEED`.
    Returns its --json report as a dict (eta, xi, ci, ...)."""
    return json.loads(policy._core.evaluate(os.fspath(scenario), int(episodes), int(seed)))
