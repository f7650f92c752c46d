"""Uniform experience replay in preallocated numpy arrays."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import torch

from morl.limits import LimitError, replay_problem


@dataclass
class Batch:
    """A sampled minibatch. The arrays are reused by the next ``sample`` call: copy to keep.

    ``discounts`` is the bootstrap factor of each transition: gamma**k for a k-step return that
    ends in a live or truncated state, 0 for one that ends in a terminal state ([B, d] when each
    objective has its own discount).
    """

    indices: np.ndarray  # int64 [B]
    obs: np.ndarray  # [B, *obs_shape]
    actions: np.ndarray  # [B, *action_shape]: int64 indices, or float32 continuous actions
    rewards: np.ndarray  # float32 [B, d] (vector rewards, summed discounted over the k steps)
    next_obs: np.ndarray  # [B, *obs_shape]
    discounts: np.ndarray  # float32 [B], or [B, d] with a discount per objective
    weights: np.ndarray  # float32 [B] importance-sampling weights (ones for uniform replay)


def discounts_per_objective(discounts: Any, rewards: Any) -> Any:
    """Bootstrap factors shaped like the vector ``rewards`` ([..., d], numpy or torch): as
    stored where each objective has its own discount, else one per transition across d."""
    return discounts if discounts.ndim == rewards.ndim else discounts[..., None]


def transition_bytes(
    obs_shape: tuple[int, ...],
    reward_dim: int,
    action_shape: tuple[int, ...] = (),
    obs_dtype: np.dtype | type = np.float32,
    action_dtype: np.dtype | type = np.int64,
    per_objective_discounts: bool = False,
) -> int:
    """The bytes one stored transition takes: observation and next observation, action,
    reward vector and discount(s)."""
    obs = int(np.prod(obs_shape, dtype=np.int64)) * np.dtype(obs_dtype).itemsize
    action = int(np.prod(action_shape, dtype=np.int64)) * np.dtype(action_dtype).itemsize
    discounts = reward_dim if per_objective_discounts else 1
    return 2 * obs + action + 4 * reward_dim + 4 * discounts


def replay_capacity(buffer_size: int | None, batch_size: int, total_steps: int) -> int:
    """The transitions a run's replay holds: ``buffer_size``, or where it is None every
    transition of the run (the thesis's ``capacity = duration``), and at least one batch."""
    return buffer_size or max(total_steps, batch_size)


class ReplayBuffer:
    """Ring buffer of transitions (obs, action, vector reward, next obs, discount).

    Actions are int64 indices by default; ``action_shape`` and ``action_dtype`` store continuous
    actions instead (e.g. ``(2,)`` and float32). ``per_objective_discounts`` stores a discount
    per objective, [reward_dim] per transition, instead of one. Everything is allocated once; ``sample`` gathers into preallocated batch arrays, so the
    training loop allocates nothing per step.
    """

    OVERHEAD_BYTES = 0
    """Bytes per transition that a subclass keeps beside the arrays (a sum tree, say)."""

    def __init__(
        self,
        capacity: int,
        obs_shape: tuple[int, ...],
        reward_dim: int,
        batch_size: int,
        obs_dtype: np.dtype | type = np.float32,
        action_shape: tuple[int, ...] = (),
        action_dtype: np.dtype | type = np.int64,
        per_objective_discounts: bool = False,
    ) -> None:
        if capacity < 1:
            raise ValueError(f"replay capacity must be >= 1, got {capacity}")
        if batch_size < 1:
            raise ValueError(f"batch_size must be >= 1, got {batch_size}")
        self.capacity = int(capacity)
        self.batch_size = int(batch_size)
        # Refused before the arrays exist: a buffer sized to a long run can need terabytes.
        per_transition = self.OVERHEAD_BYTES + transition_bytes(
            obs_shape, reward_dim, action_shape, obs_dtype, action_dtype, per_objective_discounts
        )
        problem = replay_problem(self.capacity, per_transition)
        if problem is not None:
            raise LimitError(problem)
        self.obs_shape = tuple(obs_shape)
        self.reward_dim = int(reward_dim)
        self.obs = np.zeros((self.capacity, *self.obs_shape), dtype=obs_dtype)
        self.next_obs = np.zeros_like(self.obs)
        self.action_shape = tuple(action_shape)
        self.actions = np.zeros((self.capacity, *self.action_shape), dtype=action_dtype)
        self.rewards = np.zeros((self.capacity, self.reward_dim), dtype=np.float32)
        discount_shape = (self.reward_dim,) if per_objective_discounts else ()
        self.discounts = np.zeros((self.capacity, *discount_shape), dtype=np.float32)
        self.position = 0
        self.size = 0
        self.batch = Batch(
            indices=np.zeros(self.batch_size, dtype=np.int64),
            obs=np.zeros((self.batch_size, *self.obs_shape), dtype=obs_dtype),
            actions=np.zeros((self.batch_size, *self.action_shape), dtype=action_dtype),
            rewards=np.zeros((self.batch_size, self.reward_dim), dtype=np.float32),
            next_obs=np.zeros((self.batch_size, *self.obs_shape), dtype=obs_dtype),
            discounts=np.zeros((self.batch_size, *discount_shape), dtype=np.float32),
            weights=np.ones(self.batch_size, dtype=np.float32),
        )

    def __len__(self) -> int:
        return self.size

    def add(
        self,
        obs: np.ndarray,
        action: int | np.ndarray,
        reward: np.ndarray,
        next_obs: np.ndarray,
        discount: float | np.ndarray,
    ) -> int:
        """Store one transition, overwriting the oldest when full; returns its slot."""
        slot = self.position
        self.obs[slot] = obs
        self.actions[slot] = action
        self.rewards[slot] = reward
        self.next_obs[slot] = next_obs
        self.discounts[slot] = discount
        self.position = slot + 1 if slot + 1 < self.capacity else 0
        if self.size < self.capacity:
            self.size += 1
        return slot

    def sample_indices(self, rng: np.random.Generator) -> np.ndarray:
        """Uniform indices over the stored transitions (with replacement)."""
        return rng.integers(0, self.size, size=self.batch_size)

    def sample(self, rng: np.random.Generator, beta: float = 1.0) -> Batch:
        """A minibatch drawn by ``sample_indices``, with importance weights for exponent
        ``beta`` (all 1 for uniform replay)."""
        if self.size == 0:
            raise ValueError("cannot sample from an empty replay buffer")
        indices = self.sample_indices(rng)
        batch = self._gather(indices)
        self._set_importance_weights(batch, beta)
        return batch

    def _set_importance_weights(self, batch: Batch, beta: float) -> None:
        """Uniform sampling needs no correction: the weights stay 1."""

    def _gather(self, indices: np.ndarray) -> Batch:
        batch = self.batch
        batch.indices[:] = indices
        np.take(self.obs, indices, axis=0, out=batch.obs)
        np.take(self.actions, indices, axis=0, out=batch.actions)
        np.take(self.rewards, indices, axis=0, out=batch.rewards)
        np.take(self.next_obs, indices, axis=0, out=batch.next_obs)
        np.take(self.discounts, indices, axis=0, out=batch.discounts)
        return batch

    def update_priorities(self, indices: np.ndarray, td_errors: np.ndarray) -> None:
        """Uniform replay has no priorities; prioritized replay overrides this."""

    def state_dict(self) -> dict:
        """Arrays and cursor, for checkpoints that keep the replay."""
        n = self.size
        return {
            "capacity": self.capacity,
            "position": self.position,
            "size": n,
            "obs": self.obs[:n].copy(),
            "next_obs": self.next_obs[:n].copy(),
            "actions": self.actions[:n].copy(),
            "rewards": self.rewards[:n].copy(),
            "discounts": self.discounts[:n].copy(),
        }

    def load_state_dict(self, state: dict) -> None:
        """Restore what ``state_dict`` saved (the capacity must match)."""
        if int(state["capacity"]) != self.capacity:
            raise ValueError(
                f"replay capacity mismatch: checkpoint {state['capacity']}, buffer {self.capacity}"
            )
        n = int(state["size"])
        self.obs[:n] = state["obs"]
        self.next_obs[:n] = state["next_obs"]
        self.actions[:n] = state["actions"]
        self.rewards[:n] = state["rewards"]
        self.discounts[:n] = state["discounts"]
        self.size = n
        self.position = int(state["position"])


class BatchTensors:
    """Torch tensors of a replay's preallocated batch arrays, by name: views of them on the
    CPU (``sample`` refills them in place), device copies elsewhere, refreshed by ``load``."""

    def __init__(self, batch: Batch, names: tuple[str, ...], device: torch.device) -> None:
        self.host = {name: torch.from_numpy(getattr(batch, name)) for name in names}
        self.tensors = self.host
        if device.type != "cpu":
            self.tensors = {k: torch.empty_like(v, device=device) for k, v in self.host.items()}

    def load(self) -> None:
        """Copy the freshly sampled batch to the device (nothing to do on the CPU)."""
        if self.tensors is not self.host:
            for key, host in self.host.items():
                self.tensors[key].copy_(host, non_blocking=True)
