"""Sum trees over a fixed number of leaves: O(log n) priority updates and proportional sampling,
for one tree or for a stack of trees (a population's members) updated and searched together."""

from __future__ import annotations

import numpy as np


class SumTree:
    """Binary trees in one array whose internal nodes hold the sum of their children.

    Node k has children 2k and 2k+1. One tree of ``offset`` leaves (the capacity padded to a
    power of two) has its root at node 1 and leaf ``i`` at ``offset + i``. A stack of ``trees``
    trees is one larger tree of that shape whose subtrees ``depth`` levels above its leaves are
    the trees: tree k is rooted at node ``R + k`` (``R`` the number of trees padded to a power
    of two) and its leaf i is node ``(R + k) * offset + i``. Every tree's nodes are then found
    by the same arithmetic as one tree's, so updates and searches walk all trees' batches up or
    down together, one numpy operation per level whatever the number of trees, and each tree's
    sums are the same float64 operations, in the same order, as a tree of its own.

    With one tree, indices are ``[B]``; with several, ``[T, B]`` for the ``T`` trees picked by
    ``rows`` (``[T, 1]``, default every tree). ``SumTree.row`` is one tree of a stack, sharing
    its memory.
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
        first_root = 1 << max(0, (self.trees - 1).bit_length())
        self.roots = first_root + np.arange(self.trees)  # each tree's root node
        # Node 0 is unused, and so are the nodes above the trees' roots and those right of the
        # last tree at each level: never written, so their zeroed pages are never touched, and
        # the resident memory is the trees' own. The last tree's last leaf ends the array.
        self.nodes = np.zeros((first_root + self.trees) * self.offset, dtype=np.float64)

    def row(self, tree: int) -> SumTree:
        """Tree ``tree`` of this stack as a one-tree ``SumTree`` over the same memory: what
        either writes, the other reads."""
        view = SumTree.__new__(SumTree)
        view.capacity, view.offset, view.depth = self.capacity, self.offset, self.depth
        view.trees = 1
        view.roots = self.roots[tree : tree + 1]
        view.nodes = self.nodes
        return view

    def _picked_roots(self, rows: np.ndarray | None) -> np.ndarray | int:
        # One tree: its root as a plain int, so its indices keep their [B] shape.
        if self.trees == 1:
            return int(self.roots[0])
        return self.roots[:, None] if rows is None else self.roots[np.asarray(rows)]

    @property
    def total(self) -> float:
        """Sum of all leaf priorities (of the one tree)."""
        if self.trees != 1:
            raise ValueError(f"total of a stack of {self.trees} trees: use totals")
        return float(self.nodes[self.roots[0]])

    def totals(self, rows: np.ndarray | None = None) -> np.ndarray:
        """Each tree's sum of leaf priorities, ``[T, 1]`` (the trees ``rows``, default all)."""
        picked = self.roots if rows is None else self.roots[np.asarray(rows).reshape(-1)]
        return self.nodes[picked][:, None]

    def get(self, indices: np.ndarray | int, rows: np.ndarray | None = None) -> np.ndarray:
        """Priorities of the given leaves."""
        return self.nodes[np.asarray(indices) + self._picked_roots(rows) * self.offset]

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
        nodes = self.nodes
        node = indices + self._picked_roots(rows) * self.offset
        nodes[node] = priorities
        for _ in range(self.depth):
            node >>= 1
            # Recomputing (not incrementing) the parent makes duplicate indices harmless.
            nodes[node] = nodes[2 * node] + nodes[2 * node + 1]

    def find(self, values: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        """Leaf index for each prefix-sum value in [0, total): the leaf whose interval holds it."""
        values = np.array(values, dtype=np.float64, copy=True)
        if self.trees == 1:
            values = values.reshape(-1)
        nodes = self.nodes
        roots = self._picked_roots(rows)
        node = np.broadcast_to(roots, values.shape).astype(np.int64)
        for _ in range(self.depth):
            left = 2 * node
            left_sum = nodes[left]
            # Never step into an empty right subtree: rounding can push a value past the left
            # sum by an ulp, and an empty leaf (an unfilled replay slot) must never be drawn.
            go_right = (values >= left_sum) & (nodes[left + 1] > 0.0)
            values -= np.where(go_right, left_sum, 0.0)
            node = left + go_right
        return node - roots * self.offset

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
