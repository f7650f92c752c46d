"""Linear support: which linear weights a multi-policy method should learn next.

A partial convex coverage set (CCS) of value vectors ``V`` (each learned at a weight) defines a
piecewise linear utility ``u(w) = max_v w . v`` over the weight simplex. Its corner weights are
where the pieces meet (and the simplex's own corners): the only places where a new value vector
can improve ``u`` most (Roijers 2016, Definition 19). Optimistic linear support ranks the corners
by an optimistic bound on that improvement; GPI-LS (Alegre et al., AAMAS 2023) ranks them by how
much the generalized-policy-improvement policy of the policies learned so far already beats
``u`` at each corner, and learns the corner where that gap is largest.

The corners are the vertices of ``{(w, c): w on the simplex, c >= w . v for every v in V}``,
found by intersecting half-spaces (qhull, through scipy) in the simplex's ``d - 1`` free
coordinates and the utility ``c``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from scipy.optimize import linprog
from scipy.spatial import HalfspaceIntersection

# Value vectors are rounded to this many decimals before the corners are computed, so that two
# estimates of the same return, a float's noise apart, are one facet (morl-baselines rounds to
# 4 too).
CORNER_DECIMALS = 4
# Two weights closer than this (in each coordinate) are the same weight.
WEIGHT_TOLERANCE = 1e-4


def corner_weights(values: np.ndarray) -> np.ndarray:
    """The corner weights of the upper surface ``max_v w . v`` over the weight simplex:
    ``[k, d]``, each on the simplex, deduplicated, in a fixed order (lexicographic).

    ``values``: the value vectors ``[m, d]`` (at least one). The simplex's own corners are
    among them exactly where they are vertices of the surface (always, for d = 2).
    """
    points = np.unique(np.round(np.asarray(values, dtype=np.float64), CORNER_DECIMALS), axis=0)
    if points.ndim != 2 or points.shape[0] == 0:
        raise ValueError(f"corner_weights needs value vectors [m, d], got shape {points.shape}")
    dim = points.shape[1]
    if dim == 1:
        return np.ones((1, 1))
    # Coordinates x = (w_1 .. w_{d-1}, c), w_d = 1 - sum(w_1 .. w_{d-1}). Half-spaces A x + b <= 0:
    #   v . w - c <= 0 for every v; -w_i <= 0; w_1 + .. + w_{d-1} - 1 <= 0; and c <= ceiling,
    #   which bounds the region from above (its vertices there are not corners).
    free = dim - 1
    value_rows = np.hstack([points[:, :free] - points[:, free:], -np.ones((len(points), 1))])
    value_offsets = points[:, free]
    ceiling = float(np.abs(points).max()) + 1.0
    rows = [value_rows, -np.eye(free, dim), np.append(np.ones(free), 0.0)[None]]
    offsets = [value_offsets, np.zeros(free), [-1.0]]
    rows.append(np.append(np.zeros(free), 1.0)[None])
    offsets.append([-ceiling])
    halfspaces = np.hstack([np.vstack(rows), np.concatenate(offsets)[:, None]])
    interior = _interior_point(halfspaces)
    vertices = HalfspaceIntersection(halfspaces, interior).intersections
    vertices = vertices[vertices[:, -1] < ceiling - 0.5]  # the ceiling's own vertices go
    weights = np.hstack([vertices[:, :free], 1.0 - vertices[:, :free].sum(axis=1, keepdims=True)])
    weights[weights < 1e-12] = 0.0  # qhull's round-off, where a coordinate is 0
    weights /= weights.sum(axis=1, keepdims=True)
    return unique_weights(weights[np.lexsort(weights.T[::-1])])


def _interior_point(halfspaces: np.ndarray) -> np.ndarray:
    """The centre of the largest ball inside ``A x + b <= 0`` (a linear programme), which
    qhull needs as a strictly interior point."""
    normals, offsets = halfspaces[:, :-1], halfspaces[:, -1]
    norms = np.linalg.norm(normals, axis=1, keepdims=True)
    # maximise r subject to A x + r |A_i| <= -b
    cost = np.zeros(normals.shape[1] + 1)
    cost[-1] = -1.0
    result = linprog(
        cost,
        A_ub=np.hstack([normals, norms]),
        b_ub=-offsets,
        bounds=[(None, None)] * normals.shape[1] + [(0, None)],
    )
    if not result.success or result.x[-1] <= 0:
        raise ValueError(f"the corner-weight region has no interior ({result.message})")
    return result.x[:-1]


def unique_weights(weights: np.ndarray) -> np.ndarray:
    """``weights`` without repeats (two within ``WEIGHT_TOLERANCE`` are one), first kept."""
    kept: list[np.ndarray] = []
    for w in np.asarray(weights, dtype=np.float64):
        if not any(np.allclose(w, other, atol=WEIGHT_TOLERANCE, rtol=0) for other in kept):
            kept.append(w)
    return np.array(kept).reshape(-1, np.shape(weights)[-1])


class LinearSupport:
    """A partial CCS, the weights its values were found at, and the queue of corner weights
    still to learn, ranked by GPI-LS's priority.

    ``next_weight`` proposes a weight; the caller learns at it (and at the other weights it
    trains on), evaluates the GPI policy at each and hands the values to ``add_solution``.
    The first proposals are the simplex's corners (the extrema weights), at an infinite
    priority.
    """

    def __init__(self, num_objectives: int) -> None:
        if num_objectives < 1:
            raise ValueError(f"num_objectives={num_objectives}: expected an integer >= 1")
        self.num_objectives = int(num_objectives)
        self.values = np.zeros((0, self.num_objectives))  # the CCS
        self.support = np.zeros((0, self.num_objectives))  # the weight each value was found at
        self.visited = np.zeros((0, self.num_objectives))  # every weight a value was added at
        self.queue_weights = np.eye(self.num_objectives)
        self.queue_priorities = np.full(self.num_objectives, np.inf)
        self.ended = False  # no corner weight was left to propose

    def utility(self, weights: np.ndarray) -> np.ndarray:
        """``max_v w . v`` over the CCS for each row of ``weights`` (-inf where it is empty)."""
        weights = np.atleast_2d(weights)
        if len(self.values) == 0:
            return np.full(len(weights), -np.inf)
        return (weights @ self.values.T).max(axis=1)

    def next_weight(
        self,
        gpi_values: Callable[[np.ndarray], np.ndarray] | None,
        rng: np.random.Generator,
    ) -> np.ndarray | None:
        """The corner weight of the largest GPI-LS priority, removed from the queue; None (and
        ``ended``) when no corner is left.

        Once the CCS holds values, its corners are recomputed, and ``gpi_values(corners)``
        gives the GPI policy's value vector at each ``[k, d]``. A corner's priority is the best
        of those values under it, ``max_j c . g_j``, less the CCS's ``u(c)``; all corners are
        queued, highest first, and shuffled when the highest is 0 so that a flat queue does not
        repeat one weight.
        """
        if len(self.values):
            if gpi_values is None:
                raise ValueError("next_weight needs gpi_values once the CCS holds a value")
            corners = corner_weights(self.values)
            gpi = np.asarray(gpi_values(corners), dtype=np.float64).reshape(corners.shape)
            priorities = (corners @ gpi.T).max(axis=1) - self.utility(corners)
            order = np.argsort(-priorities, kind="stable")
            self.queue_weights, self.queue_priorities = corners[order], priorities[order]
            if len(order) and self.queue_priorities[0] == 0.0:
                shuffled = rng.permutation(len(order))
                self.queue_weights = self.queue_weights[shuffled]
                self.queue_priorities = self.queue_priorities[shuffled]
        if len(self.queue_weights) == 0:
            self.ended = True
            return None
        chosen = self.queue_weights[0].copy()
        self.queue_weights, self.queue_priorities = (
            self.queue_weights[1:],
            self.queue_priorities[1:],
        )
        return chosen

    def queued(self, count: int) -> np.ndarray:
        """The first ``count`` corner weights left in the queue (highest priority first)."""
        return self.queue_weights[:count].copy()

    def add_solution(self, value: np.ndarray, weight: np.ndarray) -> bool:
        """Add the value vector ``value`` found at ``weight``; returns whether it joined the CCS.

        A value that no visited weight prefers to the CCS is dominated and left out; one that
        joins removes the values that it leaves optimal at no visited weight.
        """
        value = np.asarray(value, dtype=np.float64).reshape(self.num_objectives)
        weight = np.asarray(weight, dtype=np.float64).reshape(self.num_objectives)
        self.visited = np.vstack([self.visited, weight])
        if len(self.values):
            best = self.utility(self.visited)
            if not (self.visited @ value >= best).any():
                return False
            keep = np.ones(len(self.values), dtype=bool)
            for i in range(len(self.values)):
                own = self.visited @ self.values[i]
                optimal = (own == best) & (self.visited @ value < own)
                keep[i] = optimal.any()
            self.values, self.support = self.values[keep], self.support[keep]
        self.values = np.vstack([self.values, value])
        self.support = np.vstack([self.support, weight])
        return True

    def state_dict(self) -> dict[str, Any]:
        """The CCS, its weights, the visited weights and the queue, as lists."""
        return {
            "values": self.values.tolist(),
            "support": self.support.tolist(),
            "visited": self.visited.tolist(),
            "queue_weights": self.queue_weights.tolist(),
            "queue_priorities": [float(p) for p in self.queue_priorities],
            "ended": self.ended,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore ``state_dict``'s output."""
        shape = (-1, self.num_objectives)
        self.values = np.asarray(state["values"], dtype=np.float64).reshape(shape)
        self.support = np.asarray(state["support"], dtype=np.float64).reshape(shape)
        self.visited = np.asarray(state["visited"], dtype=np.float64).reshape(shape)
        self.queue_weights = np.asarray(state["queue_weights"], dtype=np.float64).reshape(shape)
        self.queue_priorities = np.asarray(state["queue_priorities"], dtype=np.float64)
        self.ended = bool(state["ended"])
