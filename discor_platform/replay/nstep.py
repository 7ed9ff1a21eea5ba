"""n-step transitions: (s_t, a_t, sum_{j<k} gamma^j r_{t+j}, s_{t+k}, d, gamma^k), k <= n.

One queue per env. An episode's end flushes its queue with shorter k; a truncation
still bootstraps (d = 0) from the last observation. For n = 1 this is the plain
transition with discount gamma. The queues are rebuilt on resume by replaying the
current episode, so they need no checkpoint of their own."""
from __future__ import annotations

from collections import deque
from typing import List, Tuple

import numpy as np


class NStepAdder:
    def __init__(self, n: int, gamma: float, num_envs: int):
        self.n, self.gamma = int(n), float(gamma)
        self.queues: List[deque] = [deque() for _ in range(num_envs)]

    def reset(self, env: int) -> None:
        self.queues[env].clear()

    def _emit(self, q: deque, next_obs, terminated: bool):
        rewards = np.array([t[2] for t in q], np.float64)
        k = len(rewards)
        ret = float(np.sum(rewards * self.gamma ** np.arange(k)))
        obs, action = q[0][0], q[0][1]
        return obs, action, ret, next_obs, float(terminated), self.gamma ** k

    def push(self, env: int, obs, action, reward, next_obs, terminated, truncated) -> Tuple[np.ndarray, ...] | None:
        """Feed one step of one env; returns the batch of finished transitions (or None)."""
        q, out = self.queues[env], []
        # Copies: callers may pass views into arrays they later overwrite.
        q.append((np.array(obs, copy=True), np.array(action, copy=True), float(reward)))
        if terminated or truncated:
            while q:
                out.append(self._emit(q, next_obs, bool(terminated)))
                q.popleft()
        elif len(q) == self.n:
            out.append(self._emit(q, next_obs, False))
            q.popleft()
        if not out:
            return None
        cols = list(zip(*out))
        return (np.stack(cols[0]), np.stack(cols[1]), np.array(cols[2], np.float32), np.stack(cols[3]),
                np.array(cols[4], np.float32), np.array(cols[5], np.float32))
