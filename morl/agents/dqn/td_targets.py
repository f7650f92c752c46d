"""The DQN family's TD targets and replay priorities, written once for numpy arrays and torch
tensors, and for any leading axes: ``[B, ...]`` for one learner, ``[K, B, ...]`` for a
population's K members.

What differs between the backends is passed in, not branched on: the networks' forward passes,
the greedy choice (an argmax, or a scalarizer's ``best`` in vector mode) and the scalarization
of the rewards. Every operation here selects, adds and multiplies element by element, so each
backend's result is the one its own former copy of this code gave, bit for bit.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any

import numpy as np
import torch

from morl.agents.replay import discounts_per_objective

# An array of either backend (numpy ndarray or torch Tensor).
Array = Any


@functools.lru_cache(maxsize=64)
def _leading_index(shape: tuple[int, ...]) -> tuple[np.ndarray, ...]:
    # Index arrays that pick every position of an array of ``shape`` (broadcasting against
    # each other), made once per shape: with the actions they index like ``q[rows, actions]``.
    return tuple(
        np.arange(size).reshape((-1,) + (1,) * (len(shape) - 1 - axis))
        for axis, size in enumerate(shape)
    )


def select_actions(q: Array, actions: Array) -> Array:
    """``q[..., b, a_b]``: each row's value of its action, from ``q [..., B, A]`` or
    ``q [..., B, A, d]`` and integer ``actions [..., B]``; ``[..., B]`` or ``[..., B, d]``."""
    if isinstance(q, np.ndarray):
        return q[(*_leading_index(actions.shape), actions)]
    vector = q.ndim == actions.ndim + 2
    index = actions[..., None, None] if vector else actions[..., None]
    if vector:
        index = index.expand(*actions.shape, 1, q.shape[-1])
    return q.gather(actions.ndim, index).squeeze(actions.ndim)


def scatter_actions(out: np.ndarray, actions: np.ndarray, values: np.ndarray) -> None:
    """Write ``values [..., B(, d)]`` into ``out [..., B, A(, d)]`` at each row's action (the
    inverse of ``select_actions``, numpy only)."""
    out[(*_leading_index(actions.shape), actions)] = values


def bootstrapped_targets(
    next_q: Array,
    selector: Array,
    rewards: Array,
    discounts: Array,
    greedy: Callable[[Array], Array],
    scalarize: Callable[[Array], Array] | None,
) -> Array:
    """Q-learning targets ``r + gamma^n * next_q(s', a*)`` with ``a* = greedy(selector)``.

    ``next_q`` is the bootstrap network's values at the next observations and ``selector``
    the values that choose ``a*`` (the same array, or the online network's for double Q).
    ``rewards [..., B, d]``; ``discounts`` the stored bootstrap factors, ``[..., B]`` or
    ``[..., B, d]`` (zero where an episode terminated). ``scalarize`` maps the rewards to
    ``[..., B]`` in scalar mode; ``None`` is vector mode, whose targets are ``[..., B, d]``.
    """
    next_value = select_actions(next_q, greedy(selector))
    if scalarize is None:
        return rewards + discounts_per_objective(discounts, rewards) * next_value
    return scalarize(rewards) + discounts * next_value


def replay_priorities(
    td_error: Array,
    q_taken: Array,
    targets: Array,
    *,
    vector_mode: bool,
    metric: str,
    weights: Array | None,
    utility: Callable[[Array], Array] | None,
) -> Array:
    """New replay priorities of a batch from its TD errors ``targets - q_taken``: ``|error|``
    in scalar mode; in vector mode (errors ``[..., B, d]``) by ``metric``
    (``DQNConfig.priority_metric``; ``auto`` is resolved here): ``|w . error|`` under the
    linear ``weights``, ``|u(target) - u(Q(s, a))|`` under ``utility`` (the backend's), or the
    error's L2 norm."""
    if not vector_mode:
        return abs(td_error)
    if metric == "auto":
        metric = "scalarized" if weights is not None else "norm"
    if metric == "scalarized":
        return abs(td_error @ weights)
    if metric == "utility":
        return abs(utility(targets) - utility(q_taken))
    if isinstance(td_error, np.ndarray):
        return np.sqrt((td_error * td_error).sum(axis=-1))
    return torch.linalg.vector_norm(td_error, dim=-1)
