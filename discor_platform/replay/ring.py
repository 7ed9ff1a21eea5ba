"""Ring-buffer storage of transitions. Storage only: which indices are drawn, and with
what weight, is the weighting's business (Dopamine's split); the buffer offers uniform
draws over what it holds (``sample_uniform``), which uniform replay and DisCor use.

Multi-task runs (MT10/MT50) split the capacity into one ring per task, the task read from
the one-hot at the end of the observation, so that every task keeps capacity / T of its own
transitions (MT-SAC's per-task buffers) and batches can be balanced across tasks."""
from __future__ import annotations

from typing import Dict, Tuple

import numpy as np
import torch


class ReplayBuffer:
    FIELDS = ("obs", "action", "reward", "next_obs", "terminated", "discount")

    def __init__(self, capacity: int, obs_shape: Tuple[int, ...], action_shape: Tuple[int, ...],
                 action_dtype=np.float32, obs_dtype=np.float32, n_tasks: int = 1, task_balanced: bool = False):
        self.n_tasks, self.task_balanced = int(n_tasks), bool(task_balanced)
        self.segment = int(capacity) // self.n_tasks  # each task's ring
        self.capacity = self.segment * self.n_tasks
        capacity = self.capacity
        self.obs = np.zeros((capacity, *obs_shape), obs_dtype)
        self.next_obs = np.zeros((capacity, *obs_shape), obs_dtype)
        self.action = np.zeros((capacity, *action_shape), action_dtype)
        self.reward = np.zeros(capacity, np.float32)
        # 1 only for a true terminal: a time-limit truncation still bootstraps.
        self.terminated = np.zeros(capacity, np.float32)
        # gamma^k of the bootstrap (k = the rewards summed: 1 unless n-step returns).
        self.discount = np.zeros(capacity, np.float32)
        self.seg_ptr = np.zeros(self.n_tasks, np.int64)
        self.seg_size = np.zeros(self.n_tasks, np.int64)

    @property
    def size(self) -> int:
        return int(self.seg_size.sum())

    def __len__(self) -> int:
        return self.size

    def can_sample(self, batch_size: int) -> bool:
        return self.size >= batch_size

    def task_of(self, obs: np.ndarray) -> np.ndarray:
        """The task index of each observation: the arg-max of its trailing one-hot."""
        if self.n_tasks == 1:
            return np.zeros(len(obs), np.int64)
        return np.asarray(obs)[:, -self.n_tasks:].argmax(1)

    def add(self, obs, action, reward, next_obs, terminated, discount) -> np.ndarray:
        """Add a batch of transitions; returns their indices."""
        if self.n_tasks == 1:  # the common case, without the per-task grouping
            n = len(reward)
            idx = (self.seg_ptr[0] + np.arange(n)) % self.segment
            self.seg_ptr[0] = (self.seg_ptr[0] + n) % self.segment
            self.seg_size[0] = min(self.seg_size[0] + n, self.segment)
            self._write(idx, obs, action, reward, next_obs, terminated, discount)
            return idx
        task = self.task_of(obs)
        idx = np.empty(len(reward), np.int64)
        for t in np.unique(task):
            rows = np.flatnonzero(task == t)
            n = len(rows)
            idx[rows] = t * self.segment + (self.seg_ptr[t] + np.arange(n)) % self.segment
            self.seg_ptr[t] = (self.seg_ptr[t] + n) % self.segment
            self.seg_size[t] = min(self.seg_size[t] + n, self.segment)
        self._write(idx, obs, action, reward, next_obs, terminated, discount)
        return idx

    def _write(self, idx, obs, action, reward, next_obs, terminated, discount) -> None:
        self.obs[idx], self.action[idx], self.reward[idx] = obs, action, reward
        self.next_obs[idx], self.terminated[idx], self.discount[idx] = next_obs, terminated, discount

    def sample_uniform(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """n indices uniform over the stored transitions; with ``task_balanced``, n // T from
        each task's ring (the remainder from tasks drawn without replacement)."""
        if self.n_tasks == 1:
            return rng.integers(0, self.size, size=n)
        filled = np.flatnonzero(self.seg_size)
        if self.task_balanced:
            counts = np.full(len(filled), n // len(filled))
            counts[rng.choice(len(filled), n % len(filled), replace=False)] += 1
            tasks = np.repeat(filled, counts)
        else:
            cum = np.cumsum(self.seg_size[filled])
            j = rng.integers(0, cum[-1], size=n)
            k = np.searchsorted(cum, j, side="right")
            tasks = filled[k]
            offsets = j - (cum[k] - self.seg_size[tasks])
            return tasks * self.segment + offsets
        return tasks * self.segment + rng.integers(0, self.seg_size[tasks])

    def flush(self) -> None:
        """Nothing to copy: a host buffer holds its rows once added (DeviceReplay copies them)."""

    def get(self, idx: np.ndarray, device: torch.device) -> Dict[str, torch.Tensor]:
        return {k: torch.as_tensor(getattr(self, k)[idx], device=device) for k in self.FIELDS}

    def _filled(self) -> np.ndarray:
        return np.concatenate([t * self.segment + np.arange(s) for t, s in enumerate(self.seg_size)])

    def state_dict(self) -> dict:
        # Only the filled part; torch tensors so that torch.load(weights_only=True) reads it.
        filled = self._filled()
        state = {k: torch.from_numpy(getattr(self, k)[filled]) for k in self.FIELDS}
        state.update(seg_ptr=torch.from_numpy(self.seg_ptr.copy()), seg_size=torch.from_numpy(self.seg_size.copy()),
                     capacity=self.capacity, n_tasks=self.n_tasks)
        return state

    def load_state_dict(self, state: dict) -> None:
        if state["capacity"] != self.capacity or state.get("n_tasks", 1) != self.n_tasks:
            raise ValueError(f"checkpoint replay (capacity {state['capacity']}, {state.get('n_tasks', 1)} task rings) "
                             f"!= configured (capacity {self.capacity}, {self.n_tasks} task rings)")
        if "seg_ptr" in state:
            self.seg_ptr, self.seg_size = state["seg_ptr"].numpy().copy(), state["seg_size"].numpy().copy()
        else:  # a checkpoint of the single-ring format
            self.seg_ptr, self.seg_size = np.array([state["ptr"]]), np.array([state["size"]])
        filled = self._filled()
        for k in self.FIELDS:
            getattr(self, k)[filled] = state[k].numpy()
