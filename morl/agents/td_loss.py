"""The TD loss of the DQN family, element by element: Huber (delta 1) or squared error, as
torch's ``smooth_l1_loss`` and ``mse_loss`` compute them. The learners' hand-written gradient
steps and prioritized replay's loss-based priorities share it."""

from __future__ import annotations

import numpy as np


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
