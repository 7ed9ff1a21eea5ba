"""Prioritized experience replay, proportional variant (Schaul et al. 2015):
P(i) = p_i / sum_j p_j with p_i = (|delta_i| + eps)^alpha; importance weights
(N P(i))^-beta normalised by their batch max; new transitions at the running max. ``PER``
keeps the priorities in the host's sum tree; ``DevicePER`` beside a DeviceReplay, on its device."""
from __future__ import annotations

from typing import Dict

import numpy as np
import torch

from discor_platform.replay.device import DeviceReplay
from discor_platform.replay.staging import Staging
from discor_platform.weighting.base import Weighting
from discor_platform.weighting.sum_tree import SumTree


class PER(Weighting):
    on_device = True  # beside a DeviceReplay its priorities live on the device (DevicePER, below)
    fusable = True    # each seed keeps its own priorities; the fused agent gives their TD errors

    @classmethod
    def build(cls, cfg, *, replay, total_steps, **parts) -> "PER":
        """The host's sum tree, or beside a DeviceReplay the priorities on its device (DevicePER)."""
        if cls is PER and isinstance(replay, DeviceReplay):
            return DevicePER.build(cfg, replay=replay, total_steps=total_steps)
        return cls(cfg, replay.capacity, total_steps)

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

    def observe(self, idx, batch, info, agent, carry=None) -> Dict[str, torch.Tensor]:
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


class DevicePER(PER):
    """Prioritized replay with its priorities on the learner's device, for a ``DeviceReplay``:
    the same distribution as ``PER`` (above) with nothing copied to the host per
    learning step. Instead of a sum tree, a draw takes the prefix sums of the priorities
    (one cumsum, O(N) but a single kernel on a GPU) and finds each stratified mass by binary
    search: leaf i with prefix(<i) <= mass < prefix(<=i), as SumTree.find. The prefix sums are
    of the priorities in fixed point (int64, the total below 2^61): integer sums are exact in
    any order, so the draw is the same on every device and under torch's deterministic mode,
    which has no deterministic floating-point cumsum on CUDA. New transitions' priorities go to
    the device in the replay's copy of their rows (replay/staging.py), so every read or write of
    the priorities first flushes that copy. The checkpoint format is PER's, so either class
    reads the other's state."""
    on_device = True  # what it is for (a claim is each class's own: weighting/base.py)
    fusable = True

    @classmethod
    def build(cls, cfg, *, replay: DeviceReplay, total_steps, **parts) -> "DevicePER":
        """PER's priorities beside ``replay``, on its device (PER.build picks this class for a DeviceReplay)."""
        return cls(cfg, replay.capacity, total_steps, replay.device, replay)

    def __init__(self, cfg, capacity: int, total_steps: int, device: torch.device, replay: DeviceReplay = None):
        """``replay``: whose copies carry the new rows' priorities (None: a staging of its own)."""
        self.device = torch.device(device)
        self.replay, self._own_staging = replay, Staging(self.device)
        super().__init__(cfg, capacity, total_steps)

    @property
    def staging(self) -> Staging:
        # looked up at each use: fusing seeds gives their replays one shared staging (staging.share)
        return self.replay.staging if self.replay is not None else self._own_staging

    def flush(self) -> None:
        self.staging.flush()

    def _init_priorities(self, capacity: int) -> None:  # in place of the host sum tree
        self.priority = torch.zeros(capacity, dtype=torch.float64, device=self.device)
        self.max_priority = torch.ones((), dtype=torch.float64, device=self.device)

    def on_add(self, idx: np.ndarray) -> None:
        # idx is the host's (ReplayBuffer.add): the bookkeeping of N stays on the host.
        self.staging.put(self._at_max, [np.asarray(idx, np.int64)], len(idx), len(self.stored))
        self.size = max(self.size, int(np.max(idx)) + 1)
        self.n += int((~self.stored[idx]).sum())
        self.stored[idx] = True

    def _at_max(self, arrays) -> None:
        """New rows (their indices on the device) start at the running maximum priority."""
        self.priority[arrays[0]] = self.max_priority

    def sample(self, replay, batch_size: int, rng, step: int) -> torch.Tensor:
        """Stratified: one draw from each of batch_size equal slices of the total mass; the
        uniforms come from the replay's device generator (``rng`` is the host's, unused)."""
        self.flush()
        self.beta = self.beta_at(step)
        prefix = torch.cumsum(self.fixed_point(), 0)
        u = torch.rand(batch_size, generator=replay.generator, device=self.device, dtype=torch.float64)
        mass = (prefix[-1].double() * (torch.arange(batch_size, device=self.device) + u) / batch_size).long()
        # As with the tree, rounding can push a top draw past the last leaf: it takes that leaf.
        return torch.searchsorted(prefix, mass, right=True).clamp_max(self.size - 1)

    def fixed_point(self) -> torch.Tensor:
        """The priorities as int64 multiples of 2^-e, e chosen on the device (no host sync) so that
        size * max_priority < 2^61; rounded up, so no positive priority becomes 0."""
        p = self.priority[: self.size]
        scale = torch.exp2(torch.floor(61.0 - torch.log2(self.max_priority * self.size)))
        return torch.ceil(p * scale).long()

    def importance_weights(self, idx: torch.Tensor) -> torch.Tensor:
        self.flush()
        prob = self.priority[idx] / self.priority[: self.size].sum()
        w = (self.n * prob) ** (-self.beta)
        return w / w.max()

    def weights(self, idx, batch, agent) -> torch.Tensor:
        w = self.importance_weights(idx)
        return (w / len(w)).float()  # PER.weights: the agents' sum_b w_b delta_b^2 is PER's mean

    def observe(self, idx, batch, info, agent, carry=None) -> Dict[str, torch.Tensor]:
        self.flush()
        td = info["td_error"].abs()
        td = td.max(0).values if self.reduce == "max" else td.mean(0)
        priority = (td.double() + self.eps) ** self.alpha
        # An index drawn twice gets the priority of its last occurrence (the tree's "last write
        # wins"): every copy writes that same value, so the order of the writes cannot matter.
        same = idx[:, None] == idx[None, :]
        last = (same * torch.arange(len(idx), device=self.device)).amax(1)
        self.priority[idx] = priority[last]
        self.max_priority = torch.maximum(self.max_priority, priority.max())
        # torch.full: a fill on the device, where the other metrics are (torch.tensor would copy)
        return {"per_beta": torch.full((), self.beta, device=self.device), "per_priority_mean": priority.mean(),
                "per_priority_max": self.max_priority.clone()}

    def state_dict(self) -> dict:
        self.flush()
        return {"leaves": self.priority[: self.size].cpu(), "max_priority": float(self.max_priority),
                "beta": self.beta, "stored": torch.from_numpy(self.stored[: self.size].copy())}

    def load_state_dict(self, state: dict) -> None:
        self.flush()  # what was staged before the load is superseded by it
        leaves = state["leaves"]
        self.priority.zero_()
        self.priority[: len(leaves)] = leaves.to(self.device)
        self.size = len(leaves)
        self.stored[:] = False
        self.stored[: self.size] = state["stored"].numpy() if "stored" in state else True
        self.n = int(self.stored.sum())
        self.max_priority = torch.tensor(float(state["max_priority"]), dtype=torch.float64, device=self.device)
        self.beta = float(state["beta"])
