"""Evaluation by running episodes of the deterministic policy on separate envs, the same
episode seeds every time so curves differ by the policy only. Multi-task suites keep one
env per task and step them together (one batched policy call for all tasks); their rows are
one per task plus a ``mean`` row (the mean over tasks), which the results stage skips
because it recomputes it. With a Monte-Carlo check (single-task envs), each row also has
its mc_* statistics (evaluation/monte_carlo.py: episodes of its own)."""
from __future__ import annotations

import sys
from typing import Callable, List

import numpy as np

from discor_platform.streams import EVAL_STREAM, episode_seed

MEAN_TASK = "mean"
# An evaluation episode this long is said, and said again every as many steps: an env that
# never ends under a huge env.max_episode_steps would otherwise hold the run silently.
LONG_EPISODE = 100_000


class EpisodeEvaluator:
    def __init__(self, make_env: Callable, spec, seed: int, episodes: int, mc_check=None):
        """make_env(index) builds the evaluation env of task ``index``; mc_check: a
        MonteCarloCheck whose statistics join each row (single-task envs)."""
        self.make_env, self.spec, self.seed, self.episodes = make_env, spec, seed, episodes
        self.mc_check = mc_check if len(spec.tasks) == 1 else None
        self._envs = None  # built once, on the first evaluation
        self.last_return = float("nan")

    def _seed(self, episode: int, task: int) -> int:
        if len(self.spec.tasks) == 1:
            return episode_seed(self.seed, EVAL_STREAM, episode)
        return episode_seed(self.seed, EVAL_STREAM, episode, task)

    def _episode(self, agent, step: int, j: int):
        """Episode j on every task at once: (returns, successes), one per task."""
        envs, n = self._envs, len(self._envs)
        obs = [np.asarray(env.reset(seed=self._seed(j, i))[0]) for i, env in enumerate(envs)]
        ret, success, live = np.zeros(n), np.zeros(n, bool), np.ones(n, bool)
        t = 0
        while live.any():
            t += 1
            if t % LONG_EPISODE == 0:
                print(f"discor_platform: evaluation at step {step}: episode {j + 1} of {self.episodes} has run {t:,} "
                      f"steps and not ended (env.max_episode_steps={self.spec.max_episode_steps or 'the env default'})",
                      file=sys.stderr, flush=True)
            idx = np.flatnonzero(live)
            actions = agent.act(np.stack([obs[i] for i in idx]), deterministic=True, step=step)
            for i, action in zip(idx, actions):
                o, reward, terminated, truncated, info = envs[i].step(action)
                obs[i] = np.asarray(o)
                ret[i] += float(reward)
                success[i] |= float(info.get("success", 0.0)) > 0
                live[i] = not (terminated or truncated)
        return ret, success

    def evaluate(self, agent, step: int) -> List[dict]:
        if self._envs is None:
            self._envs = [self.make_env(i) for i in range(len(self.spec.tasks))]
        results = [self._episode(agent, step, j) for j in range(self.episodes)]
        returns = np.stack([r for r, _ in results], axis=1)     # [tasks, episodes]
        successes = np.stack([s for _, s in results], axis=1)
        rows = [self._row(step, task, returns[i], successes[i]) for i, task in enumerate(self.spec.tasks)]
        if self.mc_check is not None:
            rows[0].update(self.mc_check.run(agent, step))
        if len(rows) > 1:
            rows.append(self._row(step, MEAN_TASK, returns.mean(0), successes.mean(0), std_of=returns.mean(1)))
        self.last_return = float(returns.mean())
        return rows

    def _row(self, step, task, returns, successes, std_of=None) -> dict:
        return {"step": step, "task": task, "episodes": len(returns),
                "return_mean": float(np.mean(returns)),
                # the mean row's spread is across tasks (of their mean returns)
                "return_std": float(np.std(returns if std_of is None else std_of)),
                "success_rate": float(np.mean(successes)) if self.spec.has_success else ""}

    def state_dict(self) -> dict:
        return {"last_return": self.last_return}

    def load_state_dict(self, state: dict) -> None:
        self.last_return = float(state["last_return"])

    def close(self) -> None:
        for env in self._envs or []:
            env.close()
        if self.mc_check is not None:
            self.mc_check.close()
