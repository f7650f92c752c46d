"""Weighted Chebyshev scalarization: the worst weighted distance to a reference point."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np

from .base import Scalarizer
from .validation import check_real_vector, check_weights

__all__ = ["Chebyshev"]


class Chebyshev(Scalarizer):
    """Weighted Chebyshev utility ``u(v) = -max_i w_i * |v_i - z_i|``.

    ``z`` is the reference point. Choose it utopian, at or above every value that can be reached
    (``v <= z``): there ``u`` never decreases when one objective improves, and unlike a weighted sum
    it can prefer any point of a non-convex Pareto front. Above ``z`` the distance grows again, so
    values past the reference are penalised.

    ``best(q) = argmax_a u(q[..., a, :])``, ties to the lowest index.

    Args:
        weights: ``w``, one non-negative weight per objective (``sum_i w_i > 0``).
        reference: ``z``, one finite number per objective.
        objectives: optional objective names, one per weight.

    Example:
        >>> Chebyshev([1, 1], reference=[10, 10]).utility([[4, 9], [7, 7]])
        array([-6., -3.])
    """

    name: ClassVar[str] = "chebyshev"

    def __init__(
        self,
        weights: Sequence[float],
        reference: Sequence[float],
        objectives: Sequence[str] | None = None,
    ) -> None:
        checked = check_weights(weights)
        super().__init__(checked.size, objectives)
        self._weights = checked
        self._reference = check_real_vector(
            "reference", reference, checked.size, length_reason="one per weight"
        )

    @property
    def reference(self) -> np.ndarray:
        """``z``, a read-only float64 array of shape ``(num_objectives,)``."""
        return self._reference

    @property
    def chebyshev_weights(self) -> np.ndarray:
        """``w``, a read-only float64 array (``weights`` is None: the utility is not linear)."""
        return self._weights

    def utility(self, v: Any) -> Any:
        """``u(v) = -max_i w_i * |v_i - z_i|`` for ``v[..., d]``: an array ``[...]``."""
        values = self.as_values(v)
        return -np.max(self._weights * np.abs(values - self._reference), axis=-1)[()]

    def params(self) -> dict[str, Any]:
        """``{"weights": [...], "reference": [...], "objectives": [...] | None}``."""
        return {
            "weights": self._weights.tolist(),
            "reference": self._reference.tolist(),
            "objectives": list(self.objectives) if self.objectives is not None else None,
        }
