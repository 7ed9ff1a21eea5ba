"""Atari 2600 through ale-py's C++ vector environment (``env=pong``, ``env=atari
env.game=<name>``), with the preprocessing the paper's DQN protocol uses built in: sticky
actions (0.25, Machado et al. 2018), frame-skip 4 with max-pooling of the last two frames,
84x84 grey, 4-frame stacks (newest last, zero-padded at reset), no no-op starts, no FIRE
on reset, life loss not terminal, episodes capped at 108k frames, the minimal action set
(Dopamine's default). Returns are of whole games, unclipped; training rewards are clipped
to [-1, 1] (``env.clip_reward``), with the game reward kept for the logs.

Each env is an ``AtariVectorEnv`` of one, so that the trainer's per-episode seeding, partial
resets and exact resume (replaying an episode from its seed and actions) work unchanged.
"""
from __future__ import annotations

from typing import List

import gymnasium as gym
import numpy as np

from discor_platform.config.errors import ConfigError, require_choice, require_module

ACTION_TYPE = "discrete"  # the only kind this suite has (envs.check_action_space)

HAS_SUCCESS = False
MULTI_TASK = False
prepare = None  # no once-per-run work (MT50's goal sampling is metaworld_mt's)
TIME_LIMIT = 27_000  # agent steps (108k frames at frame_skip 4), Dopamine's limit


def game_names() -> List[str]:
    import ale_py.roms

    return sorted(ale_py.roms.get_all_rom_ids())


def check(cfg) -> None:
    require_module("ale_py", cfg.name, "ale-py", "atari")
    require_choice("env.game", cfg.game, game_names(), "an ALE game")
    if not 0.0 <= cfg.sticky_actions < 1.0:
        raise ConfigError(f"env.sticky_actions must be in [0, 1), got {cfg.sticky_actions}")
    for key in ("frame_skip", "frame_stack"):
        if cfg[key] < 1:
            raise ConfigError(f"env.{key} must be >= 1, got {cfg[key]}")


class ALEGame(gym.Env):
    """One game as a gymnasium env, backed by ale-py's vector env of size one."""

    def __init__(self, cfg):
        import ale_py

        max_steps = cfg.max_episode_steps or TIME_LIMIT
        self._vec = ale_py.AtariVectorEnv(
            cfg.game, 1, repeat_action_probability=float(cfg.sticky_actions), frameskip=int(cfg.frame_skip),
            stack_num=int(cfg.frame_stack), img_height=84, img_width=84, grayscale=True, maxpool=True,
            noop_max=0, use_fire_reset=False, episodic_life=False, reward_clipping=False,
            full_action_space=bool(cfg.full_action_space),
            max_num_frames_per_episode=int(max_steps * cfg.frame_skip), num_threads=1)
        self.observation_space = self._vec.single_observation_space
        self.action_space = self._vec.single_action_space

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        # ALE seeds are C ints: fold the 32-bit episode seed into their range.
        obs, info = self._vec.reset(seed=None if seed is None else int(seed) % 2**31)
        return obs[0], {k: v[0] for k, v in info.items()}

    def step(self, action):
        obs, reward, terminated, truncated, info = self._vec.step(np.asarray([action], np.int64))
        return (obs[0], float(reward[0]), bool(terminated[0]), bool(truncated[0]),
                {k: v[0] for k, v in info.items()})

    def close(self):
        self._vec.close()


def make(cfg, seed: int, train: bool, index: int = 0) -> gym.Env:
    return ALEGame(cfg)
