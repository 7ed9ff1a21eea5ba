"""The Monte-Carlo error check of a single-task online run: the critics (and DisCor's Delta)
against returns of the same quantity the critics estimate, on episodes of their own.

- The policy the critics evaluate, not the evaluation's deterministic one: ``agent.mc_policy``
  gives the action and its entropy bonus (SAC: a ~ pi and -alpha log pi(a|s), so G is the soft
  return; DQN: greedy, so G estimates Q*).
- The reward the critics train on: clipped where training clips it (Atari), the clean reward
  where training adds zero-mean noise.
- The tail: the critics bootstrap through a time limit, so an episode continues H steps past
  it (gamma^H <= 1e-3) and only its first T steps (T the time limit) are compared: each kept
  pair misses at most 1e-3 of its discounted weight. A true terminal ends an episode exactly.
- Reproducible and harmless: the episodes start from the evaluation's seeds, and the policy's
  draws run under a forked torch RNG seeded by (seed, step), so training draws the same random
  numbers with the check on or off.
"""
from __future__ import annotations

from typing import Callable

import numpy as np
import torch

from discor_platform.streams import EVAL_STREAM, MC_STREAM, episode_seed
from discor_platform.evaluation.error_tracking import mc_error_stats, soft_returns_to_go, tail_steps

PROBE_CHUNK = 256  # (s, a) per forward of the probe (bounds the probe's activations on Atari)


class MonteCarloCheck:
    def __init__(self, make_env: Callable[[int], object], time_limit: int, seed: int, episodes: int,
                 probe: Callable, gamma: float, device=None, tail_weight: float = 1e-3):
        """make_env(horizon) builds an env whose episodes may run ``horizon`` steps;
        probe(obs, actions) -> (Q [n_critics, N], Delta [n_critics, N] or None)."""
        self.tail = tail_steps(gamma, tail_weight)
        # no time limit: compare the first H steps of episodes of 2H (the same tail bound)
        self.kept = int(time_limit) or self.tail
        self.horizon = self.kept + self.tail
        self.make_env, self.seed, self.episodes = make_env, seed, episodes
        self.probe, self.gamma, self.device = probe, gamma, device
        self._env = None

    def _pairs(self, length: int, terminated: bool) -> int:
        """How many leading (s, a) of an episode of ``length`` steps have a return within the bound."""
        return min(length, self.kept) if terminated else max(0, min(self.kept, length - self.tail))

    def _episode(self, agent, j: int):
        obs, _ = self._env.reset(seed=episode_seed(self.seed, EVAL_STREAM, j))
        states, actions, rewards, bonus = [], [], [], []
        terminated = truncated = False
        while not (terminated or truncated):
            action, b = agent.mc_policy(np.asarray(obs)[None])
            if len(states) < self.kept:  # later steps only add to returns: their (s, a) are never probed
                states.append(np.asarray(obs))
                actions.append(action[0])
            bonus.append(float(b[0]))
            obs, reward, terminated, truncated, _ = self._env.step(action[0])
            rewards.append(float(reward))
        n = self._pairs(len(rewards), bool(terminated))
        g = soft_returns_to_go(np.asarray(rewards), np.asarray(bonus), self.gamma)[:n]
        q, delta = [], []
        for i in range(0, n, PROBE_CHUNK):
            end = min(i + PROBE_CHUNK, n)
            qi, di = self.probe(np.stack(states[i:end]), np.stack(actions[i:end]))
            q.append(qi)
            if di is not None:
                delta.append(di)
        return q, delta, g

    def run(self, agent, step: int) -> dict:
        """The mc_* statistics at this evaluation ({} when no pair is within the bound)."""
        if self._env is None:
            self._env = self.make_env(self.horizon)
        devices = [self.device] if self.device is not None and torch.device(self.device).type == "cuda" else []
        with torch.random.fork_rng(devices=devices):
            torch.manual_seed(episode_seed(self.seed, MC_STREAM, step))
            results = [self._episode(agent, j) for j in range(self.episodes)]
        qs = [q for r in results for q in r[0]]
        if not qs:
            return {}
        deltas = [d for r in results for d in r[1]]
        return mc_error_stats(np.concatenate(qs, axis=-1), np.concatenate([r[2] for r in results]),
                              np.concatenate(deltas, axis=-1) if deltas else None)

    def close(self) -> None:
        if self._env is not None:
            self._env.close()
