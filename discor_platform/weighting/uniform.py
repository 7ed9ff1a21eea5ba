"""Uniform replay: indices uniform over the buffer, every weight 1/B."""
from __future__ import annotations

import torch

from discor_platform.weighting.base import Weighting


class Uniform(Weighting):
    on_device = True      # indices and weights need nothing from the host
    fusable = True        # the seeds' batches are drawn and weighted alike
    equal_weights = True  # the trainer logs weight_stats' values for equal weights, uncomputed

    def __init__(self, cfg=None, **parts):
        """Uniform replay reads no key and learns nothing from the TD errors."""

    def weights(self, idx, batch, agent) -> torch.Tensor:
        n = batch["reward"].shape[0]
        return torch.full((n,), 1.0 / n, device=batch["reward"].device)
