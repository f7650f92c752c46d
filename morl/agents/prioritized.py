"""Proportional prioritized replay (Schaul et al., 2016) on a sum tree."""

from __future__ import annotations

import numpy as np

from morl.agents.replay import Batch, ReplayBuffer
from morl.agents.sum_tree import SumTree
from morl.agents.td_loss import td_loss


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
        self.tree = SumTree(self.capacity)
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

    def _flush(self) -> None:
        if self._num_pending:
            slots = self._pending[: self._num_pending]
            entry = self.max_priority**self.alpha if self.initial is None else self.initial
            self.tree.update(slots, np.full(slots.shape, entry))
            self._num_pending = 0

    def sample_indices(self, rng: np.random.Generator) -> np.ndarray:
        """Indices drawn with probability proportional to priority**alpha."""
        self._flush()
        return self.tree.sample(self.batch_size, rng, self.stratified)

    def _set_importance_weights(self, batch: Batch, beta: float) -> None:
        """w_i = (N * P(i))**(-beta), normalised by the largest weight of the batch."""
        probabilities = self.tree.get(batch.indices) / self.tree.total
        weights = (self.size * probabilities) ** (-beta)
        batch.weights[:] = weights / weights.max()

    def update_priorities(self, indices: np.ndarray, td_errors: np.ndarray) -> None:
        """Set the priorities of sampled transitions from their TD errors: the absolute error,
        or with ``source="td_loss"`` its unreduced loss (Huber with delta 1, or squared)."""
        errors = np.abs(np.asarray(td_errors, dtype=np.float64))
        if self.source == "td_loss":
            errors = td_loss(errors, self.loss)
        priorities = errors + self.eps
        self.max_priority = max(self.max_priority, float(priorities.max()))
        self.tree.update(indices, priorities**self.alpha)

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
