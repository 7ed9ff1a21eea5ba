"""Uniform replay: indices uniform over the buffer, every weight 1/B."""
from __future__ import annotations

from typing import Dict

import numpy as np
import torch


class Uniform:
    equal_weights = True  # the trainer logs weight_stats' values for equal weights, uncomputed

    @classmethod
    def build(cls, cfg, **parts):
        return cls()

    def on_add(self, idx: np.ndarray) -> None:
        pass

    def sample(self, replay, batch_size: int, rng: np.random.Generator, step: int) -> np.ndarray:
        return replay.sample_uniform(rng, batch_size)

    def weights(self, idx, batch, agent) -> torch.Tensor:
        n = batch["reward"].shape[0]
        return torch.full((n,), 1.0 / n, device=batch["reward"].device)

    def observe(self, idx, batch, info, agent) -> Dict[str, torch.Tensor]:
        """Uniform replay learns nothing from the TD errors."""
        return {}

    def state_dict(self) -> dict:
        return {}

    def load_state_dict(self, state: dict) -> None:
        pass
