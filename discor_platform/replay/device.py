"""A ring replay buffer mirrored on the learner's device (``replay_device``): transitions are
copied to the device once, after they are added (one copy per env step for every env and
fused seed: replay/staging.py), and every learning step then draws its indices and gathers
its batch on the device, so an update needs nothing from the host. On a GPU that keeps the
kernel queue full; the host never waits for it.

The host ``ReplayBuffer`` stays the one that is checkpointed (a checkpoint is the same with
or without the mirror, and loads into either). Uniform draws come from this buffer's own
torch generator on the device, not the trainer's numpy generator; its state is part of the
replay's checkpoint, so a resumed run draws the same indices."""
from __future__ import annotations

from typing import Dict

import numpy as np
import torch

from discor_platform.replay.ring import ReplayBuffer
from discor_platform.replay.staging import Staging

MIRROR_CHUNK = 16384  # rows (or frames) per host-to-device copy at most: a resume mirrors them all


def zeros_like_host(array: np.ndarray, device: torch.device) -> torch.Tensor:
    """A zero device tensor of a host array's shape and dtype. On the CPU from numpy's zeros,
    whose pages the kernel commits only when written, as the host buffer's are: torch.zeros
    writes every byte (34 s and 7 GB at once for Atari's 1M-transition frame store)."""
    if torch.device(device).type == "cpu":
        return torch.from_numpy(np.zeros(array.shape, array.dtype))
    return torch.zeros(array.shape, dtype=torch.from_numpy(array[:0]).dtype, device=device)


class DeviceReplay:
    def __init__(self, host: ReplayBuffer, device: torch.device, seed: int, fields=None):
        """``fields``: the host arrays mirrored row by row (default: the host's FIELDS)."""
        self.host, self.device = host, torch.device(device)
        self.data = {k: zeros_like_host(getattr(host, k), self.device) for k in (fields or host.FIELDS)}
        self.generator = torch.Generator(self.device).manual_seed(int(seed))
        self.ring_sizes = torch.zeros(host.n_tasks, dtype=torch.int64, device=self.device)  # the rings' fill
        self._rings = (None, None)  # (the host's filled rings, their device tensor): rebuilt when it changes
        self.staging = Staging(self.device)  # replaced by one shared with the other fused seeds' (staging.share)
        # a copy writes fewer rows than the smallest ring (and frame ring) holds: none twice in one copy
        self.flush_rows = min(MIRROR_CHUNK, host.capacity // host.n_tasks)
        self.on_scatter = []  # what lives beside the rows on the device, told of each write (DevicePER)

    def __getattr__(self, name):  # size, capacity, can_sample, n_tasks, ...: the host's
        if name == "host":  # not set yet (copy, unpickling): no recursion
            raise AttributeError(name)
        return getattr(self.host, name)

    def __len__(self) -> int:
        return len(self.host)

    def add(self, obs, action, reward, next_obs, terminated, discount) -> np.ndarray:
        idx = self.host.add(obs, action, reward, next_obs, terminated, discount)
        self._mirror(idx)
        return idx

    def _mirror(self, idx: np.ndarray) -> None:
        """Stage the host's rows idx (already in the stored dtypes) for the next copy."""
        h = self.host
        self.staging.put(self.scatter, [np.asarray(idx, np.int64), *(getattr(h, k)[idx] for k in self.data),
                                        np.asarray(h.seg_size if h.n_tasks > 1 else len(h), np.int64)],
                         len(idx), self.flush_rows)

    def flush(self) -> None:
        """Copy what was added since the last copy (every replay sharing the staging)."""
        self.staging.flush()

    def scatter(self, arrays) -> None:
        """Write one staged add, its arrays now on the device in ``_mirror``'s order."""
        rows, *fields, seg_size = arrays
        self._write_rows(rows, fields)
        self.ring_sizes.copy_(seg_size)
        for tell in self.on_scatter:
            tell(rows)

    def _write_rows(self, rows: torch.Tensor, fields) -> None:
        for v, a in zip(self.data.values(), fields):  # in self.data's order, as _mirror staged them
            v[rows] = a

    def _randint(self, high, n: int) -> torch.Tensor:
        """n integers uniform in [0, high) (high: an int, or a tensor of n bounds)."""
        u = torch.rand(n, generator=self.generator, device=self.device, dtype=torch.float64)
        return (u * high).long()  # float64: exact enough for any buffer size (< 2^52)

    def sample_uniform(self, rng, n: int) -> torch.Tensor:
        """n indices (a device tensor) uniform over the stored transitions; with
        ``task_balanced``, n // T from each task's ring and the remainder from tasks drawn
        without replacement (ReplayBuffer.sample_uniform's rule). ``rng`` (the trainer's
        host generator) is not used: the draws come from this buffer's device generator."""
        self.flush()
        h = self.host
        if h.n_tasks == 1:
            return torch.randint(0, h.size, (n,), generator=self.generator, device=self.device)
        # Which rings hold data, and how many, are host numbers (no read from the device);
        # their sizes are on the device (staged with the rows), so nothing is copied here.
        filled = self._filled_rings()
        sizes = self.ring_sizes[filled]
        first = filled * h.segment
        if h.task_balanced:
            F = len(filled)
            counts = torch.full((F,), n // F, device=self.device, dtype=torch.long)
            extra = torch.randperm(F, generator=self.generator, device=self.device)[: n % F]
            counts[extra] += 1
            task = torch.repeat_interleave(torch.arange(F, device=self.device), counts, output_size=n)
            return first[task] + self._randint(sizes[task], n)
        cum = torch.cumsum(sizes, 0)
        j = self._randint(int(h.seg_size.sum()), n)
        task = torch.searchsorted(cum, j, right=True)
        return first[task] + j - (cum[task] - sizes[task])

    def _filled_rings(self) -> torch.Tensor:
        """The rings that hold data, as a device tensor; copied only when that set changes
        (the first steps of a multi-task run)."""
        filled = tuple(np.flatnonzero(self.host.seg_size).tolist())
        if self._rings[0] != filled:
            self._rings = (filled, torch.as_tensor(filled, dtype=torch.int64, device=self.device))
        return self._rings[1]

    def get(self, idx, device: torch.device = None) -> Dict[str, torch.Tensor]:
        self.flush()
        idx = torch.as_tensor(idx, device=self.device)
        return {k: v.index_select(0, idx) for k, v in self.data.items()}

    def state_dict(self) -> dict:
        return dict(self.host.state_dict(), device_generator=self.generator.get_state(),
                    device_generator_kind=self.device.type)

    def _mirror_all(self) -> None:
        """Mirror every stored row (after the host buffer was loaded), in copies of at most
        flush_rows rows."""
        filled = self.host._filled()
        for start in range(0, len(filled), self.flush_rows):
            self._mirror(filled[start:start + self.flush_rows])
        self.flush()

    def load_state_dict(self, state: dict) -> None:
        self.host.load_state_dict(state)
        self._mirror_all()
        # absent in a checkpoint of a run without the mirror; another device kind's generator
        # state does not fit this one (rng_state.py: the resume continues, not bit for bit)
        if "device_generator" in state and state.get("device_generator_kind", self.device.type) == self.device.type:
            self.generator.set_state(state["device_generator"])
