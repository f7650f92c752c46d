"""Weight generators for sweeps over preferences: rows of non-negative weights, one per scalarizer."""

from __future__ import annotations

from collections.abc import Sequence
from math import comb

import numpy as np

from .validation import check_integer, check_real_vector, check_weights, describe

__all__ = ["axis_sweep", "dirichlet_weights", "simplex_grid"]


def simplex_grid(num_objectives: int, partitions: int) -> np.ndarray:
    """An even grid on the unit simplex: every ``w`` with ``w_i = k_i / p``, ``k_i >= 0`` integers,
    ``sum_i k_i = p`` (``p = partitions``).

    These are Das and Dennis's points, as pymoo's ``uniform`` reference directions give them:
    ``comb(p + d - 1, d - 1)`` rows of shape ``(d,)`` that each sum to 1. For ``d = 3, p = 2``:
    ``(0, 0, 1), (0, .5, .5), (0, 1, 0), (.5, 0, .5), (.5, .5, 0), (1, 0, 0)``.

    Returns:
        float64 array ``[n, d]``, in pymoo's (deterministic) order.
    """
    d = check_integer("num_objectives", num_objectives, 1)
    p = check_integer("partitions", partitions, 1)
    # Imported here: pymoo is heavy, and most users of the scalarizers never need a grid.
    from pymoo.util.ref_dirs import get_reference_directions

    grid = np.asarray(get_reference_directions("uniform", d, n_partitions=p), dtype=np.float64)
    expected = comb(p + d - 1, d - 1)
    if grid.shape != (expected, d):  # pymoo changed its meaning of "uniform": fail loudly
        raise RuntimeError(
            f"pymoo returned a grid of shape {grid.shape}; expected ({expected}, {d})"
        )
    # Rows are multiples of 1/p; rounding removes pymoo's float noise so rows sum to 1 exactly.
    return np.round(grid * p) / p


def dirichlet_weights(
    num_objectives: int,
    n: int,
    seed: int | np.random.Generator | None,
    alpha: float | Sequence[float] = 1.0,
) -> np.ndarray:
    """``n`` random weight vectors ``w ~ Dirichlet(alpha)`` on the unit simplex, from ``seed``.

    The Dirichlet density is ``p(w) ∝ prod_i w_i^(alpha_i - 1)``; ``alpha = 1`` is uniform on the
    simplex, a large ``alpha`` concentrates near the centre, a small one near the corners.

    Args:
        num_objectives: ``d``.
        n: number of rows.
        seed: an int (same seed, same weights), a numpy Generator, or None for fresh entropy.
        alpha: one concentration ``> 0`` for every objective, or one per objective.

    Returns:
        float64 array ``[n, d]`` whose rows sum to 1.
    """
    d = check_integer("num_objectives", num_objectives, 1)
    rows = check_integer("n", n, 1)
    if np.ndim(alpha) == 0:
        concentration = check_real_vector("alpha", [alpha]).repeat(d)
    else:
        concentration = check_real_vector(
            "alpha", alpha, d, length_reason="one per objective, or a single number"
        )
    if (concentration <= 0).any():
        raise ValueError(f"alpha={describe(alpha)} is not allowed; every alpha must be > 0")
    if seed is not None and not isinstance(seed, np.random.Generator):
        seed = check_integer("seed", seed, 0)
    rng = np.random.default_rng(seed)
    return rng.dirichlet(concentration, size=rows)


def axis_sweep(base: Sequence[float], axis: int, values: Sequence[float]) -> np.ndarray:
    """Copies of ``base`` in which component ``axis`` takes each of ``values`` in turn.

    Row ``j`` is ``w_j = base`` with ``w_j[axis] = values[j]``, the others fixed: for instance the
    thesis weights with the leg-first weight swept,
    ``axis_sweep([5, 50, 1, 1], 1, [0, 25, 50, 100])``.

    Returns:
        float64 array ``[len(values), len(base)]``; every row is valid linear weights
        (non-negative, positive sum).
    """
    weights = check_weights(base, name="base")
    if isinstance(axis, bool) or not isinstance(axis, (int, np.integer)):
        raise ValueError(f"axis={describe(axis)} is not allowed; expected an integer index")
    if not 0 <= axis < weights.size:
        raise ValueError(
            f"axis={int(axis)} is not allowed; base has {weights.size} components, so axis must "
            f"be in 0..{weights.size - 1}"
        )
    column = check_real_vector("values", values)
    if (column < 0).any():
        raise ValueError(f"values={describe(values)} has a negative entry; weights must be >= 0")
    grid = np.tile(weights, (column.size, 1))
    grid[:, axis] = column
    zero_rows = np.flatnonzero(grid.sum(axis=1) <= 0)
    if zero_rows.size:
        raise ValueError(
            f"values[{int(zero_rows[0])}]={column[zero_rows[0]]} makes a row of all zeros; every "
            "row of weights must have a positive sum"
        )
    return grid
