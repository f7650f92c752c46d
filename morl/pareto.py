"""Pareto indicators of objective vectors, on plain arrays, for any project. Every objective is
maximised::

    from morl.pareto import non_dominated, hypervolume, expected_utility
    points = [[1, 3], [2, 2], [3, 1], [1, 1]]
    non_dominated(points)                      # -> array([0, 1, 2])
    hypervolume(points, ref=[0, 0])            # -> 6.0
    expected_utility(points, [[1, 0], [0, 1]]) # -> 3.0
    sparsity(distinct_front(points))           # -> 2.0

Against a known optimal front (``reference_front``): ``inverted_generational_distance`` and
``maximum_utility_loss``.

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


def _same_width(points: np.ndarray, other: np.ndarray, name: str) -> None:
    if len(points) and len(other) and points.shape[1] != other.shape[1]:
        raise ValueError(
            f"{name} has {other.shape[1]} objectives but the points have {points.shape[1]}"
        )


def distinct_front(points: ArrayLike) -> np.ndarray:
    """The non-dominated points, each distinct point once (in ascending order of their rows):
    the front whose size is its cardinality. Several policies with one return, such as a
    multi-policy run's weights that agree, are one point of the front."""
    array = _as_points(points)
    front = array[non_dominated(array)]
    return np.unique(front, axis=0) if len(front) else front


def sparsity(front: ArrayLike) -> float:
    """How far apart neighbouring points of a front lie: for each objective, the squared gaps
    between its sorted values, summed over the objectives and divided by ``n - 1`` (PGMORL's
    sparsity, Xu et al., 2020); 0 for fewer than two points. Lower is denser. Give it a front
    (``distinct_front``): dominated points would count as neighbours."""
    array = _as_points(front)
    if len(array) < 2:
        return 0.0
    gaps = np.diff(np.sort(array, axis=0), axis=0)
    return float(np.sum(gaps * gaps) / (len(array) - 1))


def inverted_generational_distance(points: ArrayLike, reference_front: ArrayLike) -> float:
    """The mean, over the points of a known optimal front, of the Euclidean distance to the
    nearest of ``points``: 0 where ``points`` hold the whole front. Uses pymoo's IGD."""
    array = _as_points(points)
    reference = _as_points(reference_front, "reference_front")
    if len(array) == 0 or len(reference) == 0:
        raise ValueError("IGD needs at least one point and one point of the reference front")
    _same_width(array, reference, "reference_front")
    from pymoo.indicators.igd import IGD

    return float(IGD(reference)(array))


def maximum_utility_loss(
    points: ArrayLike, reference_front: ArrayLike, weights: ArrayLike
) -> float:
    """The largest loss of best linear utility against a known optimal front, over the weight
    vectors: ``max_w (max_r w . r - max_p w . p)`` (Zintgraf et al., 2015); 0 where ``points``
    serve every weight as well as the front does."""
    array = _as_points(points)
    reference = _as_points(reference_front, "reference_front")
    w = _as_points(weights, "weights")
    if len(array) == 0 or len(reference) == 0:
        raise ValueError("maximum utility loss needs at least one point and one of the front")
    _same_width(array, reference, "reference_front")
    _same_width(array, w, "weights")
    return float(np.max(np.max(w @ reference.T, axis=1) - np.max(w @ array.T, axis=1)))
