"""A vectorised sum tree over priorities: O(log N) batched updates and stratified
sampling, with no Python loop over the batch (only over the tree's ~20 levels)."""
from __future__ import annotations

import numpy as np


class SumTree:
    def __init__(self, capacity: int):
        self.capacity = int(capacity)
        self.leaf0 = 1 << max(0, int(np.ceil(np.log2(max(self.capacity, 1)))))  # first leaf index
        self.depth = int(np.log2(self.leaf0))
        self.tree = np.zeros(2 * self.leaf0, np.float64)  # node 1 is the root; float64 keeps sums exact enough

    @property
    def total(self) -> float:
        return float(self.tree[1])

    def get(self, idx: np.ndarray) -> np.ndarray:
        return self.tree[self.leaf0 + np.asarray(idx)]

    def set(self, idx: np.ndarray, priority: np.ndarray) -> None:
        idx = np.asarray(idx, np.int64)
        priority = np.broadcast_to(np.asarray(priority, np.float64), idx.shape)
        # Repeated indices: the last write wins, as in a sequential loop.
        last = len(idx) - 1 - np.unique(idx[::-1], return_index=True)[1]
        idx, priority = idx[last], priority[last]
        nodes = self.leaf0 + idx
        self.tree[nodes] = priority
        for _ in range(self.depth):
            # A parent listed twice is written twice with the same sum: no dedup needed.
            nodes = nodes >> 1
            self.tree[nodes] = self.tree[2 * nodes] + self.tree[2 * nodes + 1]

    def find(self, mass: np.ndarray) -> np.ndarray:
        """Leaf i with prefix_sum(<i) <= mass < prefix_sum(<=i), for each mass in [0, total)."""
        mass = np.asarray(mass, np.float64).copy()
        nodes = np.ones(len(mass), np.int64)
        for _ in range(self.depth):
            left = self.tree[2 * nodes]
            right = mass >= left
            mass -= left * right
            nodes = 2 * nodes + right
        return nodes - self.leaf0

    def sample(self, n: int, rng: np.random.Generator, size: int) -> np.ndarray:
        """Stratified: one draw from each of n equal slices of the total mass."""
        bounds = self.total * (np.arange(n) + rng.random(n)) / n
        # Rounding in the partial sums can push a draw at the very top past the filled
        # leaves (all of which have priority > 0); it then takes the last one.
        return np.minimum(self.find(bounds), size - 1)

    def leaves(self, size: int) -> np.ndarray:
        return self.tree[self.leaf0:self.leaf0 + size].copy()

    def load_leaves(self, priorities: np.ndarray) -> None:
        self.tree[:] = 0.0
        self.tree[self.leaf0:self.leaf0 + len(priorities)] = priorities
        for level in range(self.depth - 1, -1, -1):
            lo, hi = 1 << level, 1 << (level + 1)
            self.tree[lo:hi] = self.tree[2 * lo:2 * hi:2] + self.tree[2 * lo + 1:2 * hi:2]
