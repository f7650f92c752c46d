"""Non-dominated sets, hypervolume and expected utility against small cases worked by hand."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from morl.pareto import (
    expected_utility,
    hypervolume,
    indicators,
    mean_column,
    non_dominated,
    pareto_front,
    steps_to_threshold,
)


def test_non_dominated_two_objectives():
    # (1,1) is beaten by (2,2); (2,1) by (2,2) weakly; duplicates of a front point both stay.
    points = [[1, 3], [2, 2], [3, 1], [1, 1], [2, 2], [0, 4], [2, 1]]
    assert non_dominated(points).tolist() == [0, 1, 2, 4, 5]


def test_non_dominated_three_objectives_and_edge_cases():
    points = [[1, 0, 0], [0, 1, 0], [0, 0, 1], [0.5, 0.5, 0.5], [0.4, 0.4, 0.4]]
    assert non_dominated(points).tolist() == [0, 1, 2, 3]
    assert non_dominated([[5.0, -1.0]]).tolist() == [0]
    assert non_dominated(np.zeros((0, 2))).tolist() == []
    with pytest.raises(ValueError, match="finite"):
        non_dominated([[1.0, math.nan]])


def test_hypervolume_two_objectives():
    # Staircase of (1,3), (2,2), (3,1) over (0,0): 3*1 + 2*1 + 1*1 = 6.
    assert hypervolume([[1, 3], [2, 2], [3, 1]], [0, 0]) == pytest.approx(6.0)
    # Dominated and duplicate points add nothing.
    assert hypervolume([[1, 3], [2, 2], [3, 1], [1, 1], [2, 2]], [0, 0]) == pytest.approx(6.0)
    # Only (2,2) is strictly better than (1,1) in both objectives: a 1 x 1 box.
    assert hypervolume([[1, 3], [2, 2], [3, 1]], [1, 1]) == pytest.approx(1.0)
    # Negative returns, as on the lander: (-50, 0) over (-100, -2) is 50 x 2.
    assert hypervolume([[-50, 0]], [-100, -2]) == pytest.approx(100.0)
    assert hypervolume([[-150, 0]], [-100, -2]) == 0.0


def test_hypervolume_three_objectives():
    assert hypervolume([[2, 3, 4]], [1, 1, 1]) == pytest.approx(6.0)
    # 1 + 2*0.5*0.5 - overlap [1,2]x[1,1.5]x[1,1.5] = 1 + 0.5 - 0.25.
    assert hypervolume([[2, 2, 2], [3, 1.5, 1.5]], [1, 1, 1]) == pytest.approx(1.25)
    with pytest.raises(ValueError, match="ref has 2 values but the points have 3 objectives"):
        hypervolume([[2, 2, 2]], [0, 0])


def test_expected_utility():
    points = [[1, 3], [2, 2], [3, 1]]
    # Best utilities: w=(1,0) -> 3, w=(.5,.5) -> 2, w=(0,1) -> 3.
    weights = [[1, 0], [0.5, 0.5], [0, 1]]
    assert expected_utility(points, weights) == pytest.approx(8 / 3)
    assert expected_utility([[2, 2]], weights) == pytest.approx(2.0)
    with pytest.raises(ValueError, match="weights have 3 objectives but the points have 2"):
        expected_utility(points, [[1, 0, 0]])


def _summary() -> pd.DataFrame:
    rows = [
        ("a1", "done", "dqn", 1.0, 3.0),
        ("a2", "done", "dqn", 2.0, 1.0),
        ("b1", "done", "pdqn", 3.0, 1.0),
        ("b2", "done", "pdqn", 0.5, 0.5),
        ("c1", "failed", "pdqn", math.nan, math.nan),
        ("random:env", "reference", "random", 10.0, 10.0),
    ]
    return pd.DataFrame(
        [
            {
                "run_id": r,
                "status": s,
                "env_id": "env",
                "agent": a,
                "scalarizer": "linear",
                "seed": 0,
                mean_column("x"): x,
                mean_column("y"): y,
            }
            for r, s, a, x, y in rows
        ]
    )


def test_front_and_indicators_per_agent_and_overall():
    summary = _summary()
    front = pareto_front(summary, ("x", "y"))
    by_scope = {scope: sorted(rows["run_id"]) for scope, rows in front.groupby("scope")}
    # The random reference and the failed run are never on a front.
    assert by_scope == {"overall": ["a1", "b1"], "dqn": ["a1", "a2"], "pdqn": ["b1"]}
    table = indicators(summary, ("x", "y"), (0.0, 0.0), np.array([[1.0, 0.0], [0.0, 1.0]]))
    rows = table.set_index("scope")
    # overall: (1,3) and (3,1) over (0,0): 3 + 3 - 1 = 5; dqn: (1,3), (2,1): 3 + 2 - 1 = 4.
    assert rows.loc["overall", "hypervolume"] == pytest.approx(5.0)
    assert rows.loc["dqn", "hypervolume"] == pytest.approx(4.0)
    assert rows.loc["pdqn", "hypervolume"] == pytest.approx(3.0)
    assert rows.loc["overall", "expected_utility"] == pytest.approx(3.0)
    assert rows.loc["dqn", "expected_utility"] == pytest.approx(2.5)
    assert rows["cardinality"].to_dict() == {"overall": 2, "dqn": 2, "pdqn": 1}
    assert rows["runs"].to_dict() == {"overall": 4, "dqn": 2, "pdqn": 2}


def test_steps_to_threshold_uses_a_full_100_episode_window():
    returns = [0.0] * 100 + [300.0] * 70
    episodes = pd.DataFrame({"step": [10 * (i + 1) for i in range(170)], "return_reward": returns})
    # The window ending at episode i holds i - 99 returns of 300: 3 (i - 99) >= 200 from i = 166.
    assert steps_to_threshold(episodes, ("reward",), 200.0) == (1670.0, 167.0)
    never = steps_to_threshold(episodes.iloc[:160], ("reward",), 200.0)
    assert all(math.isnan(v) for v in never)


def test_steps_to_threshold_on_the_lander_uses_the_gymnasium_weighting():
    objectives = ("landing", "leg_first", "shaping", "fuel")
    n = 100
    # landing + shaping + fuel = 100 + 150 - 40 = 210 >= 200; leg_first (weight 0) is ignored.
    episodes = pd.DataFrame(
        {
            "step": np.arange(1, n + 1) * 300,
            "return_landing": [100.0] * n,
            "return_leg_first": [-1000.0] * n,
            "return_shaping": [150.0] * n,
            "return_fuel": [-40.0] * n,
        }
    )
    assert steps_to_threshold(episodes, objectives, 200.0) == (30000.0, 100.0)
    episodes["return_fuel"] = -60.0
    assert all(math.isnan(v) for v in steps_to_threshold(episodes, objectives, 200.0))
