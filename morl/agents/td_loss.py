"""The TD loss of the DQN family, element by element: Huber (delta 1) or squared error, as
torch's ``smooth_l1_loss`` and ``mse_loss`` compute them, and the hand-written TD step's loss
and gradient in the Q-values (``td_loss_gradient``), one code for a learner and a population.
The learners' gradient steps and prioritized replay's loss-based priorities share them."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from morl.agents.td_targets import scatter_actions, select_actions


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
    return TDGradient(losses, q_taken, diff, grad_q)
