"""Wrappers shared by the suites."""
from __future__ import annotations

import gymnasium as gym
import numpy as np

from discor_platform import streams


class RewardNoise(gym.Wrapper):
    """Train on r + N(0, std^2) (the paper's Fig. 15 protocol); the clean reward stays in
    ``info["clean_reward"]`` for logging. The noise is reseeded by each seeded reset, so an
    episode is reproducible from its seed and its actions."""

    def __init__(self, env: gym.Env, std: float):
        super().__init__(env)
        self.std = float(std)
        self._rng = np.random.default_rng(0)

    def reset(self, *, seed=None, options=None):
        if seed is not None:
            self._rng = streams.generator(seed, streams.REWARD_NOISE_STREAM)
        return self.env.reset(seed=seed, options=options)

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        info = dict(info, clean_reward=float(reward))
        return obs, float(reward) + self.std * float(self._rng.standard_normal()), terminated, truncated, info


class ClipReward(gym.Wrapper):
    """Train on sign-clipped rewards in [-1, 1] (DQN on Atari); the game's reward stays in
    ``info["clean_reward"]`` so the logged returns are whole-game scores."""

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        info = dict(info, clean_reward=float(reward))
        return obs, float(np.clip(reward, -1.0, 1.0)), terminated, truncated, info
