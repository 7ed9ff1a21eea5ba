"""MetaWorld v3 multi-task benchmarks MT10 and MT50 (``env=mt10``, ``env=mt50``), as the
MT-SAC protocol of Yu et al. (2019) that the paper follows: one environment per task, all
stepped together (env index i = task i), the task's one-hot appended to the observation
(39 + T values), 50 goal variations per task, one drawn from each episode's seed.

Building the benchmark samples those goals by instantiating and resetting every task's
env 50 times (MT50: ~30 s here), so :func:`prepare` builds it once per run and keeps it in
the run directory; a resumed run reads it back, and the training and evaluation envs of
one process share it.
"""
from __future__ import annotations

import os
import pickle
from pathlib import Path
from typing import Dict, List, Optional, Tuple

import gymnasium as gym

from discor_platform.config.errors import ConfigError, require_choice, require_module
from discor_platform.envs.metaworld import SeededGoals

ACTION_TYPE = "continuous"  # the only kind this suite has (envs.check_action_space)

HAS_SUCCESS = True
TIME_LIMIT = 0  # no limit of its own: the env's (or env.max_episode_steps)
MULTI_TASK = True
BENCHMARKS = {"MT10": "MT10_V3", "MT50": "MT50_V3"}

_TASKS: Dict[Tuple[str, int], list] = {}  # (benchmark, seed) -> MetaWorld Task records


def check(cfg) -> None:
    require_module("metaworld", cfg.name, "MetaWorld", "metaworld")
    require_choice("env.id", cfg.id, BENCHMARKS, "a MetaWorld multi-task benchmark")
    n = len(task_names(cfg))
    if cfg.num_envs != n:
        raise ConfigError(f"env.num_envs={cfg.num_envs}: {cfg.id} steps one env per task, so it must be {n}")


def task_names(cfg) -> List[str]:
    from metaworld import env_dict

    return list(getattr(env_dict, BENCHMARKS[cfg.id]))


def _cache_file(cfg, seed: int, run_dir: Path) -> Path:
    return Path(run_dir) / f"metaworld_{cfg.id}_seed{seed}_tasks.pkl"


def prepare(cfg, seed: int, run_dir: Optional[Path]) -> None:
    """Build (or read back from ``run_dir``) the benchmark's goal variations, once."""
    key = (cfg.id, seed)
    path = _cache_file(cfg, seed, run_dir) if run_dir is not None else None
    if key not in _TASKS and path is not None and path.exists():
        with open(path, "rb") as f:
            _TASKS[key] = pickle.load(f)
        return
    if key not in _TASKS:
        import metaworld

        _TASKS[key] = list(getattr(metaworld, cfg.id)(seed=seed).train_tasks)
    if path is not None and not path.exists():
        tmp = path.with_suffix(".tmp")
        with open(tmp, "wb") as f:
            pickle.dump(_TASKS[key], f)
        os.replace(tmp, path)  # atomic: a kill never leaves half a file to read back


def make(cfg, seed: int, train: bool, index: int = 0) -> gym.Env:
    from metaworld import env_dict
    from metaworld.wrappers import OneHotWrapper

    prepare(cfg, seed, None)
    names = task_names(cfg)
    name = names[index]
    env = getattr(env_dict, BENCHMARKS[cfg.id])[name]()
    env = gym.wrappers.TimeLimit(env, cfg.max_episode_steps or env.max_path_length)
    env = OneHotWrapper(env, index, len(names))
    return SeededGoals(env, [t for t in _TASKS[(cfg.id, seed)] if t.env_name == name])
