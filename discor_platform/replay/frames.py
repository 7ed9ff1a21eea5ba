"""Replay for stacked image observations (Atari): each distinct frame is stored once and
the K-frame stacks are assembled at sampling time, as Dopamine does, so 1M transitions of
84x84 stacks take ~7.1 GB instead of 4 x 2 x 7 GB.

A transition keeps the ids of the K frames of its observation and of its next observation.
Frames get increasing ids and live in a ring of ``capacity x (1 + frame_slack)`` slots; a
new stack's frames are looked up (by content, verified byte for byte) among recently
stored frames, so consecutive steps, n-step transitions and several envs share frames
without the buffer knowing how they were produced, and all-zero padding frames share one
constant slot. The slack holds each episode's extra first frames; a stale frame (ring
overwritten while still referenced, only possible with episodes far shorter than 1/slack
steps on average) raises instead of returning a wrong stack."""
from __future__ import annotations

import collections
from typing import Dict, Tuple

import numpy as np
import torch

from discor_platform.replay.ring import ReplayBuffer

_ZERO = -1         # id of the constant all-zero frame
_RECENT = 256      # frames kept in the content index: enough for n-step with many envs


class FrameReplay:
    FIELDS = ReplayBuffer.FIELDS
    n_tasks = 1  # Atari is single-task: the device mirror samples it as a one-ring buffer

    def __init__(self, capacity: int, obs_shape: Tuple[int, ...], action_shape: Tuple[int, ...],
                 action_dtype=np.int64, frame_slack: float = 0.0625):
        self.capacity = int(capacity)
        self.stack, self.frame_shape = int(obs_shape[0]), tuple(obs_shape[1:])
        self.n_frames = self.capacity + max(int(self.capacity * frame_slack), 4 * self.stack)
        # Slot n_frames is the zero frame, never written.
        self.frames = np.zeros((self.n_frames + 1, *self.frame_shape), np.uint8)
        self.owner = np.full(self.n_frames + 1, -2, np.int64)
        self.owner[self.n_frames] = _ZERO
        self.obs_ids = np.zeros((self.capacity, self.stack), np.int64)
        self.next_ids = np.zeros((self.capacity, self.stack), np.int64)
        self.action = np.zeros((self.capacity, *action_shape), action_dtype)
        self.reward = np.zeros(self.capacity, np.float32)
        self.terminated = np.zeros(self.capacity, np.float32)
        self.discount = np.zeros(self.capacity, np.float32)
        self.ptr = self.size = 0
        self.next_frame = 0
        self._index: Dict[int, int] = {}
        self._recent: collections.deque = collections.deque()

    def __len__(self) -> int:
        return self.size

    def can_sample(self, batch_size: int) -> bool:
        return self.size >= batch_size

    def sample_uniform(self, rng: np.random.Generator, n: int) -> np.ndarray:
        return rng.integers(0, self.size, size=n)

    flush = ReplayBuffer.flush

    # ---- frames --------------------------------------------------------------------------
    def _slot(self, ids: np.ndarray) -> np.ndarray:
        return np.where(ids == _ZERO, self.n_frames, ids % self.n_frames)

    def _remember(self, frame_id: int, key=None) -> None:
        if key is None:  # rebuilding the index after a resume
            key = hash(self.frames[frame_id % self.n_frames].tobytes())
        self._index[key] = frame_id
        self._recent.append((key, frame_id))
        if len(self._recent) > _RECENT:
            old_key, old_id = self._recent.popleft()
            if self._index.get(old_key) == old_id:
                del self._index[old_key]

    def _store_frame(self, frame: np.ndarray) -> int:
        if not frame.any():
            return _ZERO
        key = hash(frame.tobytes())
        known = self._index.get(key)
        if known is not None:
            slot = known % self.n_frames
            if self.owner[slot] == known and np.array_equal(self.frames[slot], frame):
                return known
        frame_id, self.next_frame = self.next_frame, self.next_frame + 1
        slot = frame_id % self.n_frames
        self.frames[slot], self.owner[slot] = frame, frame_id
        self._remember(frame_id, key)
        return frame_id

    def _store_stack(self, stack: np.ndarray) -> list:
        return [self._store_frame(f) for f in stack]

    # ---- transitions ---------------------------------------------------------------------
    def add(self, obs, action, reward, next_obs, terminated, discount) -> np.ndarray:
        n = len(reward)
        idx = (self.ptr + np.arange(n)) % self.capacity
        for k, i in enumerate(idx):
            self.obs_ids[i] = self._store_stack(obs[k])
            self.next_ids[i] = self._store_stack(next_obs[k])
        self.action[idx], self.reward[idx] = action, reward
        self.terminated[idx], self.discount[idx] = terminated, discount
        self.ptr = int((self.ptr + n) % self.capacity)
        self.size = int(min(self.size + n, self.capacity))
        return idx

    def _stacks(self, ids: np.ndarray) -> np.ndarray:
        slots = self._slot(ids)
        if not (self.owner[slots] == ids).all():
            raise RuntimeError("replay frame ring overwritten while still referenced (episodes much shorter than "
                               "1 / algo.frame_slack steps); raise algo.frame_slack")
        return self.frames[slots]  # [B, K, H, W]

    def get(self, idx: np.ndarray, device: torch.device) -> Dict[str, torch.Tensor]:
        out = {"obs": self._stacks(self.obs_ids[idx]), "next_obs": self._stacks(self.next_ids[idx]),
               "action": self.action[idx], "reward": self.reward[idx], "terminated": self.terminated[idx],
               "discount": self.discount[idx]}
        return {k: torch.as_tensor(v, device=device) for k, v in out.items()}

    def memory_bytes(self) -> int:
        arrays = (self.frames, self.owner, self.obs_ids, self.next_ids, self.action, self.reward, self.terminated,
                  self.discount)
        return int(sum(a.nbytes for a in arrays))

    # ---- checkpoint ----------------------------------------------------------------------
    def state_dict(self) -> dict:
        written = min(self.next_frame, self.n_frames)
        state = {k: torch.from_numpy(getattr(self, k)[: self.size].copy())
                 for k in ("obs_ids", "next_ids", "action", "reward", "terminated", "discount")}
        state.update(frames=torch.from_numpy(self.frames[:written].copy()),
                     owner=torch.from_numpy(self.owner[:written].copy()),
                     recent=torch.tensor([i for _, i in self._recent], dtype=torch.int64),
                     ptr=self.ptr, size=self.size, next_frame=self.next_frame, capacity=self.capacity,
                     n_frames=self.n_frames)
        return state

    def load_state_dict(self, state: dict) -> None:
        if state["capacity"] != self.capacity or state["n_frames"] != self.n_frames:
            raise ValueError(f"checkpoint replay (capacity {state['capacity']}, {state['n_frames']} frame slots) != "
                             f"configured ({self.capacity}, {self.n_frames})")
        self.ptr, self.size, self.next_frame = int(state["ptr"]), int(state["size"]), int(state["next_frame"])
        for k in ("obs_ids", "next_ids", "action", "reward", "terminated", "discount"):
            getattr(self, k)[: self.size] = state[k].numpy()
        written = len(state["frames"])
        self.frames[:written], self.owner[:written] = state["frames"].numpy(), state["owner"].numpy()
        # The content index is rebuilt from the frames (Python's bytes hash differs per process).
        self._index.clear()
        self._recent.clear()
        for frame_id in state["recent"].tolist():
            self._remember(frame_id)
