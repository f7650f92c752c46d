"""Weighted Chebyshev scalarization: the worst weighted distance to a reference point, with an
optional augmentation by the sum of the distances."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from .base import Scalarizer
from .validation import check_non_negative_number, check_real_vector, check_weights

__all__ = ["Chebyshev"]


class Chebyshev(Scalarizer):
    """Weighted Chebyshev utility ``u(v) = -(max_i w_i * |v_i - z_i| + rho * sum_i w_i * |v_i - z_i|)``.

    ``rho`` is the augmentation, 0 by default (the plain weighted Chebyshev utility). ``z`` is
    the reference point. Choose it utopian, at or above every value that can be reached
    (``v <= z``): there ``u`` never decreases when one objective improves, and unlike a weighted sum
    it can prefer any point of a non-convex Pareto front. Above ``z`` the distance grows again, so
    values past the reference are penalised.

    Why augmentation: the plain utility sees one objective, the worst. Where that objective's
    values tie (or differ by noise) the others get no say, so ``best`` may pick an action that
    is worse on every other objective and no better on the worst: a weakly Pareto-optimal
    choice. A small ``rho > 0`` makes the others count by their sum, which breaks such ties in
    favour of the action that dominates (the augmented Chebyshev scalarization of Steuer and
    Choo, 1983).

    ``best(q) = argmax_a u(q[..., a, :])``, ties to the lowest index.

    Args:
        weights: ``w``, one non-negative weight per objective (``sum_i w_i > 0``).
        reference: ``z``, one finite number per objective.
        objectives: optional objective names, one per weight.
        augmentation: ``rho``, a finite number >= 0.

    Example:
        >>> Chebyshev([1, 1], reference=[10, 10]).utility([[4, 9], [7, 7]])
        array([-6., -3.])
        >>> Chebyshev([1, 1], reference=[10, 10], augmentation=0.5).utility([[4, 9], [6, 9]])
        array([-9.5, -6.5])
    """

    name = "chebyshev"

    def __init__(
        self,
        weights: Sequence[float],
        reference: Sequence[float],
        objectives: Sequence[str] | None = None,
        augmentation: float = 0.0,
    ) -> None:
        checked = check_weights(weights)
        self._augmentation = check_non_negative_number("augmentation", augmentation)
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
    def augmentation(self) -> float:
        """``rho``, the weight of the sum of the distances (0: the plain Chebyshev utility)."""
        return self._augmentation

    @property
    def chebyshev_weights(self) -> np.ndarray:
        """``w``, a read-only float64 array (``weights`` is None: the utility is not linear)."""
        return self._weights

    def utility(self, v: Any) -> Any:
        """``u(v)`` (above) for ``v[..., d]``: an array ``[...]``."""
        values = self.as_values(v)
        distances = self._weights * np.abs(values - self._reference)
        worst = np.max(distances, axis=-1)
        if self._augmentation:
            worst = worst + self._augmentation * np.sum(distances, axis=-1)
        return (-worst)[()]

    def params(self) -> dict[str, Any]:
        """``{"weights": [...], "reference": [...], "objectives": [...] | None}``, and
        ``"augmentation"`` where it is not 0 (so that plain Chebyshev configs stay as they
        were)."""
        params: dict[str, Any] = {
            "weights": self._weights.tolist(),
            "reference": self._reference.tolist(),
            "objectives": list(self.objectives) if self.objectives is not None else None,
        }
        if self._augmentation:
            params["augmentation"] = self._augmentation
        return params
