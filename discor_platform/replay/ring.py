"""Ring-buffer storage of transitions. Storage only: which indices are drawn, and with
what weight, is the weighting's business (Dopamine's split)."""
from __future__ import annotations

from typing import Dict, Tuple

import numpy as np
import torch


class ReplayBuffer:
    FIELDS = ("obs", "action", "reward", "next_obs", "terminated", "discount")

    def __init__(self, capacity: int, obs_shape: Tuple[int, ...], action_shape: Tuple[int, ...],
                 action_dtype=np.float32, obs_dtype=np.float32):
        self.capacity = int(capacity)
        self.obs = np.zeros((capacity, *obs_shape), obs_dtype)
        self.next_obs = np.zeros((capacity, *obs_shape), obs_dtype)
        self.action = np.zeros((capacity, *action_shape), action_dtype)
        self.reward = np.zeros(capacity, np.float32)
        # 1 only for a true terminal: a time-limit truncation still bootstraps.
        self.terminated = np.zeros(capacity, np.float32)
        # gamma^k of the bootstrap (k = the rewards summed: 1 unless n-step returns).
        self.discount = np.zeros(capacity, np.float32)
        self.ptr = 0
        self.size = 0

    def __len__(self) -> int:
        return self.size

    def can_sample(self, batch_size: int) -> bool:
        return self.size >= batch_size

    def add(self, obs, action, reward, next_obs, terminated, discount) -> np.ndarray:
        """Add a batch of transitions; returns their indices."""
        n = len(reward)
        idx = (self.ptr + np.arange(n)) % self.capacity
        self.obs[idx], self.action[idx], self.reward[idx] = obs, action, reward
        self.next_obs[idx], self.terminated[idx], self.discount[idx] = next_obs, terminated, discount
        self.ptr = int((self.ptr + n) % self.capacity)
        self.size = int(min(self.size + n, self.capacity))
        return idx

    def get(self, idx: np.ndarray, device: torch.device) -> Dict[str, torch.Tensor]:
        return {k: torch.as_tensor(getattr(self, k)[idx], device=device) for k in self.FIELDS}

    def state_dict(self) -> dict:
        # Only the filled part; torch tensors so that torch.load(weights_only=True) reads it.
        state = {k: torch.from_numpy(getattr(self, k)[: self.size]) for k in self.FIELDS}
        state.update(ptr=self.ptr, size=self.size, capacity=self.capacity)
        return state

    def load_state_dict(self, state: dict) -> None:
        if state["capacity"] != self.capacity:
            raise ValueError(f"checkpoint replay capacity {state['capacity']} != configured {self.capacity}")
        self.size, self.ptr = int(state["size"]), int(state["ptr"])
        for k in self.FIELDS:
            getattr(self, k)[: self.size] = state[k].numpy()
