"""Gymnasium classic control (Pendulum-v1, CartPole-v1): the small tasks of the tests."""
from __future__ import annotations

import gymnasium as gym

from discor_platform.config.errors import ConfigError

HAS_SUCCESS = False


def check(cfg) -> None:
    if cfg.id not in gym.registry:
        raise ConfigError(f"env.id={cfg.id!r} is not a registered gymnasium environment")


def make(cfg, seed: int, train: bool, index: int = 0) -> gym.Env:
    return gym.make(cfg.id, max_episode_steps=cfg.max_episode_steps)
