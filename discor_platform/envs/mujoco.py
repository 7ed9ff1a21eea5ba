"""Gymnasium MuJoCo v5 tasks (HalfCheetah, Hopper, Walker2d, Ant)."""
from __future__ import annotations

import gymnasium as gym

from discor_platform.config.errors import ConfigError, require_module

HAS_SUCCESS = False
ACTION_TYPE = None  # either kind: envs.check_action_space builds the env once to see
MULTI_TASK = False
TIME_LIMIT = 0  # no limit of its own: the env's (or env.max_episode_steps)
prepare = None  # no once-per-run work (MT50's goal sampling is metaworld_mt's)
IDS = ("HalfCheetah-v5", "Hopper-v5", "Walker2d-v5", "Ant-v5")


def check(cfg) -> None:
    require_module("mujoco", cfg.name, "MuJoCo", "mujoco")
    if cfg.id not in gym.registry:
        raise ConfigError(f"env.id={cfg.id!r} is not registered; MuJoCo ids: {', '.join(IDS)}")


def make(cfg, seed: int, train: bool, index: int = 0) -> gym.Env:
    return gym.make(cfg.id, max_episode_steps=cfg.max_episode_steps)
