"""Gymnasium classic control (Pendulum-v1, CartPole-v1): the small tasks of the tests."""
from __future__ import annotations

import importlib

import gymnasium as gym

from discor_platform.config.errors import ConfigError, suggest

HAS_SUCCESS = False
ACTION_TYPE = None  # either kind: envs.check_action_space builds the env once to see
MULTI_TASK = False
TIME_LIMIT = 0  # no limit of its own: the env's (or env.max_episode_steps)
prepare = None  # no once-per-run work (MT50's goal sampling is metaworld_mt's)


def check(cfg) -> None:
    """env.id: a registered gymnasium id, or ``module:Id`` (gymnasium imports the module, which
    registers Id: an environment of your own, README "Add an environment")."""
    module, _, env_id = str(cfg.id).rpartition(":")
    if module:
        try:
            importlib.import_module(module)
        except Exception as err:  # noqa: BLE001 (whatever the user's module raised: one line)
            reason = str(err).strip().splitlines()[0] if str(err).strip() else "no message"
            raise ConfigError(f"env.id={cfg.id!r}: module {module!r} cannot be imported ({type(err).__name__}: "
                              f"{reason}); put it on the Python path (PYTHONPATH)") from None
    if env_id not in gym.registry:
        where = f" (module {module!r} registers none of that name)" if module else ""
        raise ConfigError(f"env.id={cfg.id!r} is not a registered gymnasium environment{where}"
                          f"{suggest(env_id, gym.registry.keys())}")


def make(cfg, seed: int, train: bool, index: int = 0) -> gym.Env:
    return gym.make(cfg.id, max_episode_steps=cfg.max_episode_steps)
