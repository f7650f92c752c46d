"""Linear scalarization: a weighted sum of the objectives."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np

from .base import Scalarizer, argmax_lowest
from .validation import check_weights

__all__ = ["Linear"]


class Linear(Scalarizer):
    """Weighted sum ``u(v) = sum_i w_i * v_i = v @ w``, with ``w_i >= 0`` and ``sum_i w_i > 0``.

    ``best(q) = argmax_a q[..., a, :] @ w`` (ties to the lowest index). Being linear, it commutes
    with expectation: a learner may scalarize each reward with ``w`` and learn scalar values.

    Args:
        weights: ``w``, one non-negative weight per objective, kept as given (not normalised).
        objectives: optional objective names, one per weight.

    Example:
        >>> Linear([1, 0, 1, 1]).utility([[-100, 1, 2, -0.3]])
        array([-98.3])
    """

    name = "linear"
    is_linear: ClassVar[bool] = True

    def __init__(self, weights: Sequence[float], objectives: Sequence[str] | None = None) -> None:
        checked = check_weights(weights)
        super().__init__(checked.size, objectives)
        self._weights = checked
        self._preset: str | None = None

    @classmethod
    def preset(cls, name: str, weights: Sequence[float], objectives: Sequence[str]) -> Linear:
        """A linear scalarizer known by the registry name ``name`` (its config is that name)."""
        scalarizer = cls(weights, objectives)
        scalarizer._preset = name
        scalarizer.name = name  # the registry name this preset answers to
        return scalarizer

    @property
    def weights(self) -> np.ndarray:
        """``w``, a read-only float64 array of shape ``(num_objectives,)``."""
        return self._weights

    def utility(self, v: Any) -> Any:
        """``u(v) = v @ w`` for ``v[..., d]``: an array ``[...]``, float64 or wider."""
        values = self.as_values(v)
        return (values @ self._weights)[()]

    def best(self, q: Any) -> Any:
        """``argmax_a q[..., a, :] @ w`` for ``q[..., A, d]``: int64 ``[...]``, ties to lowest a."""
        return argmax_lowest(self.as_action_values(q) @ self._weights)

    def params(self) -> dict[str, Any]:
        """``{"weights": [...], "objectives": [...] | None}``; ``{}`` for a preset."""
        if self._preset is not None:
            return {}
        return {
            "weights": self._weights.tolist(),
            "objectives": list(self.objectives) if self.objectives is not None else None,
        }

    def __repr__(self) -> str:
        if self._preset is not None:
            return (
                f"Linear(name={self._preset!r}, weights={self._weights.tolist()!r}, "
                f"objectives={list(self.objectives or ())!r})"
            )
        return super().__repr__()
