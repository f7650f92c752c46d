"""What a learner records of its gradient updates between two readings of its metrics log.

``UpdateMetrics`` (the DQN family's): the loss is summed at every update (it is computed
anyway); the batch's mean Q and the gradient norm only at the first update after each
reading, so the hot loop pays for one norm per row of the metrics log, not per update. Reading
them changes nothing the learner computes. A population records each member's updates in the
member's own ``UpdateMetrics``. ``MetricMeans`` (the actor-critic and DDPG families'): the mean
of each named metric over the updates since the last reading.
"""

from __future__ import annotations

import math
from collections.abc import Mapping


class UpdateMetrics:
    """The losses of the updates since the last reading, and a sample of the first one's batch
    mean Q and gradient norm."""

    __slots__ = ("_loss_sum", "_loss_count", "_sample_due", "q_mean", "grad_norm")

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        """Start a new reading: no loss yet, and the next update is sampled."""
        self._loss_sum = 0.0
        self._loss_count = 0
        self._sample_due = True
        self.q_mean = math.nan
        self.grad_norm = math.nan

    def sample_due(self) -> bool:
        """Whether this update is the one to sample; True once after each reading."""
        due, self._sample_due = self._sample_due, False
        return due

    def sample(self, grad_norm: float, q_mean: float) -> None:
        """Record the sampled update's gradient norm (before clipping) and batch mean Q."""
        self.grad_norm, self.q_mean = grad_norm, q_mean

    def add_loss(self, value: float) -> None:
        """Count one update's loss."""
        self._loss_sum += value
        self._loss_count += 1

    def take(self) -> dict[str, float]:
        """``loss`` (the mean over the updates since the last reading, NaN if none), ``q_mean``
        and ``grad_norm`` (the sample's, NaN if none); then a new reading starts."""
        count = self._loss_count
        taken = {
            "loss": self._loss_sum / count if count else math.nan,
            "q_mean": self.q_mean,
            "grad_norm": self.grad_norm,
        }
        self.reset()
        return taken


class MetricMeans:
    """Running means of named update metrics between two readings.

    ``names`` are reported at every reading, in that order, NaN where none was added; other
    names are reported in the order they were first added since the reading before.
    """

    __slots__ = ("names", "_sums", "_counts")

    def __init__(self, names: tuple[str, ...] = ()) -> None:
        self.names = names
        self.reset()

    def reset(self) -> None:
        """Start a new reading."""
        self._sums = dict.fromkeys(self.names, 0.0)
        self._counts = dict.fromkeys(self.names, 0)

    def add(self, name: str, value: float) -> None:
        """Count one value of ``name``."""
        self._sums[name] = self._sums.get(name, 0.0) + value
        self._counts[name] = self._counts.get(name, 0) + 1

    def add_all(self, values: Mapping[str, float]) -> None:
        """Count one value of each metric of an update."""
        for name, value in values.items():
            self.add(name, value)

    def count(self, name: str) -> int:
        """How many values of ``name`` this reading holds."""
        return self._counts.get(name, 0)

    def take(self, when_empty: tuple[str, ...] = ()) -> dict[str, float]:
        """Each metric's mean since the last reading (NaN where it has no value; the names
        ``when_empty``, NaN, where nothing at all was added); then a new reading starts."""
        names = list(self._sums) or list(when_empty)
        taken = {
            name: self._sums[name] / self._counts[name] if self._counts.get(name) else math.nan
            for name in names
        }
        self.reset()
        return taken
