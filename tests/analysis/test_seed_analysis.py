"""Summaries over seeds on hand-worked values: IQM, bootstrap intervals, t intervals."""

from __future__ import annotations

import math

import numpy as np
import pytest

from morl.seed_analysis import bootstrap_interval, interquartile_mean, mean_interval, over_seeds


def test_interquartile_mean_drops_a_quarter_from_each_end():
    assert interquartile_mean([4, 1, 3, 2]) == 2.5  # keeps 2 and 3
    assert interquartile_mean([1, 2, 3, 4, 5, 6, 7, 100]) == 4.5  # keeps 3, 4, 5, 6
    assert interquartile_mean([5, 1, 9]) == 5.0  # under 4 values: the plain mean


def test_bootstrap_interval_on_hand_worked_cases():
    assert bootstrap_interval([7.0]) == (7.0, 7.0)
    assert bootstrap_interval([3.0, 3.0, 3.0]) == (3.0, 3.0)
    # Two values: a resampled mean is 0, 5 or 10 with chances 1/4, 1/2, 1/4, so the central
    # 95% runs from 0 to 10.
    assert bootstrap_interval([0.0, 10.0]) == (0.0, 10.0)
    values = np.random.default_rng(3).normal(size=12)
    low, high = bootstrap_interval(values)
    assert low < values.mean() < high
    # Same values, same interval: the resampling is seeded.
    assert bootstrap_interval(values) == (low, high)
    narrower = bootstrap_interval(values, confidence=0.5)
    assert low < narrower[0] < narrower[1] < high


def test_over_seeds_collects_the_summaries():
    summary = over_seeds([1.0, 2.0, 6.0])
    assert (summary.mean, summary.iqm, summary.seeds) == (3.0, 3.0, 3)
    assert summary.ci_low < 3.0 < summary.ci_high
    assert summary.as_row("hv") == {
        "hv_mean": 3.0,
        "hv_ci_low": summary.ci_low,
        "hv_ci_high": summary.ci_high,
        "hv_iqm": 3.0,
    }
    with pytest.raises(ValueError, match="at least one value"):
        over_seeds([])
    with pytest.raises(ValueError, match="finite"):
        over_seeds([1.0, math.nan])


def test_mean_interval_is_students_t():
    # Two seeds: the standard error is 1 in both objectives, and t(0.975, 1 dof) = 12.706.
    half = mean_interval([[0.0, 1.0], [2.0, 3.0]])
    np.testing.assert_allclose(half, [12.7062047, 12.7062047], rtol=1e-6)
    # Three seeds [1, 2, 3]: standard error 1 / sqrt(3), t(0.975, 2 dof) = 4.3027.
    np.testing.assert_allclose(mean_interval([[1.0], [2.0], [3.0]]), [4.30265273 / 3**0.5])
    assert np.isnan(mean_interval([[1.0, 2.0]])).all()  # one seed: no spread to measure


def _summary():
    import pandas as pd

    # Env E, objectives (a, b). Agent x under s1 and s2, agent y under s3; seeds 0 and 1.
    rows = [
        ("x", "s1", 0, 4.0, 0.0),
        ("x", "s1", 1, 0.0, 0.0),
        ("x", "s2", 0, 0.0, 4.0),
        ("x", "s2", 1, 1.0, 1.0),
        ("y", "s3", 0, 1.0, 1.0),
        ("y", "s3", 1, 3.0, 3.0),
    ]
    frame = pd.DataFrame(rows, columns=["agent", "scalarizer", "seed", "mean_a", "mean_b"])
    frame.insert(0, "env", "E")
    frame.insert(0, "status", "done")
    failed = {"status": "failed", "env": "E", "agent": "y", "scalarizer": "s3", "seed": 2}
    return pd.concat([frame, pd.DataFrame([failed])], ignore_index=True)


def test_the_front_of_configuration_means():
    from morl.fronts import front_of_means

    table = front_of_means(_summary(), ("a", "b")).set_index("scalarizer")
    assert table.loc["s1", ["mean_a", "mean_b"]].tolist() == [2.0, 0.0]
    assert table.loc["s2", ["mean_a", "mean_b"]].tolist() == [0.5, 2.5]
    assert table.loc["s3", ["mean_a", "mean_b"]].tolist() == [2.0, 2.0]
    assert table["seeds"].tolist() == [2, 2, 2]  # the failed run counts for nothing
    # (2, 2) dominates (2, 0); (0.5, 2.5) is not dominated.
    assert table["on_front"].to_dict() == {"s1": False, "s2": True, "s3": True}
    # s1's landing values 4 and 0: standard error 2, t(0.975, 1 dof) = 12.706.
    assert table.loc["s1", "ci_a"] == pytest.approx(2 * 12.7062047)
    assert table.loc["s1", "ci_b"] == 0.0


def test_indicators_of_each_seeds_front():
    from morl.fronts import seed_indicators

    weights = np.array([[1.0, 0.0], [0.0, 1.0]])
    table = seed_indicators(_summary(), ("a", "b"), (-1.0, -1.0), weights)
    overall = table.set_index("scope").loc["overall"]
    # Seed 0: (4, 0), (0, 4) and (1, 1) are all non-dominated; their boxes above (-1, -1)
    # cover 5 + 5 + 4 - 1 - 2 - 2 + 1 = 10. Seed 1: (3, 3) dominates the rest: 4 x 4 = 16.
    assert overall["seeds"] == 2
    assert overall["hypervolume_mean"] == 13.0
    assert overall["hypervolume_iqm"] == 13.0
    assert (overall["hypervolume_ci_low"], overall["hypervolume_ci_high"]) == (10.0, 16.0)
    assert overall["cardinality_mean"] == 2.0  # 3 and 1
    assert overall["expected_utility_mean"] == 3.5  # max a, max b: 4 and 4, then 3 and 3
    # Agent x alone: seed 0 covers 9, seed 1's front is (1, 1): 4.
    assert table.set_index("scope").loc["x", "hypervolume_mean"] == 6.5


def test_attainment_surfaces_of_three_seeds_by_hand():
    from morl.seed_analysis import attainment_surface

    # Seed a reached (3, 1) and (1, 3), seed b (2, 2), seed c only (0, 0).
    sets = [[[3, 1], [1, 3]], [[2, 2]], [[0, 0]]]
    # Level 1: what some seed reached, the union of the three fronts.
    assert attainment_surface(sets, 1).tolist() == [[3, 1], [2, 2], [1, 3]]
    # Level 2: (2, 1) is reached by a (through (3, 1)) and b; (2, 2) by b alone.
    assert attainment_surface(sets, 2).tolist() == [[2, 1], [1, 2]]
    # Level 3: what every seed reached, c's point.
    assert attainment_surface(sets, 3).tolist() == [[0, 0]]
    # Dominated points of one seed change nothing; an empty seed makes the worst level empty.
    assert attainment_surface([[[3, 1], [1, 3], [1, 1]], [[2, 2]]], 2).tolist() == [[2, 1], [1, 2]]
    assert attainment_surface([[[1, 1]], np.empty((0, 2))], 2).shape == (0, 2)
    with pytest.raises(ValueError, match="level must be in 1..3"):
        attainment_surface(sets, 4)
