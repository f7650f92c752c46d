"""Pareto indicators of objective vectors, on plain arrays, for any project. Every objective is
maximised::

    from morl.pareto import non_dominated, hypervolume, expected_utility
    points = [[1, 3], [2, 2], [3, 1], [1, 1]]
    non_dominated(points)                      # -> array([0, 1, 2])
    hypervolume(points, ref=[0, 0])            # -> 6.0
    expected_utility(points, [[1, 0], [0, 1]]) # -> 3.0

It imports numpy alone (pymoo on first use). The same indicators over a study's summary table,
by env and agent, are :mod:`morl.fronts`; over a study's results folder,
:mod:`morl.study.analysis`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike


def _as_points(points: ArrayLike, name: str = "points") -> np.ndarray:
    array = np.asarray(points, dtype=np.float64)
    if array.ndim == 1 and array.size == 0:
        array = array.reshape(0, 0)
    if array.ndim != 2:
        raise ValueError(f"{name} must be a 2-D array [n, d], got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite; found NaN or inf")
    return array


def non_dominated(points: ArrayLike) -> np.ndarray:
    """Indices (ascending) of the points no other point dominates, under maximisation.

    ``a`` dominates ``b`` when ``a >= b`` in every objective and ``a > b`` in one. Equal points
    do not dominate each other, so duplicates on the front are all kept. Uses pymoo's
    non-dominated sorting.
    """
    array = _as_points(points)
    if len(array) == 0:
        return np.zeros(0, dtype=np.int64)
    from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting

    front = NonDominatedSorting().do(-array, only_non_dominated_front=True)
    return np.sort(np.asarray(front, dtype=np.int64))


def hypervolume(points: ArrayLike, ref: ArrayLike) -> float:
    """The volume dominated by ``points`` and dominating the reference point ``ref`` (maximised).

    ``HV = Lebesgue measure of the union over p of [ref, p]``. Points not strictly better than
    ``ref`` in every objective add nothing. Uses pymoo's HV indicator.
    """
    array = _as_points(points)
    reference = np.asarray(ref, dtype=np.float64)
    if reference.ndim != 1 or not np.all(np.isfinite(reference)):
        raise ValueError(f"ref must be a finite 1-D vector, got {ref!r}")
    if len(array) and array.shape[1] != len(reference):
        raise ValueError(
            f"ref has {len(reference)} values but the points have {array.shape[1]} objectives"
        )
    inside = array[np.all(array > reference, axis=1)]
    if len(inside) == 0:
        return 0.0
    from pymoo.indicators.hv import HV

    return float(HV(ref_point=-reference)(-inside))


def expected_utility(points: ArrayLike, weights: ArrayLike) -> float:
    """Mean over the weight vectors of the best linear utility a point offers.

    ``EU = mean_w max_p w . p`` (Zintgraf et al., 2015): how well the set serves a user whose
    weights are drawn from ``weights``, e.g. an even simplex grid.
    """
    array = _as_points(points)
    w = _as_points(weights, "weights")
    if len(array) == 0:
        raise ValueError("expected utility needs at least one point")
    if w.shape[1] != array.shape[1]:
        raise ValueError(
            f"weights have {w.shape[1]} objectives but the points have {array.shape[1]}"
        )
    return float(np.mean(np.max(w @ array.T, axis=1)))
