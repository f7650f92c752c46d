"""Learning-curve measures of a run's training episodes: when a run's moving average reaches
an env's solved threshold (``steps_to_threshold``), and the course report's "episodes to solve"
of a configuration over its seeds (``episodes_to_solve``). They take data frames and arrays and
know nothing of studies."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from morl import scalarizers

if TYPE_CHECKING:
    import pandas as pd

SOLVED_WINDOW = 100  # episodes in the moving average that "solved" is judged on


def threshold_score(episodes: pd.DataFrame, objectives: tuple[str, ...]) -> pd.Series | None:
    """Each episode's return on the scale of the env's solved threshold, or None if unknown.

    A one-objective env's return is its own scale; the lander's threshold (200) is on
    Gymnasium's scalar reward, the ``gymnasium`` weighting of its objectives.
    """
    import pandas as pd

    if len(objectives) == 1:
        return episodes[f"return_{objectives[0]}"].astype(float)
    preset = scalarizers.get("gymnasium")
    if preset.objectives is None or tuple(preset.objectives) != tuple(objectives):
        return None
    returns = episodes[[f"return_{name}" for name in objectives]].to_numpy(dtype=np.float64)
    return pd.Series(preset.utility(returns), index=episodes.index)


def steps_to_threshold(
    episodes: pd.DataFrame,
    objectives: tuple[str, ...],
    threshold: float,
    window: int = SOLVED_WINDOW,
) -> tuple[float, float]:
    """Steps and episodes until the mean of the last ``window`` episodes reaches ``threshold``.

    The mean needs ``window`` full episodes (as the thesis measures "solved"). NaN when the run
    never got there.
    """
    score = threshold_score(episodes, objectives)
    if score is None or len(score) < window:
        return math.nan, math.nan
    moving = score.rolling(window, min_periods=window).mean()
    reached = np.flatnonzero(moving.to_numpy() >= threshold)
    if len(reached) == 0:
        return math.nan, math.nan
    first = int(reached[0])
    return float(episodes["step"].iloc[first]), float(first + 1)


def episodes_to_solve(
    scores: Sequence[ArrayLike], threshold: float, window: int = SOLVED_WINDOW
) -> tuple[float, bool]:
    """The course report's "episodes to solve" of one configuration over its runs (seeds).

    ``scores``: each run's per-episode scores, in order (runs may have different numbers of
    episodes). The runs' curves are averaged episode by episode over the runs that have that
    episode (a masked mean, so a short run does not pull the mean down where it has ended);
    the result is the first episode at which the mean of the last ``window`` episodes of that
    curve reaches ``threshold``, minus ``window``. Returns ``(value, solved)``; a curve that
    never gets there gives its number of episodes, a bound below the true value, with
    ``solved`` False.
    """
    curves = [np.asarray(run, dtype=np.float64).reshape(-1) for run in scores]
    if not curves:
        raise ValueError("episodes_to_solve needs the scores of at least one run")
    length = max(len(curve) for curve in curves)
    stacked = np.full((len(curves), length), np.nan)
    for row, curve in enumerate(curves):
        stacked[row, : len(curve)] = curve
    counts = np.isfinite(stacked).sum(axis=0)
    mean = np.where(counts > 0, np.nansum(stacked, axis=0) / np.maximum(counts, 1), np.nan)
    if length >= window:
        # moving[j]: the mean of episodes j+1 .. j+window (1-based), so solving at the end of
        # that window is episode j+window, and j episodes to solve.
        moving = np.convolve(mean, np.ones(window) / window, mode="valid")
        reached = np.flatnonzero(moving >= threshold)
        if reached.size:
            return float(reached[0]), True
    return float(length), False
