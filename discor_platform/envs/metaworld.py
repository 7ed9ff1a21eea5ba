"""MetaWorld v3 single tasks (MT1): ``env=mt1 env.task=<name>-v3``.

MetaWorld's own task sampler draws the goal from the env's RNG *before* the seeded reset,
so ``reset(seed=s)`` does not reproduce an episode. We draw the goal from the episode seed
instead: every episode is a function of its seed, which exact resume relies on.
"""
from __future__ import annotations

import gymnasium as gym

from discor_platform.config.errors import require_choice, require_module
from discor_platform import streams

ACTION_TYPE = "continuous"  # the only kind this suite has (envs.check_action_space)

HAS_SUCCESS = True
MULTI_TASK = False
TIME_LIMIT = 0  # no limit of its own: the env's (or env.max_episode_steps)
prepare = None  # no once-per-run work (MT50's goal sampling is metaworld_mt's)


def task_names():
    import metaworld

    return sorted(metaworld.ALL_V3_ENVIRONMENTS)


def check(cfg) -> None:
    require_module("metaworld", cfg.name, "MetaWorld", "metaworld")
    require_choice("env.task", cfg.task, task_names(), "a MetaWorld v3 task")


class SeededGoals(gym.Wrapper):
    """Choose the episode's goal variation (one of ``tasks``, MetaWorld Task records) from
    the reset seed. Without ``tasks``: those of the MT1 task sampler inside ``env``, whose
    own sampling is switched off."""

    def __init__(self, env: gym.Env, tasks=None):
        super().__init__(env)
        if tasks is None:
            # the wrapper of MetaWorld's that samples tasks, wherever it is in the stack (gymnasium's look-up)
            env.get_wrapper_attr("toggle_sample_tasks_on_reset")(False)
            tasks = env.get_wrapper_attr("tasks")
        else:
            env.unwrapped.set_task(tasks[0])
        self._tasks = list(tasks)

    def reset(self, *, seed=None, options=None):
        if seed is not None:
            index = streams.generator(seed, streams.TASK_STREAM).integers(len(self._tasks))
            self.env.unwrapped.set_task(self._tasks[index])
        return self.env.reset(seed=seed, options=options)


def make(cfg, seed: int, train: bool, index: int = 0) -> gym.Env:
    import metaworld  # noqa: F401  (registers the Meta-World/* ids)

    # gymnasium's passive checker warns on every MetaWorld env (its observation bounds are loose
    # and some equal): known and harmless, and it only checks, so it is left out.
    env = gym.make(cfg.id, env_name=cfg.task, seed=seed, max_episode_steps=cfg.max_episode_steps,
                   disable_env_checker=True)
    if cfg.max_episode_steps and cfg.max_episode_steps > env.unwrapped.max_path_length:
        _extend_horizon(env, int(cfg.max_episode_steps))
    return SeededGoals(env)


def _extend_horizon(env: gym.Env, steps: int) -> None:
    """Meta-World truncates at its own horizon (500) with a TimeLimit inside its wrappers and
    raises past it: a longer limit asked for (the Monte-Carlo check's) is the one that holds."""
    env.unwrapped.max_path_length = steps
    while isinstance(env, gym.Wrapper):
        if isinstance(env, gym.wrappers.TimeLimit):
            env._max_episode_steps = max(env._max_episode_steps, steps)
        env = env.env
