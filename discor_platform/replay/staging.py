"""What device replays were given since their last copy, sent to the device in one copy: the
rows every env (and every fused seed) added in an env step, with their indices, packed into
one byte buffer (pinned on a GPU, copied ``non_blocking``) instead of one copy per field,
env and seed. On the device the buffer is cut back into the arrays, which each replay
writes into its own tensors (``DeviceReplay.scatter``). The trainer flushes once per env
step; a replay flushes before any read of its device tensors too, and when a flush would
hold as many rows as its smallest ring (so no row is written twice in one copy)."""
from __future__ import annotations

from typing import Callable, List

import numpy as np
import torch

ALIGN = 8  # bytes: each array starts where its dtype's view of the buffer may start


def _padded(nbytes: int) -> int:
    return -(-nbytes // ALIGN) * ALIGN


class Staging:
    def __init__(self, device: torch.device):
        self.device = torch.device(device)
        self.pending: List[tuple] = []  # (write, arrays), in the order they were put
        self.rows = 0  # ring rows pending, summed over replays

    def put(self, write: Callable, arrays: List[np.ndarray], rows: int, limit: int) -> None:
        """Keep host copies of ``arrays`` for ``write`` (called with their device views at the
        copy); ``rows``: the ring rows they write; ``limit``: at most that many in one copy."""
        if self.rows + rows > limit:
            self.flush()
        self.pending.append((write, [np.ascontiguousarray(a) for a in arrays]))
        self.rows += rows
        if self.rows >= limit:
            self.flush()

    def flush(self) -> None:
        if not self.pending:
            return
        pending, self.pending, self.rows = self.pending, [], 0
        sizes = [_padded(a.nbytes) for _, arrays in pending for a in arrays]
        host = torch.empty(sum(sizes), dtype=torch.uint8, pin_memory=self.device.type == "cuda")
        packed, offset = host.numpy(), 0
        for _, arrays in pending:
            for a in arrays:
                packed[offset:offset + a.nbytes] = a.reshape(-1).view(np.uint8)
                offset += _padded(a.nbytes)
        device = host.to(self.device, non_blocking=True)  # the one copy
        offset = 0
        for write, arrays in pending:
            views = []
            for a in arrays:
                dtype = torch.from_numpy(a[:0].reshape(-1)).dtype
                views.append(device[offset:offset + a.nbytes].view(dtype).view(a.shape))
                offset += _padded(a.nbytes)
            write(views)


def share(replays) -> None:
    """One staging for several device replays (fused seeds): one copy per env step for all."""
    staging = Staging(replays[0].device)
    for replay in replays:
        replay.staging = staging
