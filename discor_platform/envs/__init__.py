"""Environment suites. Each suite module offers ``check(cfg)`` (cheap, before any compute)
and ``make(cfg, seed, train)`` returning one gymnasium env, and declares what it is
(protocols.EnvSuite: ACTION_TYPE, HAS_SUCCESS, MULTI_TASK, TIME_LIMIT, ``prepare``); this
module adds the shared parts: the spec, per-episode seeding and the training vector env."""
from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import List, Tuple

import gymnasium as gym
import numpy as np

from discor_platform.config.errors import ConfigError

SUITES = ("classic", "mujoco", "metaworld", "metaworld_mt", "atari", "tabular")


@dataclass(frozen=True)
class EnvSpec:
    obs_shape: Tuple[int, ...]
    action_type: str                  # continuous | discrete
    action_dim: int                   # Box dimension, or number of discrete actions
    action_low: np.ndarray | None
    action_high: np.ndarray | None
    tasks: List[str]
    has_success: bool
    max_episode_steps: int
    # Multi-task suites: env i is task i and its observation ends with a one-hot of width
    # num_tasks (agents read the task from it); 1 for single-task suites.
    num_tasks: int = 1


def _suite(cfg):
    if cfg.suite not in SUITES:
        raise ConfigError(f"env.suite={cfg.suite!r} is not known; valid choices: {', '.join(SUITES)}")
    return importlib.import_module(f"discor_platform.envs.{cfg.suite}")


def check_env_config(cfg) -> None:
    _suite(cfg).check(cfg)


def is_multi_task(cfg) -> bool:
    return _suite(cfg).MULTI_TASK


def prepare_env(cfg, seed: int, run_dir) -> None:
    """Once-per-run work of a suite (MT50's goal sampling), kept in the run directory."""
    prepare = _suite(cfg).prepare
    if prepare is not None:
        prepare(cfg, seed, run_dir)


def make_env(cfg, seed: int, train: bool, index: int = 0) -> gym.Env:
    """One env; ``index`` is the task of a multi-task suite (ignored by the others)."""
    env = _suite(cfg).make(cfg, seed, train, index)
    if isinstance(env.action_space, gym.spaces.Box):
        # Agents act in [-1, 1]^d; the env's own bounds are applied here, once.
        ones = np.ones(env.action_space.shape, np.float32)
        env = gym.wrappers.RescaleAction(env, -ones, ones)
    if train and cfg.reward_noise_std > 0:
        from discor_platform.envs.wrappers import RewardNoise

        env = RewardNoise(env, cfg.reward_noise_std)
    if train and cfg.get("clip_reward", False):
        from discor_platform.envs.wrappers import ClipReward

        env = ClipReward(env)
    return env


def time_limit(cfg, spec: EnvSpec) -> int:
    """The step limit of an evaluation episode: the env's own, else the one configured (an
    ALE game has no gymnasium spec to carry it), else its suite's (Atari: 27000 agent steps,
    the ALE's frame limit); 0 when it has none."""
    return (spec.max_episode_steps or int(cfg.get("max_episode_steps") or 0)
            or int(_suite(cfg).TIME_LIMIT))


def make_mc_env(cfg, seed: int, horizon: int) -> gym.Env:
    """The Monte-Carlo check's env: an evaluation env whose episodes may run ``horizon`` steps
    (past the time limit: the critics bootstrap through it), with the reward the critics train
    on: clipped where training clips it; no reward noise (zero-mean: the same expected target)."""
    from omegaconf import OmegaConf

    env = make_env(OmegaConf.merge(cfg, {"max_episode_steps": int(horizon)}), seed, train=False)
    if cfg.get("clip_reward", False):
        from discor_platform.envs.wrappers import ClipReward

        env = ClipReward(env)
    return env


def _action_kind(cfg, space) -> str:
    if isinstance(space, gym.spaces.Box):
        kind = "continuous"
    elif isinstance(space, gym.spaces.Discrete):
        kind = "discrete"
    else:
        raise ConfigError(f"env={cfg.name} has action space {space}; supported: Box, Discrete")
    if kind != cfg.action_type:
        raise ConfigError(f"env={cfg.name} declares action_type={cfg.action_type} but its action space is {kind}")
    return kind


def check_action_space(cfg) -> None:
    """The declared env.action_type against the env's own, before a run writes anything: a
    suite of one kind of action says which (ACTION_TYPE); a gymnasium id's env is built once
    here and closed (an env.id of another kind under env=pendulum)."""
    suite = _suite(cfg)
    kind = suite.ACTION_TYPE
    if kind is not None:
        _action_kind(cfg, gym.spaces.Box(-1, 1) if kind == "continuous" else gym.spaces.Discrete(2))
        return
    try:
        env = suite.make(cfg, 0, False, 0)
    except ConfigError:
        raise
    except Exception as err:  # noqa: BLE001 (gymnasium's, or a plug-in module's own, failure: one line)
        reason = str(err).strip().splitlines()[0] if str(err).strip() else "no message"
        raise ConfigError(f"env.id={cfg.get('id')!r} cannot be made ({type(err).__name__}: {reason}); give an id "
                          "gymnasium has registered, or module:Id of a module on the Python path that registers it") \
            from None
    try:
        _action_kind(cfg, env.action_space)
    finally:
        env.close()


def spec_of(cfg, env: gym.Env) -> EnvSpec:
    space = env.action_space
    kind = _action_kind(cfg, space)
    if kind == "continuous":
        dim, low, high = int(np.prod(space.shape)), space.low, space.high
    else:
        dim, low, high = int(space.n), None, None
    return EnvSpec(
        obs_shape=tuple(env.observation_space.shape),
        action_type=kind,
        action_dim=dim,
        action_low=low,
        action_high=high,
        tasks=_suite(cfg).task_names(cfg) if is_multi_task(cfg) else [cfg.task or cfg.name],
        has_success=_suite(cfg).HAS_SUCCESS,
        num_tasks=len(_suite(cfg).task_names(cfg)) if is_multi_task(cfg) else 1,
        max_episode_steps=int(env.spec.max_episode_steps) if env.spec and env.spec.max_episode_steps else 0,
    )


def make_train_vector(cfg, seed: int) -> gym.vector.SyncVectorEnv:
    # Autoreset off: the trainer resets finished envs itself, each with its episode seed.
    # Multi-task suites: env i runs task i.
    multi = is_multi_task(cfg)
    fns = [lambda i=i: make_env(cfg, seed, train=True, index=i if multi else 0) for i in range(cfg.num_envs)]
    return gym.vector.SyncVectorEnv(fns, autoreset_mode=gym.vector.AutoresetMode.DISABLED)


def obs_dtype(space: gym.Space):
    """Images stay uint8 (4x less memory); everything else is stored as float32."""
    return np.uint8 if space.dtype == np.uint8 else np.float32


def random_actions(spec: EnvSpec, rng: np.random.Generator, n: int) -> np.ndarray:
    """Warm-up actions, uniform over the (rescaled) action space, from the trainer's RNG
    so they are checkpointed with it."""
    if spec.action_type == "discrete":
        return rng.integers(0, spec.action_dim, size=n)
    return rng.uniform(-1.0, 1.0, size=(n, spec.action_dim)).astype(np.float32)
