"""Prioritized experience replay, proportional variant (Schaul et al. 2015):
P(i) = p_i / sum_j p_j with p_i = (|delta_i| + eps)^alpha; importance weights
(N P(i))^-beta normalised by their batch max; new transitions at the running max."""
from __future__ import annotations

from typing import Dict

import numpy as np
import torch

from discor_platform.weighting.base import Weighting
from discor_platform.weighting.sum_tree import SumTree


class PER(Weighting):
    def __init__(self, cfg, capacity: int, total_steps: int):
        self.alpha, self.beta0, self.eps = float(cfg.alpha), float(cfg.beta0), float(cfg.eps)
        self.anneal = bool(cfg.anneal_beta)
        self.anneal_steps = int(cfg.beta_anneal_steps or total_steps)
        self.reduce = cfg.critic_reduce
        self._init_priorities(capacity)
        self.beta = self.beta0
        self.size = 0  # leaves [0, size) may hold transitions (per-task rings leave gaps)
        self.stored = np.zeros(capacity, bool)
        self.n = 0     # transitions stored: the N of the importance weights

    def _init_priorities(self, capacity: int) -> None:
        self.tree = SumTree(capacity)
        self.max_priority = 1.0

    def beta_at(self, step: int) -> float:
        if not self.anneal:
            return self.beta0
        return self.beta0 + (1.0 - self.beta0) * min(1.0, step / self.anneal_steps)

    def on_add(self, idx: np.ndarray) -> None:
        self.tree.set(idx, self.max_priority)
        self.size = max(self.size, int(np.max(idx)) + 1)
        self.n += int((~self.stored[idx]).sum())
        self.stored[idx] = True

    def sample(self, replay, batch_size: int, rng: np.random.Generator, step: int) -> np.ndarray:
        self.beta = self.beta_at(step)
        return self.tree.sample(batch_size, rng, self.size)

    def importance_weights(self, idx: np.ndarray) -> np.ndarray:
        prob = self.tree.get(idx) / self.tree.total
        w = (self.n * prob) ** (-self.beta)
        return w / w.max()

    def weights(self, idx, batch, agent) -> torch.Tensor:
        w = self.importance_weights(idx)
        # The agents' loss is sum_b w_b delta_b^2; (w / B) makes it PER's mean of w delta^2.
        return torch.as_tensor(w / len(w), dtype=torch.float32, device=batch["reward"].device)

    def observe(self, idx, batch, info, agent) -> Dict[str, torch.Tensor]:
        td = info["td_error"].abs()  # [n_critics, B]
        td = td.max(0).values if self.reduce == "max" else td.mean(0)
        priority = (td.double().cpu().numpy() + self.eps) ** self.alpha
        self.tree.set(idx, priority)
        self.max_priority = max(self.max_priority, float(priority.max()))
        p = torch.as_tensor(priority)
        return {"per_beta": torch.tensor(self.beta), "per_priority_mean": p.mean(),
                "per_priority_max": torch.tensor(self.max_priority)}

    def state_dict(self) -> dict:
        return {"leaves": torch.from_numpy(self.tree.leaves(self.size)), "max_priority": self.max_priority,
                "beta": self.beta, "stored": torch.from_numpy(self.stored[: self.size].copy())}

    def load_state_dict(self, state: dict) -> None:
        self.tree.load_leaves(state["leaves"].numpy())
        self.size = len(state["leaves"])
        self.stored[:] = False
        self.stored[: self.size] = state["stored"].numpy() if "stored" in state else True
        self.n = int(self.stored.sum())
        self.max_priority, self.beta = float(state["max_priority"]), float(state["beta"])
