"""Atari's frame replay (replay/frames.py) mirrored on the learner's device: each distinct
frame is copied to the device once, when it is first stored, with the transitions' frame
ids; a learning step then draws its indices, looks up the frame slots and assembles the
[B, K, 84, 84] stacks on the device. New frames and rows go in the env step's one copy
(replay/staging.py). The host FrameReplay still deduplicates frames (its
content index) and is the one checkpointed, so checkpoints are the same with or without
the mirror and load into either.

The host buffer refuses a stack whose frame slot was overwritten while still referenced.
Checking that on the device per update would read a flag back to the host (a GPU sync);
instead the check accumulates in a device flag and is read when the replay is checkpointed,
which raises the same error (the run stops at its next checkpoint, not its next update)."""
from __future__ import annotations

from typing import Dict

import numpy as np
import torch

from discor_platform.replay.device import DeviceReplay, zeros_like_host
from discor_platform.replay.frames import _ZERO, FrameReplay


class DeviceFrameReplay(DeviceReplay):
    def __init__(self, host: FrameReplay, device: torch.device, seed: int):
        # Rows: the transitions' frame ids and scalars; the frames themselves by slot.
        super().__init__(host, device, seed,
                         fields=("obs_ids", "next_ids", "action", "reward", "terminated", "discount"))
        self.frames = zeros_like_host(host.frames, self.device)
        self.owner = torch.as_tensor(host.owner, device=self.device).clone()  # the zero frame's slot included
        self.mirrored_frames = 0  # frames with ids below this are on the device
        self.stale = torch.zeros((), dtype=torch.bool, device=self.device)

    def _mirror(self, idx: np.ndarray) -> None:
        h, chunk = self.host, self.flush_rows
        first = max(self.mirrored_frames, h.next_frame - h.n_frames)  # older ids: slots since rewritten
        # In chunks: a resume mirrors every frame (7.5 GB for 1M), and one copy of them all
        # would make that much host and device scratch on top of the buffers.
        for start in range(first, h.next_frame, chunk):
            slots = np.arange(start, min(start + chunk, h.next_frame)) % h.n_frames
            self.staging.put(self._scatter_frames, [slots, h.frames[slots], h.owner[slots]], len(slots), chunk)
        self.mirrored_frames = h.next_frame
        for start in range(0, len(idx), chunk):
            part = np.asarray(idx[start:start + chunk], np.int64)
            self.staging.put(self._scatter_rows, [part, *(getattr(h, k)[part] for k in self.data)], len(part), chunk)

    def _scatter_frames(self, arrays) -> None:
        slots, frames, owner = arrays
        self.frames[slots], self.owner[slots] = frames, owner

    def _scatter_rows(self, arrays) -> None:
        self._write_rows(arrays[0], arrays[1:])

    def _stacks(self, ids: torch.Tensor) -> torch.Tensor:
        n = self.host.n_frames
        slots = torch.where(ids == _ZERO, n, ids % n)
        self.stale |= (self.owner[slots] != ids).any()
        return self.frames[slots]  # [B, K, H, W]

    def get(self, idx, device: torch.device = None) -> Dict[str, torch.Tensor]:
        self.flush()
        idx = torch.as_tensor(idx, device=self.device)
        rows = {k: v.index_select(0, idx) for k, v in self.data.items()}
        obs, next_obs = self._stacks(rows.pop("obs_ids")), self._stacks(rows.pop("next_ids"))
        return {"obs": obs, "next_obs": next_obs, **rows}  # FrameReplay.get's keys, in its order

    def check(self) -> None:
        if bool(self.stale):
            raise RuntimeError("replay frame ring overwritten while still referenced (episodes much shorter than "
                               "1 / algo.frame_slack steps); raise algo.frame_slack")

    def state_dict(self) -> dict:
        self.check()
        return super().state_dict()

    def _mirror_all(self) -> None:
        self.mirrored_frames = 0
        self._mirror(np.arange(self.host.size))
        self.flush()
