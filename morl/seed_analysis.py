"""Fronts and indicators that account for seeds: what an agent reaches, and how reliably.

A study trains each configuration (env, agent, scalarizer) under several seeds. Pooling every
seed's run into one front lets a single lucky seed stand for its configuration, and a pooled
hypervolume grows with the number of seeds. This module gives the two views that do not:

- **the front of configuration means**: each configuration's final evaluation averaged over
  its seeds, with a Student-t confidence interval per objective (``mean_interval``);
- **per-seed fronts**: for each seed, the front of that seed's runs, its hypervolume, expected
  utility and cardinality; summarised over seeds as the mean, a percentile-bootstrap 95%
  confidence interval of the mean and the interquartile mean (``over_seeds``), as rliable
  (Agarwal et al., 2021) recommends for few-seed RL results;
- **empirical attainment surfaces** (``attainment_surface``): which trade-offs the best, the
  median and the worst seed each reached, for two objectives.

Every function takes plain arrays; ``morl.fronts`` (``front_of_means``, ``seed_indicators``)
applies them to a study's summary.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

CONFIDENCE = 0.95
BOOTSTRAP_RESAMPLES = 10_000
BOOTSTRAP_SEED = 0  # the intervals are the same on every call


@dataclass(frozen=True)
class OverSeeds:
    """One quantity measured once per seed, summarised over the seeds."""

    mean: float
    ci_low: float  # percentile-bootstrap interval of the mean (CONFIDENCE)
    ci_high: float
    iqm: float  # interquartile mean: the mean of the middle 50% of the values
    seeds: int

    def as_row(self, name: str) -> dict[str, float]:
        """Columns ``{name}_mean``, ``{name}_ci_low``, ``{name}_ci_high``, ``{name}_iqm``."""
        return {
            f"{name}_mean": self.mean,
            f"{name}_ci_low": self.ci_low,
            f"{name}_ci_high": self.ci_high,
            f"{name}_iqm": self.iqm,
        }


def interquartile_mean(values: ArrayLike) -> float:
    """The mean of the values between the 25th and 75th percentiles, rliable's IQM: 25% of
    the values (rounded down) are dropped from each end, so with fewer than 4 values it is
    the plain mean."""
    array = np.sort(_values(values))
    cut = int(0.25 * len(array))
    return float(array[cut : len(array) - cut].mean())


def bootstrap_interval(
    values: ArrayLike,
    confidence: float = CONFIDENCE,
    resamples: int = BOOTSTRAP_RESAMPLES,
    seed: int = BOOTSTRAP_SEED,
) -> tuple[float, float]:
    """A percentile-bootstrap interval of the mean: resample the values with replacement,
    and take the central ``confidence`` share of the resampled means. One value gives the
    degenerate interval (v, v)."""
    array = _values(values)
    if len(array) == 1:
        return float(array[0]), float(array[0])
    rng = np.random.default_rng(seed)
    means = array[rng.integers(0, len(array), size=(resamples, len(array)))].mean(axis=1)
    tail = (1.0 - confidence) / 2.0
    low, high = np.quantile(means, [tail, 1.0 - tail])
    return float(low), float(high)


def over_seeds(values: ArrayLike) -> OverSeeds:
    """Mean, bootstrap interval and IQM of one quantity's per-seed values."""
    array = _values(values)
    low, high = bootstrap_interval(array)
    return OverSeeds(float(array.mean()), low, high, interquartile_mean(array), len(array))


def mean_interval(points: ArrayLike, confidence: float = CONFIDENCE) -> np.ndarray:
    """Half-widths [d] of the Student-t confidence interval of the mean of each objective over
    the seeds' points [seeds, d]; NaN with one seed (no spread to measure)."""
    from scipy import stats

    array = np.asarray(points, dtype=np.float64)
    if array.ndim != 2 or len(array) == 0:
        raise ValueError(f"points must be [seeds, d] with at least one seed, got {array.shape}")
    seeds = len(array)
    if seeds == 1:
        return np.full(array.shape[1], math.nan)
    spread = array.std(axis=0, ddof=1) / math.sqrt(seeds)
    return stats.t.ppf(0.5 + confidence / 2.0, seeds - 1) * spread


def _values(values: ArrayLike) -> np.ndarray:
    array = np.asarray(values, dtype=np.float64).reshape(-1)
    if len(array) == 0:
        raise ValueError("need at least one value (one per seed)")
    if not np.all(np.isfinite(array)):
        raise ValueError("the per-seed values must be finite")
    return array


def attainment_surface(point_sets: list[ArrayLike], level: int) -> np.ndarray:
    """The ``level``-th empirical attainment surface of per-seed point sets (2 objectives,
    both maximised): the boundary of the region that at least ``level`` of the sets attain.

    A set attains a point when one of its points is at least as good in both objectives. Level
    1 bounds what the best seed reached, level n what every seed reached (the worst case), and
    the median level the typical seed. Returns the surface's corners, [m, 2], sorted by the
    first objective descending (the second ascending), as a front is; empty when fewer than
    ``level`` sets have points.
    """
    sets = [np.asarray(points, dtype=np.float64).reshape(-1, 2) for points in point_sets]
    if not 1 <= level <= len(sets):
        raise ValueError(f"level must be in 1..{len(sets)} (the number of sets), got {level}")
    xs = np.unique(np.concatenate([points[:, 0] for points in sets]))[::-1]
    corners: list[tuple[float, float]] = []
    for x in xs:
        # Each set's best second objective among its points at least as good in the first.
        best = np.array(
            [points[points[:, 0] >= x, 1].max(initial=-np.inf) for points in sets], dtype=float
        )
        attained = np.sort(best)[::-1][level - 1]
        if np.isfinite(attained) and (not corners or attained > corners[-1][1]):
            corners.append((float(x), float(attained)))
    return np.array(corners, dtype=np.float64).reshape(-1, 2)
