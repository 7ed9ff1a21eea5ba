"""The tabular MDPs as gymnasium environments: observations are the MDP's features (so the
DQN machinery runs on them unchanged), the episode always lasts T steps (no terminal
states), and ``env.unwrapped.mdp`` is the exact model for exact-mode FQI, the exact
evaluation and the oracle."""
from __future__ import annotations

import gymnasium as gym
import numpy as np

from discor_platform.config.errors import ConfigError
from discor_platform.tabular import MDP_NAMES, build_mdp

ACTION_TYPE = "discrete"  # the only kind this suite has (envs.check_action_space)

HAS_SUCCESS = False
MULTI_TASK = False
TIME_LIMIT = 0  # no limit of its own: the env's (or env.max_episode_steps)
prepare = None  # no once-per-run work (MT50's goal sampling is metaworld_mt's)


class TabularEnv(gym.Env):
    metadata = {"render_modes": []}

    def __init__(self, mdp, legacy_rollouts: bool = True):
        self.mdp = mdp
        # The original steps the grids with the noise-free P0 (tabular.md 2.2).
        P = mdp.dynamics(legacy_rollouts)
        self._indptr, self._next, self._prob = P.indptr, P.indices, P.data
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, mdp.features.shape[1:], np.float32)
        self.action_space = gym.spaces.Discrete(mdp.n_actions)
        self.state = 0

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.state = int(self.np_random.choice(self.mdp.n_states, p=self.mdp.rho0))
        return self.mdp.features[self.state], {"state": self.state}

    def step(self, action):
        row = self.state * self.mdp.n_actions + int(action)
        lo, hi = self._indptr[row], self._indptr[row + 1]
        reward = float(self.mdp.R[self.state, int(action)])
        k = 0 if hi - lo == 1 else int(self.np_random.choice(hi - lo, p=self._prob[lo:hi] / self._prob[lo:hi].sum()))
        self.state = int(self._next[lo + k])
        return self.mdp.features[self.state], reward, False, False, {"state": self.state}


def check(cfg) -> None:
    if cfg.id not in MDP_NAMES:
        raise ConfigError(f"env.id={cfg.id!r} is not a tabular MDP; valid choices: {', '.join(MDP_NAMES)}")
    if cfg.depth < 1 or cfg.depth > 16:
        raise ConfigError(f"env.depth must be in [1, 16], got {cfg.depth}")


def model(cfg):
    return build_mdp(cfg.id, int(cfg.depth) if cfg.id == "tree" else 5)


def make(cfg, seed: int, train: bool, index: int = 0) -> gym.Env:
    mdp = model(cfg)
    steps = cfg.max_episode_steps or mdp.horizon
    return gym.wrappers.TimeLimit(TabularEnv(mdp, cfg.legacy_rollouts), max_episode_steps=steps)
