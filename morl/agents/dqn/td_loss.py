"""The TD loss of the DQN family, element by element: Huber (delta 1) or squared error, as
torch's ``smooth_l1_loss`` and ``mse_loss`` compute them, and the hand-written TD step's loss
and gradient in the Q-values (``td_loss_gradient``), one code for a learner and a population.
The learners' gradient steps and prioritized replay's loss-based priorities share them."""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from morl.agents.dqn.td_targets import bootstrapped_targets, scatter_actions, select_actions
from morl.agents.replay import discounts_per_objective


def td_loss(diff: np.ndarray, loss: str) -> np.ndarray:
    """The per-element loss of ``diff = Q - target``."""
    if loss == "huber":
        magnitude = np.abs(diff)
        return np.where(magnitude < 1.0, 0.5 * diff * diff, magnitude - 0.5)
    return diff * diff


def td_loss_terms(diff: np.ndarray, loss: str) -> tuple[np.ndarray, np.ndarray]:
    """The per-element loss of ``diff = Q - target`` and its derivative in ``diff``."""
    if loss == "huber":
        return td_loss(diff, loss), np.clip(diff, -1.0, 1.0)
    return td_loss(diff, loss), 2.0 * diff


class TDGradient(NamedTuple):
    """What one hand-written TD step computes from the online network's Q-values."""

    losses: np.ndarray  # [...]: each learner's mean loss over its batch (and objectives)
    q_taken: np.ndarray  # [..., B(, d)]: Q(s, a) of the replayed transitions
    diff: np.ndarray  # [..., B(, d)]: Q(s, a) - target
    grad_q: np.ndarray  # [..., B, A(, d)]: d loss / d Q, zero off the actions taken
    targets: np.ndarray  # [..., B(, d)]: the TD targets


def td_loss_gradient(
    q: np.ndarray,
    actions: np.ndarray,
    targets: np.ndarray,
    loss: str,
    importance: np.ndarray | None = None,
) -> TDGradient:
    """The mean TD loss of each learner's batch and its gradient in the Q-values, for one
    learner (``q [B, A(, d)]``, ``actions [B]``) or a population's members (a leading member
    axis on every array): the same arithmetic for both.

    ``targets`` are the TD targets ``[..., B(, d)]``; ``importance`` prioritized replay's
    importance weights ``[..., B]`` (None: uniform replay), which weigh each transition's loss.
    """
    q_taken = select_actions(q, actions)
    diff = q_taken - targets
    elementwise, slope = td_loss_terms(diff, loss)
    lead = actions.shape[:-1]
    scale = np.float32(1.0 / diff[(0,) * len(lead)].size)  # the mean over one learner's batch
    if importance is not None:
        weights = importance if diff.ndim == actions.ndim else importance[..., None]
        elementwise = weights * elementwise
        slope = slope * weights
    losses = elementwise.reshape(*lead, -1).sum(axis=-1) * scale
    grad_q = np.zeros_like(q)
    scatter_actions(grad_q, actions, slope * scale)
    return TDGradient(losses, q_taken, diff, grad_q, targets)


def residual_td_gradient(
    forward: Callable[[np.ndarray, list], np.ndarray],
    arrays: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    greedy: Callable[[np.ndarray], np.ndarray],
    scalarize: Callable[[np.ndarray], np.ndarray] | None,
    loss: str,
    importance: np.ndarray | None = None,
) -> tuple[TDGradient, list, np.ndarray]:
    """BasicDQN's step (``bootstrap_gradient``): the TD loss differentiated through its own
    bootstrap ``Q(s', a*)`` too, for a learner or a population's members, on numpy arrays.

    ``arrays`` are ``(obs, actions, rewards, next_obs, discounts)``; the online network's
    ``forward(inputs, cache)`` runs once on the observations and the next observations
    together (one batch of 2B rows), so that one backward pass over the returned cache and
    gradient ``[..., 2B, A(, d)]`` sums both paths. Returns the step (its ``grad_q`` the
    observations' half), that cache, and the whole gradient.
    """
    obs, actions, rewards, next_obs, discounts = arrays
    batch_axis = actions.ndim - 1
    size = actions.shape[-1]
    cache: list = []
    both = forward(np.concatenate([obs, next_obs], axis=batch_axis), cache)
    lead = (slice(None),) * batch_axis
    q, next_q = both[(*lead, slice(0, size))], both[(*lead, slice(size, None))]
    best = greedy(next_q)
    targets = bootstrapped_targets(next_q, next_q, rewards, discounts, lambda _: best, scalarize)
    step = td_loss_gradient(q, actions, targets.astype(np.float32, copy=False), loss, importance)
    # d loss / d Q(s', a*) = -(d loss / d Q(s, a)) times the bootstrap factor of the target.
    factor = discounts if scalarize is not None else discounts_per_objective(discounts, rewards)
    grad_next = np.zeros_like(next_q)
    scatter_actions(grad_next, best, -select_actions(step.grad_q, actions) * factor)
    return step, cache, np.concatenate([step.grad_q, grad_next], axis=batch_axis)


def td_step(
    forward: Callable[[np.ndarray, list], np.ndarray],
    arrays: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    targets: Callable[[], np.ndarray],
    greedy: Callable[[np.ndarray], np.ndarray],
    scalarize: Callable[[np.ndarray], np.ndarray] | None,
    loss: str,
    importance: np.ndarray | None,
    residual: bool,
) -> tuple[TDGradient, list, np.ndarray]:
    """One hand-written TD step's loss and gradient, for a learner or a population: the
    semi-gradient against ``targets()`` (the TD targets, from whatever network bootstraps), or
    with ``residual`` BasicDQN's gradient through its own bootstrap
    (``residual_td_gradient``). Returns the step, the forward cache and the gradient that one
    backward pass over that cache takes."""
    if residual:
        return residual_td_gradient(forward, arrays, greedy, scalarize, loss, importance)
    cache: list = []
    q = forward(arrays[0], cache)
    step = td_loss_gradient(
        q, arrays[1], targets().astype(np.float32, copy=False), loss, importance
    )
    return step, cache, step.grad_q
