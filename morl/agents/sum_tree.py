"""Sum trees over a fixed number of leaves: O(log n) priority updates and proportional sampling,
for one tree or for a stack of trees (a population's members) updated and searched together."""

from __future__ import annotations

import numpy as np


class SumTree:
    """Binary trees in one array whose internal nodes hold the sum of their children.

    ``trees`` trees of one capacity share a ``[trees, 2 * offset]`` array, one row per tree.
    The leaves are padded to a power of two; leaf ``i`` lives at ``offset + i``. Updates and
    searches are vectorised over a batch of indices, and over the trees: one numpy operation per
    tree level whatever the number of trees, so a population's members cost one call, not one
    each. A tree's results do not depend on the others in its stack: each row's sums are the
    same float64 operations in the same order as a tree of its own.

    With one tree, indices are ``[B]``; with several, ``[T, B]`` for ``T`` rows picked by
    ``rows`` (default: every tree). ``SumTree.row`` is one tree of a stack, sharing its memory.
    """

    def __init__(self, capacity: int, trees: int = 1) -> None:
        if capacity < 1:
            raise ValueError(f"SumTree capacity must be >= 1, got {capacity}")
        if trees < 1:
            raise ValueError(f"SumTree needs at least one tree, got {trees}")
        self.capacity = int(capacity)
        self.offset = 1 << max(0, (self.capacity - 1).bit_length())
        self.depth = self.offset.bit_length() - 1
        self.trees = int(trees)
        # Node k has children 2k and 2k+1; the root is node 1 (node 0 is unused).
        self.nodes = np.zeros((self.trees, 2 * self.offset), dtype=np.float64)
        self._all_rows = np.arange(self.trees)[:, None]

    def row(self, tree: int) -> SumTree:
        """Tree ``tree`` of this stack as a one-tree ``SumTree`` over the same memory: what
        either writes, the other reads."""
        view = SumTree.__new__(SumTree)
        view.capacity, view.offset, view.depth = self.capacity, self.offset, self.depth
        view.trees = 1
        view.nodes = self.nodes[tree : tree + 1]
        view._all_rows = np.zeros((1, 1), dtype=np.int64)
        return view

    def _at(self, nodes: np.ndarray, rows: np.ndarray | None) -> tuple | np.ndarray:
        # The index of in-tree node ids: a plain 1-D index for a single tree (the solo run's
        # fast path), (row, node) pairs broadcast over the batch for a stack.
        if self.trees == 1:
            return nodes
        return (self._all_rows if rows is None else rows, nodes)

    def _view(self) -> np.ndarray:
        return self.nodes[0] if self.trees == 1 else self.nodes

    @property
    def total(self) -> float:
        """Sum of all leaf priorities (of the one tree)."""
        if self.trees != 1:
            raise ValueError(f"total of a stack of {self.trees} trees: use totals")
        return float(self.nodes[0, 1])

    def totals(self, rows: np.ndarray | None = None) -> np.ndarray:
        """Each tree's sum of leaf priorities, ``[T, 1]`` (the trees ``rows``, default all)."""
        picked = self._all_rows if rows is None else rows
        return self.nodes[picked.reshape(-1), 1][:, None]

    def get(self, indices: np.ndarray | int, rows: np.ndarray | None = None) -> np.ndarray:
        """Priorities of the given leaves."""
        return self._view()[self._at(self.offset + np.asarray(indices), rows)]

    def update(
        self, indices: np.ndarray, priorities: np.ndarray, rows: np.ndarray | None = None
    ) -> None:
        """Set leaf priorities (non-negative, finite) and recompute the sums above them."""
        indices = np.asarray(indices, dtype=np.int64)
        priorities = np.asarray(priorities, dtype=np.float64)
        if self.trees == 1:
            indices, priorities = indices.reshape(-1), priorities.reshape(-1)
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
        nodes = self._view()
        node = indices + self.offset
        nodes[self._at(node, rows)] = priorities
        for _ in range(self.depth):
            node >>= 1
            # Recomputing (not incrementing) the parent makes duplicate indices harmless.
            left = 2 * node
            nodes[self._at(node, rows)] = (
                nodes[self._at(left, rows)] + nodes[self._at(left + 1, rows)]
            )

    def find(self, values: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        """Leaf index for each prefix-sum value in [0, total): the leaf whose interval holds it."""
        values = np.array(values, dtype=np.float64, copy=True)
        if self.trees == 1:
            values = values.reshape(-1)
        nodes = self._view()
        node = np.ones(values.shape, dtype=np.int64)
        for _ in range(self.depth):
            left = 2 * node
            left_sum = nodes[self._at(left, rows)]
            # Never step into an empty right subtree: rounding can push a value past the left
            # sum by an ulp, and an empty leaf (an unfilled replay slot) must never be drawn.
            go_right = (values >= left_sum) & (nodes[self._at(left + 1, rows)] > 0.0)
            values -= np.where(go_right, left_sum, 0.0)
            node = left + go_right
        return node - self.offset

    def sample(
        self, batch_size: int, rng: np.random.Generator, stratified: bool = True
    ) -> np.ndarray:
        """Proportional sample of ``batch_size`` leaves of the one tree (see
        ``prefix_values``)."""
        return self.find(prefix_values(self.total, batch_size, rng, stratified))


def prefix_values(
    total: float, batch_size: int, rng: np.random.Generator, stratified: bool = True
) -> np.ndarray:
    """The prefix sums that a proportional sample of ``batch_size`` leaves looks up:
    stratified, one from each of ``batch_size`` equal slices of ``total``; otherwise
    independent draws (with replacement), each leaf with probability priority / total."""
    if total <= 0.0:
        raise ValueError("cannot sample from a sum tree whose priorities are all zero")
    if not stratified:
        return rng.random(batch_size) * total
    return (np.arange(batch_size) + rng.random(batch_size)) * (total / batch_size)
