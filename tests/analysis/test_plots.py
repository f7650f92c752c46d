"""The figures are real PNGs of the documented size, drawn from synthetic result frames."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from PIL import Image

from morl import plots
from morl.fronts import OVERALL, mean_column, pareto_front
from morl.study import report

OBJECTIVES = ("landing", "leg_first")


@pytest.fixture(scope="module")
def summary() -> pd.DataFrame:
    rng = np.random.default_rng(3)
    rows = []
    for agent in ("dqn", "pdqn"):
        for scalarizer in ("gymnasium", "thesis"):
            for seed in range(3):
                rows.append(
                    {
                        "run_id": f"{agent}-{scalarizer}-{seed}",
                        "status": "done",
                        "env_id": "env",
                        "agent": agent,
                        "scalarizer": scalarizer,
                        "seed": seed,
                        "steps": 1000,
                        mean_column("landing"): rng.normal(0, 50),
                        mean_column("leg_first"): rng.normal(0, 1),
                    }
                )
    rows.append(_random_row({"landing": -100.0, "leg_first": 0.0}))
    return pd.DataFrame(rows)


def _random_row(means: dict[str, float]) -> dict:
    # The summary's random-policy reference row of the env.
    row = {"run_id": "random:env", "status": "reference", "env_id": "env", "agent": "random"}
    row.update(scalarizer="-", seed=0, steps=0)
    return {**row, **{mean_column(name): value for name, value in means.items()}}


def _assert_png(path, name):
    width, height = plots.FIGURE_SIZES[name]
    with Image.open(path) as image:
        assert image.format == "PNG"
        assert image.size == (int(width * plots.DPI), int(height * plots.DPI))
        pixels = np.asarray(image.convert("L"))
    # A real figure, not a blank canvas: many distinct grey levels.
    assert len(np.unique(pixels)) > 20


def test_learning_curves(tmp_path, summary):
    steps = np.arange(0, 1001, 250)
    rows = []
    for _, run in summary[summary["status"] == "done"].iterrows():
        for metric in ("utility", *OBJECTIVES):
            for step in steps:
                rows.append(
                    {
                        "agent": run["agent"],
                        "scalarizer": run["scalarizer"],
                        "seed": run["seed"],
                        "step": step,
                        "metric": metric,
                        "value": step / 10 + run["seed"],
                    }
                )
    path = plots.plot_learning_curves(pd.DataFrame(rows), tmp_path / "curves.png")
    _assert_png(path, "learning_curves")


def test_pareto_front_scatter(tmp_path, summary):
    front = pareto_front(summary, OBJECTIVES)
    assert set(front["scope"]) == {OVERALL, "dqn", "pdqn"}
    path = plots.plot_pareto_front(
        summary, front, *OBJECTIVES, tmp_path / "front.png", reference=(-200.0, -2.0)
    )
    _assert_png(path, "pareto_front")


@pytest.mark.parametrize("seeds", [1, 3])
def test_front_of_means_with_interval_bars(tmp_path, summary, seeds):
    from morl.fronts import front_of_means

    runs = summary[(summary["agent"] == "random") | (summary["seed"] < seeds)]
    means = front_of_means(runs, OBJECTIVES)
    assert len(means) == 4 and means["on_front"].any()
    assert means["ci_landing"].isna().all() == (seeds == 1)  # one seed: no interval
    path = plots.plot_front_of_means(
        means, *OBJECTIVES, tmp_path / "means.png", reference=(-200.0, -2.0)
    )
    _assert_png(path, "front_of_means")


def test_front_of_means_legend_names_every_agent(tmp_path, summary, monkeypatch):
    from morl.fronts import front_of_means

    means = front_of_means(summary, OBJECTIVES)
    # One agent wholly dominated: it must still be named, and marked as such.
    means.loc[means["agent"] == "pdqn", mean_column("landing")] -= 1000.0
    means["on_front"] = means["agent"] != "pdqn"
    legends = []
    save = plots._save

    def record(figure, *args, **kwargs):
        legends.append([text.get_text() for text in figure.legends[0].get_texts()])
        return save(figure, *args, **kwargs)

    monkeypatch.setattr(plots, "_save", record)
    plots.plot_front_of_means(means, *OBJECTIVES, tmp_path / "means.png")
    (labels,) = legends
    assert "dqn" in labels and "pdqn (all dominated)" in labels
    assert "pdqn" not in labels and "dqn (all dominated)" not in labels
    # Two scalarizers per agent: each is named by its marker, and no point carries a label
    # that a close neighbour's could cover.
    assert {"gymnasium", "thesis"} <= set(labels)


def test_front_of_means_tells_an_agents_scalarizers_apart_by_marker(tmp_path, summary, monkeypatch):
    from morl.fronts import front_of_means

    means = front_of_means(summary[summary["agent"] != "random"], OBJECTIVES)
    drawn = []
    save = plots._save

    def record(figure, *args, **kwargs):
        (axis,) = figure.axes
        drawn.append(
            {
                (line.get_color(), line.get_marker())
                for line in axis.lines
                # the points, not the error bars' caps ("_" and "|") nor the staircase
                if len(line.get_xdata()) and line.get_marker() not in (None, "None", "", "_", "|")
            }
        )
        assert not axis.texts, "the points are named in the legend, not on the axes"
        return save(figure, *args, **kwargs)

    monkeypatch.setattr(plots, "_save", record)
    plots.plot_front_of_means(means, *OBJECTIVES, tmp_path / "means.png")
    (styles,) = drawn
    # 2 agents x 2 scalarizers: four distinct pairs, one colour per agent, one marker per
    # scalarizer.
    assert len(styles) == 4
    assert len({marker for _, marker in styles}) == 2
    assert len({color for color, _ in styles}) == 2


def test_objective_pairs_and_final_returns(tmp_path, summary):
    _assert_png(
        plots.plot_objective_pairs(summary, OBJECTIVES, tmp_path / "pairs.png"), "objective_pairs"
    )
    _assert_png(
        plots.plot_final_returns(summary, OBJECTIVES, tmp_path / "final.png"), "final_returns"
    )


def test_markdown_table():
    frame = pd.DataFrame({"scope": ["overall", "a|b"], "hypervolume": [12.34567, float("nan")]})
    assert report.markdown_table(frame) == (
        "| scope | hypervolume |\n| --- | --- |\n| overall | 12.35 |\n| a\\|b |  |"
    )


def test_runs_on_one_point_of_the_front_share_one_label():
    front = pd.DataFrame(
        {
            "agent": ["dqn", "dqn", "pdqn"],
            "scalarizer": ["gymnasium", "thesis", "thesis"],
            "seed": [0, 1, 0],
            mean_column("landing"): [100.0, 100.0, -100.0],
            mean_column("leg_first"): [0.0, 0.0, 1.0],
        }
    )
    columns = [mean_column(o) for o in OBJECTIVES]
    assert plots.front_labels(front, columns) == [
        ((100.0, 0.0), "dqn / gymnasium (seed 0)\ndqn / thesis (seed 1)"),
        ((-100.0, 1.0), "pdqn / thesis (seed 0)"),
    ]


def test_long_labels_break_after_separators():
    label = "lexicographic{order=[landing,leg_first,shaping,fuel];thresholds={landing:50}}"
    assert plots.wrap_label(label) == (
        "lexicographic{order=[landing,\nleg_first,shaping,fuel];\nthresholds={landing:50}}"
    )
    assert plots.wrap_label("gymnasium") == "gymnasium"
    # A run with no break chance stays whole, even past the width.
    assert plots.wrap_label("x" * 30 + ",y", width=10) == "x" * 30 + ",\ny"


def test_one_objective_still_gets_a_figure_of_every_kind(tmp_path, summary):
    one = summary.drop(columns=[mean_column("leg_first")])
    _assert_png(
        plots.plot_objective_pairs(one, ["landing"], tmp_path / "pairs.png"), "objective_pairs"
    )
    _assert_png(plots.plot_final_returns(one, ["landing"], tmp_path / "final.png"), "final_returns")


def test_report_warns_when_no_run_beats_the_reference_point(tmp_path, summary):
    from morl.fronts import indicators
    from morl.study.analysis import Analysis

    full = summary.assign(utility_mean=np.nan, solved_step=np.nan, wall_seconds=np.nan)

    def report_text(reference):
        table = indicators(full, OBJECTIVES, reference, np.eye(2))
        front = pareto_front(full, OBJECTIVES)
        analysis = Analysis(tmp_path, full, front, table, OBJECTIVES, reference, OBJECTIVES)
        return report._report(analysis, [])

    warning = "Every hypervolume is 0: no run is better than the reference point [500.0, 5.0]"
    assert warning in report_text((500.0, 5.0))
    assert "Every hypervolume is 0" not in report_text((-500.0, -5.0))


def test_plotting_keeps_the_callers_matplotlib_backend(tmp_path, summary):
    import subprocess
    import sys

    # A fresh interpreter: this test process may already have a backend chosen.
    frame = tmp_path / "summary.pkl"
    summary.to_pickle(frame)
    script = (
        "import sys, matplotlib, pandas as pd\n"
        "matplotlib.use('svg')  # a caller's own choice, as a notebook makes one\n"
        "from morl import plots\n"
        f"plots.plot_final_returns(pd.read_pickle({str(frame)!r}), {list(OBJECTIVES)!r}, "
        f"{str(tmp_path / 'final.png')!r})\n"
        "print(matplotlib.get_backend())\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "svg"
    _assert_png(tmp_path / "final.png", "final_returns")


def _synthetic(objectives: tuple[str, ...], seeds: int) -> pd.DataFrame:
    # Two agents x two scalarizers x ``seeds``, a failed run (no returns), a random row.
    rng = np.random.default_rng(len(objectives) * 10 + seeds)
    rows = []
    for agent in ("dqn", "pdqn"):
        for scalarizer in ("a", "b"):
            for seed in range(seeds):
                row = {"run_id": f"{agent}{scalarizer}{seed}", "status": "done", "env_id": "env"}
                row.update(agent=agent, scalarizer=scalarizer, seed=seed, steps=1000)
                row.update({mean_column(o): rng.normal(0, 10) for o in objectives})
                rows.append(row)
    rows.append(
        {
            "run_id": "failed",
            "status": "failed",
            "env_id": "env",
            "agent": "dqn",
            "scalarizer": "c",
            "seed": 0,
            "steps": 1000,
            **{mean_column(o): np.nan for o in objectives},
        }
    )
    rows.append(_random_row(dict.fromkeys(objectives, -20.0)))
    return pd.DataFrame(rows)


@pytest.mark.parametrize(("count", "seeds"), [(1, 3), (2, 1), (4, 3)])
def test_every_figure_renders_for_one_to_four_objectives_one_seed_and_a_failed_run(
    tmp_path, count, seeds
):
    from morl.fronts import front_of_means

    objectives = ("landing", "leg_first", "shaping", "fuel")[:count]
    frame = _synthetic(objectives, seeds)
    done = frame[frame["status"] == "done"]
    curves = pd.DataFrame(
        [
            {
                "agent": r.agent,
                "scalarizer": r.scalarizer,
                "seed": r.seed,
                "step": step,
                "metric": metric,
                "value": step / 100 + r.seed,
            }
            for r in done.itertuples()
            for metric in ("utility", *objectives)
            for step in (0, 500, 1000)
        ]
    )
    _assert_png(plots.plot_learning_curves(curves, tmp_path / "c.png"), "learning_curves")
    _assert_png(
        plots.plot_objective_pairs(frame, objectives, tmp_path / "p.png"), "objective_pairs"
    )
    _assert_png(plots.plot_final_returns(frame, objectives, tmp_path / "f.png"), "final_returns")
    if count >= 2:
        pair = objectives[:2]
        front = pareto_front(frame, pair)
        _assert_png(
            plots.plot_pareto_front(frame, front, *pair, tmp_path / "front.png", (-30.0, -30.0)),
            "pareto_front",
        )
        means = front_of_means(frame, pair)
        _assert_png(
            plots.plot_front_of_means(means, *pair, tmp_path / "m.png", (-30.0, -30.0)),
            "front_of_means",
        )
        _assert_png(
            plots.plot_attainment(frame, *pair, tmp_path / "a.png", (-30.0, -30.0)), "attainment"
        )


def test_a_reference_far_below_the_data_is_marked_on_the_axes_edge():
    reference_placement = plots.reference_placement
    # Near the data (within one span of the axes, here 0..10 by 0..10): drawn where it is.
    assert reference_placement([-5.0, -9.0], (0.0, 10.0), (0.0, 10.0)) == ((-5.0, -9.0), False)
    # The lander's shaping reference, -2418, against shaping means of 100..300: moved onto the
    # bottom edge, while landing's -101 (within the landing span) stays.
    assert reference_placement([-101.0, -2418.0], (-250.0, 320.0), (100.0, 300.0)) == (
        (-101.0, 100.0),
        True,
    )
    # Both coordinates far: the corner.
    assert reference_placement([-1e6, -1e6], (0.0, 1.0), (2.0, 3.0)) == ((0.0, 2.0), True)


def test_a_long_point_label_right_of_the_middle_stays_inside_the_axes():
    # A point on the right leans its label to the left; the label of a long agent and
    # scalarizer name must be broken into lines that fit before the axes' left edge.
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    # The axes as wide as a one-panel figure's beside its legend (about 4 inches).
    figure, axis = plt.subplots(figsize=(5.0, 4.0))
    try:
        axis.scatter([-50.0, 180.0, 93.0], [160.0, 220.0, 203.0])
        label = "vector-dqn-annealed-mse / chebyshev-augmented"
        plots._label_points(axis, [((93.0, 203.0), label)])
        (annotation,) = axis.texts
        assert all(
            len(line) <= plots.LABEL_LINE_WIDTH for line in annotation.get_text().split("\n")
        )
        assert annotation.get_text().replace("\n", " ") == label
        figure.canvas.draw()
        renderer = figure.canvas.get_renderer()
        box, frame = annotation.get_window_extent(renderer), axis.get_window_extent(renderer)
        assert frame.x0 <= box.x0 and box.x1 <= frame.x1
    finally:
        plt.close(figure)
