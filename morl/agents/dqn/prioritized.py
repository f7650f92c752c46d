"""Proportional prioritized replay (Schaul et al., 2016) on a sum tree."""

from __future__ import annotations

import numpy as np

from morl.agents.dqn.td_loss import td_loss
from morl.agents.replay import Batch, ReplayBuffer
from morl.agents.sum_tree import SumTree, prefix_values


class PrioritizedReplayBuffer(ReplayBuffer):
    """Samples transition i with probability p_i**alpha / sum_k p_k**alpha.

    By default (Schaul et al.) p_i is the transition's absolute TD error, new transitions enter
    at the largest priority seen so far, so each is replayed at least about once, and
    importance-sampling weights (N * P(i))**-beta are divided by their maximum in the batch,
    which keeps the step size bounded by the unweighted one. ReinforcementLearning.jl's
    prioritized DQN, which the thesis ran, differs in three options: ``source="td_loss"`` (p_i
    is the transition's unreduced TD loss), a fixed ``initial`` sampling weight for new
    transitions, and independent draws (``stratified=False``) where Schaul et al. draw one from
    each slice of the total; its importance weights have this form, at a fixed beta (the
    learner's priority_beta_start and priority_beta_end).
    """

    # The sum tree's two float64 nodes per leaf (up to twice the leaves, rounded to a power of
    # two) and the pending slot index.
    OVERHEAD_BYTES = 2 * 2 * 8 + 8

    def __init__(
        self,
        capacity: int,
        obs_shape: tuple[int, ...],
        reward_dim: int,
        batch_size: int,
        alpha: float = 0.6,
        eps: float = 1e-6,
        obs_dtype: np.dtype | type = np.float32,
        per_objective_discounts: bool = False,
        source: str = "td_error",
        loss: str = "huber",
        initial: float | None = None,
        stratified: bool = True,
    ) -> None:
        super().__init__(
            capacity,
            obs_shape,
            reward_dim,
            batch_size,
            obs_dtype,
            per_objective_discounts=per_objective_discounts,
        )
        self.alpha = float(alpha)
        self.eps = float(eps)
        self.source, self.loss = source, loss
        self.initial = None if initial is None else float(initial)
        self.stratified = bool(stratified)
        self.tree = SumTree(self.capacity)  # or one row of a population's stack (use_tree)
        self.max_priority = 1.0  # in the priority's units, before the alpha exponent
        # New slots wait here and enter the tree in one vectorised update before the next sample.
        self._pending = np.zeros(self.capacity, dtype=np.int64)
        self._num_pending = 0

    def add(
        self,
        obs: np.ndarray,
        action: int,
        reward: np.ndarray,
        next_obs: np.ndarray,
        discount: float | np.ndarray,
    ) -> int:
        slot = super().add(obs, action, reward, next_obs, discount)
        if self._num_pending < self.capacity:
            self._pending[self._num_pending] = slot
            self._num_pending += 1
        else:  # more adds than slots since the last sample: flush, then queue.
            self._flush()
            self._pending[0] = slot
            self._num_pending = 1
        return slot

    def use_tree(self, tree: SumTree) -> None:
        """Keep the priorities in ``tree`` from now on (one row of a population's stacked
        tree, ``SumTree.row``), with the ones held so far."""
        if tree.capacity != self.capacity or tree.trees != 1:
            raise ValueError(
                f"a replay of capacity {self.capacity} needs one tree of that capacity, "
                f"got {tree.trees} of capacity {tree.capacity}"
            )
        leaves = np.arange(self.capacity)
        tree.update(leaves, self.tree.get(leaves))
        self.tree = tree

    def entry_priority(self) -> float:
        """The sampling weight a new transition enters the tree at."""
        return self.max_priority**self.alpha if self.initial is None else self.initial

    def _flush(self) -> None:
        if self._num_pending:
            slots = self._pending[: self._num_pending]
            self.tree.update(slots, np.full(slots.shape, self.entry_priority()))
            self._num_pending = 0

    def sample_indices(self, rng: np.random.Generator) -> np.ndarray:
        """Indices drawn with probability proportional to priority**alpha."""
        self._flush()
        return self.tree.sample(self.batch_size, rng, self.stratified)

    def _set_importance_weights(self, batch: Batch, beta: float) -> None:
        leaves = self.tree.get(batch.indices)
        batch.weights[:] = importance_weights(leaves, self.tree.total, self.size, beta)

    def update_priorities(self, indices: np.ndarray, td_errors: np.ndarray) -> None:
        """Set the priorities of sampled transitions from their TD errors: the absolute error,
        or with ``source="td_loss"`` its unreduced loss (Huber with delta 1, or squared)."""
        priorities = self.priorities_of(td_errors)
        self.max_priority = max(self.max_priority, float(priorities.max()))
        self.tree.update(indices, priorities**self.alpha)

    def priorities_of(self, td_errors: np.ndarray) -> np.ndarray:
        """The priorities (before the alpha exponent) of TD errors of any shape."""
        errors = np.abs(np.asarray(td_errors, dtype=np.float64))
        if self.source == "td_loss":
            errors = td_loss(errors, self.loss)
        return errors + self.eps

    def state_dict(self) -> dict:
        self._flush()
        state = super().state_dict()
        state["priorities"] = self.tree.get(np.arange(self.size)).copy()
        state["max_priority"] = self.max_priority
        return state

    def load_state_dict(self, state: dict) -> None:
        super().load_state_dict(state)
        self.tree.update(np.arange(int(state["size"])), state["priorities"])
        self.max_priority = float(state["max_priority"])
        self._num_pending = 0


def importance_weights(
    leaves: np.ndarray, totals: float | np.ndarray, sizes: int | np.ndarray, beta: float
) -> np.ndarray:
    """w_i = (N * P(i))**(-beta), P(i) = leaf_i / total, normalised by the largest weight of
    each batch (the last axis); ``totals`` and ``sizes`` broadcast against ``leaves``."""
    weights = (sizes * (leaves / totals)) ** (-beta)
    return weights / weights.max(axis=-1, keepdims=True)


class StackedPrioritizedReplay:
    """The prioritized replays of a population's members with their priorities in one stacked
    sum tree: each member draws the minibatch its own ``sample`` would draw (its own random
    numbers, indices and importance weights) and sets the priorities its own
    ``update_priorities`` would set, while the tree is searched and updated once per level for
    all of them."""

    def __init__(self, buffers: list[PrioritizedReplayBuffer]) -> None:
        # What the stacked calls take from buffer 0 for all: the tree's shape, the batch, and
        # how TD errors become priorities and prefix sums.
        def settings(b: PrioritizedReplayBuffer) -> tuple:
            return (b.capacity, b.batch_size, b.alpha, b.eps, b.source, b.loss, b.stratified)

        for index, buffer in enumerate(buffers):
            if settings(buffer) != settings(buffers[0]):
                raise ValueError(f"replay {index} has other settings than replay 0")
        first = buffers[0]
        self.buffers = buffers
        self.tree = SumTree(first.capacity, trees=len(buffers))
        for k, buffer in enumerate(buffers):
            buffer.use_tree(self.tree.row(k))

    def sample(self, members: list[int], rngs: list[np.random.Generator], beta: float) -> None:
        """Fill the minibatch of each buffer in ``members`` (their random streams ``rngs``)."""
        buffers = [self.buffers[k] for k in members]
        if any(buffer.size == 0 for buffer in buffers):
            raise ValueError("cannot sample from an empty replay buffer")
        rows = np.asarray(members)[:, None]
        self._flush(buffers, rows)
        totals = self.tree.totals(rows)
        values = np.stack(
            [
                prefix_values(float(total), buffer.batch_size, rng, buffer.stratified)
                for total, buffer, rng in zip(totals[:, 0], buffers, rngs, strict=True)
            ]
        )
        indices = self.tree.find(values, rows).reshape(values.shape)  # [T, B], also for T = 1
        for buffer, chosen in zip(buffers, indices, strict=True):
            buffer._gather(chosen)
        sizes = np.array([[buffer.size] for buffer in buffers])
        weights = importance_weights(self.tree.get(indices, rows), totals, sizes, beta)
        for buffer, row in zip(buffers, weights, strict=True):
            buffer.batch.weights[:] = row

    def update_priorities(
        self, members: list[int], indices: np.ndarray, td_errors: np.ndarray
    ) -> None:
        """Each member's ``update_priorities(indices[k], td_errors[k])``, in one tree update."""
        buffers = [self.buffers[k] for k in members]
        priorities = buffers[0].priorities_of(td_errors)
        for buffer, row in zip(buffers, priorities, strict=True):
            buffer.max_priority = max(buffer.max_priority, float(row.max()))
        self.tree.update(indices, priorities ** buffers[0].alpha, np.asarray(members)[:, None])

    def _flush(self, buffers: list[PrioritizedReplayBuffer], rows: np.ndarray) -> None:
        # Members that step in lockstep have the same slots pending; otherwise one by one.
        first = buffers[0]
        count = first._num_pending
        slots = first._pending[:count]
        if any(
            b._num_pending != count or not np.array_equal(b._pending[:count], slots)
            for b in buffers
        ):
            for buffer in buffers:
                buffer._flush()
            return
        if count:
            entries = np.array([[buffer.entry_priority()] for buffer in buffers])
            self.tree.update(
                np.broadcast_to(slots, (len(buffers), count)),
                np.broadcast_to(entries, (len(buffers), count)),
                rows,
            )
            for buffer in buffers:
                buffer._num_pending = 0
