"""Exact mode (Fu et al.'s ``WeightedExactFQI``): every (s, a) of a known MDP is available
and its backup is computed exactly, so there is nothing to collect. One trainer step is one
FQI iteration; the weighting alone decides the training distribution over the table."""
from __future__ import annotations

import numpy as np
import torch


class ExactTable:
    """The 'replay' of exact mode: all S*A pairs, row s*A + a, fixed for the whole run."""

    def __init__(self, mdp):
        self.mdp = mdp
        S, A = mdp.n_states, mdp.n_actions
        self.state = np.repeat(np.arange(S), A)
        self.action = np.tile(np.arange(A), S)

    def __len__(self) -> int:
        return len(self.state)

    def can_sample(self, batch_size: int) -> bool:
        return True  # every fit sees the whole table; batch_size is unused

    def get(self, idx: np.ndarray, device) -> dict:
        return {"state": torch.as_tensor(self.state[idx], device=device),
                "action": torch.as_tensor(self.action[idx], device=device)}

    def state_dict(self) -> dict:
        return {}  # a pure function of the MDP

    def load_state_dict(self, state: dict) -> None:
        pass


class ExactSource:
    def start(self) -> None:
        pass

    def collect(self, agent, step: int):
        return 1, [], []  # one FQI iteration; the table is complete from the start

    def state_dict(self) -> dict:
        return {}

    def load_state_dict(self, state: dict) -> None:
        pass

    def close(self) -> None:
        pass
