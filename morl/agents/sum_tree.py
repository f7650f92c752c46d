"""A sum tree over a fixed number of leaves: O(log n) priority updates and proportional sampling."""

from __future__ import annotations

import numpy as np


class SumTree:
    """Binary tree in one array whose internal nodes hold the sum of their children.

    The leaves are padded to a power of two; leaf ``i`` lives at ``offset + i``. Updates and
    sampling are vectorised over a batch of indices: one numpy operation per tree level.
    """

    def __init__(self, capacity: int) -> None:
        if capacity < 1:
            raise ValueError(f"SumTree capacity must be >= 1, got {capacity}")
        self.capacity = int(capacity)
        self.offset = 1 << max(0, (self.capacity - 1).bit_length())
        self.depth = self.offset.bit_length() - 1
        # Node k has children 2k and 2k+1; the root is node 1 (node 0 is unused).
        self.nodes = np.zeros(2 * self.offset, dtype=np.float64)

    @property
    def total(self) -> float:
        """Sum of all leaf priorities."""
        return float(self.nodes[1])

    def get(self, indices: np.ndarray | int) -> np.ndarray:
        """Priorities of the given leaves."""
        return self.nodes[self.offset + np.asarray(indices)]

    def update(self, indices: np.ndarray, priorities: np.ndarray) -> None:
        """Set leaf priorities (non-negative, finite) and recompute the sums above them."""
        indices = np.asarray(indices, dtype=np.int64).reshape(-1)
        priorities = np.asarray(priorities, dtype=np.float64).reshape(-1)
        if indices.shape != priorities.shape:
            raise ValueError(
                f"{indices.size} indices but {priorities.size} priorities; they must match"
            )
        if indices.size == 0:
            return
        if indices.min() < 0 or indices.max() >= self.capacity:
            raise IndexError(f"leaf index out of range 0..{self.capacity - 1}")
        if not np.all(np.isfinite(priorities)) or priorities.min() < 0:
            raise ValueError("priorities must be finite and >= 0")
        nodes = self.nodes
        node = indices + self.offset
        nodes[node] = priorities
        for _ in range(self.depth):
            node >>= 1
            # Recomputing (not incrementing) the parent makes duplicate indices harmless.
            nodes[node] = nodes[2 * node] + nodes[2 * node + 1]

    def find(self, values: np.ndarray) -> np.ndarray:
        """Leaf index for each prefix-sum value in [0, total): the leaf whose interval holds it."""
        values = np.array(values, dtype=np.float64, copy=True).reshape(-1)
        nodes = self.nodes
        node = np.ones(values.shape, dtype=np.int64)
        for _ in range(self.depth):
            left = 2 * node
            left_sum = nodes[left]
            # Never step into an empty right subtree: rounding can push a value past the left
            # sum by an ulp, and an empty leaf (an unfilled replay slot) must never be drawn.
            go_right = (values >= left_sum) & (nodes[left + 1] > 0.0)
            values -= np.where(go_right, left_sum, 0.0)
            node = left + go_right
        return node - self.offset

    def sample(
        self, batch_size: int, rng: np.random.Generator, stratified: bool = True
    ) -> np.ndarray:
        """Proportional sample of ``batch_size`` leaves: stratified, one from each of
        ``batch_size`` equal slices of the total; otherwise independent draws (with
        replacement), each leaf with probability priority / total."""
        total = self.total
        if total <= 0.0:
            raise ValueError("cannot sample from a sum tree whose priorities are all zero")
        if not stratified:
            return self.find(rng.random(batch_size) * total)
        bounds = (np.arange(batch_size) + rng.random(batch_size)) * (total / batch_size)
        return self.find(bounds)
