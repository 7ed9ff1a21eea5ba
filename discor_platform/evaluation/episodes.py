"""Evaluation by running episodes of the deterministic policy on a separate env, the same
episode seeds every time so curves differ by the policy only."""
from __future__ import annotations

from typing import Callable, List

import numpy as np

from discor_platform.envs import EVAL_STREAM, episode_seed


class EpisodeEvaluator:
    def __init__(self, make_env: Callable, spec, seed: int, episodes: int):
        self.make_env, self.spec, self.seed, self.episodes = make_env, spec, seed, episodes
        self._env = None
        self.last_return = float("nan")

    def evaluate(self, agent, step: int) -> List[dict]:
        if self._env is None:
            self._env = self.make_env()
        env, rows = self._env, []
        for task in self.spec.tasks:
            returns, successes = [], []
            for j in range(self.episodes):
                obs, _ = env.reset(seed=episode_seed(self.seed, EVAL_STREAM, j))
                ret, success, done = 0.0, False, False
                while not done:
                    action = agent.act(np.asarray(obs)[None], deterministic=True, step=step)[0]
                    obs, reward, terminated, truncated, info = env.step(action)
                    ret += float(reward)
                    success |= float(info.get("success", 0.0)) > 0
                    done = terminated or truncated
                returns.append(ret)
                successes.append(success)
            rows.append({"step": step, "task": task, "episodes": len(returns),
                         "return_mean": float(np.mean(returns)), "return_std": float(np.std(returns)),
                         "success_rate": float(np.mean(successes)) if self.spec.has_success else ""})
        self.last_return = float(np.mean(returns))
        return rows

    def state_dict(self) -> dict:
        return {"last_return": self.last_return}

    def load_state_dict(self, state: dict) -> None:
        self.last_return = float(state["last_return"])
