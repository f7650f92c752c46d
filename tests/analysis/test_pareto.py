"""Non-dominated sets, hypervolume and expected utility against small cases worked by hand."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest

from morl.curves import steps_to_threshold
from morl.fronts import indicators, mean_column, pareto_front, weight_column
from morl.pareto import (
    distinct_front,
    expected_utility,
    hypervolume,
    inverted_generational_distance,
    maximum_utility_loss,
    non_dominated,
    sparsity,
)
from morl.study.analysis import analyse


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


def test_envs_that_share_an_id_are_analysed_apart_by_their_labels():
    calm, windy = _summary(), _summary()
    calm["env"], windy["env"] = "lander", "lander{enable_wind=True}"
    windy[mean_column("x")] *= 10  # the windy runs would dominate every calm one if pooled
    both = pd.concat([calm, windy], ignore_index=True)
    front = pareto_front(both, ("x", "y"))
    overall = front[front["scope"] == "overall"]
    assert sorted(map(tuple, overall[["env", "run_id"]].to_numpy())) == [
        ("lander", "a1"),
        ("lander", "b1"),
        ("lander{enable_wind=True}", "a1"),
        ("lander{enable_wind=True}", "b1"),
    ]
    table = indicators(both, ("x", "y"), (0.0, 0.0), np.array([[1.0, 0.0], [0.0, 1.0]]))
    assert list(table["env"]) == ["lander"] * 3 + ["lander{enable_wind=True}"] * 3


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


SUMMARY_STUDY = """\
name: summary
output: {output}
envs:
  - id: morl/MOLunarLander-v0
agents:
  - preset: dqn
  - preset: pdqn
scalarizers:
  - name: thesis
  - name: lexicographic
    params: {order: [0, 1, 2, 3]}
seeds: [0]
steps: 30000
evaluation: {every: 0, episodes: 2}
pareto:
  objectives: [landing, leg_first]
  reference: [-150, -1.5]
"""


def test_analyse_writes_the_summary_front_and_indicators_of_a_results_folder(tmp_path):
    from morl.io import atomic_write_json, atomic_write_text
    from morl.study.expand import expand
    from morl.study.layout import DONE_MARKER, ResultsLayout
    from morl.study.validate import load_study_text

    loaded = load_study_text(SUMMARY_STUDY.replace("{output}", str(tmp_path)))
    layout = ResultsLayout(tmp_path / "summary")
    layout.write_study(loaded.resolved())
    runs = expand(loaded)
    assert [(r.agent, r.scalarizer_label) for r in runs] == [
        ("dqn", "thesis"),
        ("dqn", "lexicographic"),
        ("pdqn", "thesis"),
        ("pdqn", "lexicographic"),
    ]
    finals = {  # landing, leg_first, shaping, fuel
        0: [100.0, 1.0, 50.0, -10.0],
        1: [-100.0, 0.0, 0.0, -5.0],
        2: [0.0, -1.0, 20.0, -20.0],
    }
    for index, mean in finals.items():
        directory = layout.run_dir(runs[index].run_id)
        atomic_write_json(
            directory / "final_evaluation.json",
            {
                "objectives": ["landing", "leg_first", "shaping", "fuel"],
                "mean": mean,
                "std": [1.0, 0.5, 2.0, 0.25],
                "utility_mean": 7.5 if index != 1 else None,
                "utility_std": 0.5 if index != 1 else None,
                **(
                    {"gymnasium_score_mean": 42.0, "gymnasium_score_std": 3.0} if index == 0 else {}
                ),
            },
        )
        # 200 training episodes that score 250 on Gymnasium's weighting from episode 101 on.
        scores = [0.0] * 100 + [250.0] * 100
        rows = "".join(f"{200 * (i + 1)},{i},200,0,{s},0,0,0\n" for i, s in enumerate(scores))
        atomic_write_text(
            directory / "episodes.csv",
            "step,episode,length,utility,return_landing,return_leg_first,return_shaping,"
            "return_fuel\n" + rows,
        )
        atomic_write_json(directory / DONE_MARKER, {"wall_seconds": 12.0})
    atomic_write_json(layout.error_of(runs[3].run_id), {"error": "NonFiniteLossError: step 7"})

    analysis = analyse(layout.root)
    summary = pd.read_parquet(layout.summary)
    assert list(summary["status"]) == ["done", "done", "done", "failed", "reference"]
    assert list(summary["env"]) == ["morl/MOLunarLander-v0"] * 5
    assert list(summary["preset"]) == ["dqn", "dqn", "pdqn", "pdqn", "random"]
    assert summary.loc[3, "error"] == "NonFiniteLossError: step 7"
    for column in ("env_id", "agent", "scalarizer", "scalarizer_config", "seed", "steps"):
        assert summary[column].notna().all(), column
    thesis = summary.iloc[0]
    assert thesis[mean_column("landing")] == 100.0 and thesis["std_leg_first"] == 0.5
    assert thesis["utility_mean"] == 7.5 and thesis["eval_every"] == 0
    # Gymnasium's own score travels with the run into the summary.
    assert thesis["gymnasium_score_mean"] == 42.0 and thesis["gymnasium_score_std"] == 3.0
    assert math.isnan(summary.loc[1, "gymnasium_score_mean"])
    assert [thesis[weight_column(o)] for o in ("landing", "leg_first", "shaping", "fuel")] == [
        5.0,
        50.0,
        1.0,
        1.0,
    ]
    assert math.isnan(summary.loc[1, weight_column("landing")])  # lexicographic: no weights
    # The mean of the last 100 episodes reaches 200 once 80 of them score 250: at episode 180.
    assert (thesis["solved_step"], thesis["solved_episode"]) == (36000.0, 180.0)
    assert thesis["reward_threshold"] == 200.0
    random = summary.iloc[4]
    assert (random["agent"], random["eval_episodes"]) == ("random", 2)
    assert random[mean_column("landing")] in (-100.0, 0.0, 100.0)

    front = pd.read_csv(layout.pareto)
    assert {(r.scope, r.run_id) for r in front.itertuples()} == {
        ("overall", runs[0].run_id),
        ("dqn", runs[0].run_id),
        ("pdqn", runs[2].run_id),
    }
    table = pd.read_csv(layout.indicators).set_index("scope")
    # overall and dqn: (100, 1) over (-150, -1.5): 250 x 2.5; pdqn: (0, -1): 150 x 0.5.
    assert table.loc["overall", "hypervolume"] == pytest.approx(625.0)
    assert table.loc["pdqn", "hypervolume"] == pytest.approx(75.0)
    assert table["cardinality"].to_dict() == {"overall": 1, "dqn": 1, "pdqn": 1}
    assert analysis.objectives == ("landing", "leg_first")

    # Normalised by the lander's documented bounds (landing +-100, leg_first +-1), the same
    # runs' indicators are the raw ones over the bounds' box: 625 / (200 x 2) and 75 / 400;
    # the reference (-150, -1.5) becomes (-0.25, -0.25). Both are stored with the results.
    scaled = load_study_text(
        SUMMARY_STUDY.replace("{output}", str(tmp_path)).replace(
            "reference: [-150, -1.5]", "reference: [-150, -1.5]\n  normalise: true"
        )
    )
    layout.write_study(scaled.resolved())
    analysis = analyse(layout.root)
    table = pd.read_csv(layout.indicators).set_index("scope")
    assert table["normalised"].all()
    assert table.loc["overall", "hypervolume"] == pytest.approx(625.0 / 400.0)
    assert table.loc["pdqn", "hypervolume"] == pytest.approx(75.0 / 400.0)
    stored = json.loads((layout.root / "normalisation.json").read_text())["morl/MOLunarLander-v0"]
    assert (stored["low"], stored["high"]) == ([-100.0, -1.0], [100.0, 1.0])
    assert stored["reference_normalised"] == pytest.approx([-0.25, -0.25])
    assert analysis.normalisation == json.loads((layout.root / "normalisation.json").read_text())


def test_normalisation_needs_bounds_of_every_pareto_objective():
    from morl.study.errors import StudyValidationError
    from morl.study.validate import load_study_text

    cartpole = """\
name: n
envs: [{id: CartPole-v1}]
agents: [{preset: dqn}]
scalarizers: [{name: linear, params: {weights: [1]}}]
seeds: [0]
steps: 100
pareto: {reference: [0], normalise: true}
"""
    cases = {
        "": "CartPole-v1 documents no bounds of its returns; give them as pareto.bounds",
        ", bounds: [[0, 500], [0, 1]]": "2 [low, high] pairs given, but there are 1 Pareto",
        ", bounds: [[500, 0]]": "pareto.bounds[0]: low (500) must be below high (0)",
    }
    for extra, expected in cases.items():
        with pytest.raises(StudyValidationError) as caught:
            load_study_text(cartpole.replace("normalise: true", "normalise: true" + extra))
        assert expected in caught.value.report(), caught.value.report()
    with pytest.raises(StudyValidationError, match="bounds are for normalise: true"):
        load_study_text(cartpole.replace("normalise: true", "bounds: [[0, 500]]"))
    loaded = load_study_text(
        cartpole.replace("normalise: true", "normalise: true, bounds: [[0, 500]]")
    )
    assert loaded.study.pareto.bounds == [[0.0, 500.0]]


def test_lander_returns_stay_inside_its_documented_bounds():
    import gymnasium as gym

    import morl.envs  # noqa: F401
    from morl.study.registry import env_return_bounds

    low, high = (np.array(b) for b in env_return_bounds("morl/MOLunarLander-v0", {}))
    env = gym.make("morl/MOLunarLander-v0")
    rng = np.random.default_rng(0)
    for episode in range(10):
        env.reset(seed=episode)
        total, done = np.zeros(4), False
        while not done:
            _, reward, terminated, truncated, _ = env.step(int(rng.integers(4)))
            total += reward
            done = terminated or truncated
        assert np.all(low <= total) and np.all(total <= high), total


def test_distinct_front_keeps_each_point_once():
    points = [[1, 3], [2, 2], [2, 2], [3, 1], [1, 1], [3, 1]]
    assert distinct_front(points).tolist() == [[1, 3], [2, 2], [3, 1]]
    assert distinct_front(np.zeros((0, 2))).shape == (0, 2)


def test_sparsity_by_hand():
    # Sorted per objective: gaps (1, 1) and (1, 1); squares sum to 4, over n - 1 = 2.
    assert sparsity([[1, 3], [2, 2], [3, 1]]) == 2.0
    # Uneven gaps: objective 0 gaps 1 and 3 (1 + 9), objective 1 gaps 2 and 2 (4 + 4): 18 / 2.
    assert sparsity([[0, 4], [1, 2], [4, 0]]) == 9.0
    # Three objectives, two points: gaps 2, 0, 1 squared, over 1.
    assert sparsity([[0, 1, 1], [2, 1, 0]]) == 5.0
    assert sparsity([[5, 5]]) == 0.0
    assert sparsity(np.zeros((0, 2))) == 0.0


def test_inverted_generational_distance_by_hand():
    front = [[1, 3], [2, 2], [3, 1]]
    assert inverted_generational_distance(front, front) == 0.0
    # (2, 2) is sqrt(2) from its nearest point, the other two are found: mean sqrt(2) / 3.
    assert inverted_generational_distance([[1, 3], [3, 1]], front) == pytest.approx(
        math.sqrt(2) / 3
    )
    # Extra points beyond the front do not lower it below 0, nor raise it.
    assert inverted_generational_distance([*front, [0, 0]], front) == 0.0
    with pytest.raises(ValueError, match="objectives"):
        inverted_generational_distance([[1, 2, 3]], front)


def test_maximum_utility_loss_by_hand():
    front = [[1, 3], [2.5, 2.5], [3, 1]]
    weights = [[0.5, 0.5], [1, 0], [0, 1]]
    # Only the even weight loses: 2.5 on the front against 2 for the best of the points.
    assert maximum_utility_loss([[1, 3], [3, 1]], front, weights) == 0.5
    assert maximum_utility_loss(front, front, weights) == 0.0
    # A set better than the reference loses nothing, and says so with a negative number.
    assert maximum_utility_loss([[4, 4]], front, weights) == -1.0
    with pytest.raises(ValueError, match="weights"):
        maximum_utility_loss(front, front, [[1, 0, 0]])


def test_cardinality_counts_distinct_points_and_sparsity_is_the_fronts():
    # Two runs with the same final returns are one point of the front, as morl-baselines
    # counts it; a dominated run changes neither indicator.
    summary = pd.DataFrame(
        {
            "run_id": ["a", "b", "c", "d"],
            "status": "done",
            "env": "e",
            "agent": "x",
            "scalarizer": "s",
            "seed": 0,
            mean_column("p"): [1.0, 1.0, 3.0, 0.0],
            mean_column("q"): [3.0, 3.0, 1.0, 0.0],
        }
    )
    table = indicators(summary, ("p", "q"), (0.0, 0.0), np.eye(2)).set_index("scope")
    assert table.loc["overall", "cardinality"] == 2
    assert table.loc["overall", "sparsity"] == 8.0  # gaps 2 and 2, squared, over 1
    assert table.loc["overall", "runs"] == 4
