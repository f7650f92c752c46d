"""A study on an env with a true front (MO-Gymnasium's deep-sea-treasure) compares its runs
with that front: IGD, maximum utility loss and the hypervolume as a fraction of the front's."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from study_files import cartpole_study

from morl.fronts import KNOWN_FRONT_INDICATORS, mean_column
from morl.pareto import (
    distinct_front,
    hypervolume,
    inverted_generational_distance,
    maximum_utility_loss,
)
from morl.study.analysis import KNOWN_FRONTS_FILE, known_fronts
from morl.study.runner import run_study
from morl.study.validate import load_study_text

pytest.importorskip("mo_gymnasium")

STUDY = """\
name: dst
output: {output}
envs:
  - id: deep-sea-treasure-v0
agents:
  - preset: dqn
scalarizers:
  - name: linear
    sweep: {{list: [[1, 0.1], [0.1, 1]]}}
seeds: [0]
steps: 2000
evaluation: {{every: 0, episodes: 1}}
pareto:
  reference: [0, -25]
"""
# Deep-sea-treasure's convex front (treasure, time penalty), undiscounted.
TREASURES = [0.7, 8.2, 11.5, 14.0, 15.1, 16.1, 19.6, 20.3, 22.4, 23.7]
TIMES = [-1, -3, -5, -7, -8, -9, -13, -14, -17, -19]


def test_the_true_front_is_deep_sea_treasures_and_its_hypervolume_is_worked_by_hand(tmp_path):
    loaded = load_study_text(STUDY.format(output=tmp_path), tmp_path / "dst.yaml")
    front = known_fronts(loaded)["deep-sea-treasure-v0"]
    assert front.tolist() == [[t, float(time)] for t, time in zip(TREASURES, TIMES, strict=True)]
    # The staircase above (0, -25): each treasure's step times its time's height.
    by_hand = sum(
        (t - previous) * (time + 25)
        for t, previous, time in zip(TREASURES, [0.0, *TREASURES[:-1]], TIMES, strict=True)
    )
    assert by_hand == pytest.approx(401.8)
    assert hypervolume(front, [0, -25]) == pytest.approx(by_hand)


def test_a_study_on_it_reports_the_indicators_against_the_true_front(tmp_path):
    path = tmp_path / "dst.yaml"
    path.write_text(STUDY.format(output=tmp_path / "results"))
    assert run_study(path, progress=False, videos=False) == 0
    root = tmp_path / "results" / "dst"
    known = json.loads((root / KNOWN_FRONTS_FILE).read_text())["deep-sea-treasure-v0"]
    assert known["objectives"] == ["treasure", "time_penalty"]
    front = np.asarray(known["points"])
    table = pd.read_csv(root / "indicators.csv").set_index("scope")
    summary = pd.read_parquet(root / "summary.parquet")
    runs = summary[summary["status"] == "done"]
    points = runs[[mean_column("treasure"), mean_column("time_penalty")]].to_numpy()
    found = distinct_front(points)
    weights = np.asarray([[w / 10, 1 - w / 10] for w in range(11)])
    row = table.loc["overall"]
    assert row["igd"] == pytest.approx(inverted_generational_distance(found, front))
    assert row["maximum_utility_loss"] == pytest.approx(maximum_utility_loss(found, front, weights))
    assert row["hypervolume_fraction"] == pytest.approx(
        hypervolume(points, [0, -25]) / hypervolume(front, [0, -25])
    )
    # No policy beats the true front.
    assert 0 < row["hypervolume_fraction"] <= 1 and row["maximum_utility_loss"] >= 0
    seeds = pd.read_csv(root / "indicators_seeds.csv")
    assert all(f"{name}_mean" in seeds.columns for name in KNOWN_FRONT_INDICATORS)


def test_an_env_without_a_true_front_gets_no_such_columns(tmp_path):
    path = tmp_path / "cartpole.yaml"
    path.write_text(cartpole_study("cartpole", 300, output=tmp_path / "results"))
    assert run_study(path, progress=False, videos=False) == 0
    root = tmp_path / "results" / "cartpole"
    columns = pd.read_csv(root / "indicators.csv").columns
    assert not set(KNOWN_FRONT_INDICATORS) & set(columns)
    assert not (root / KNOWN_FRONTS_FILE).exists()


def test_a_study_that_requires_a_known_front_refuses_an_env_without_one(tmp_path, capsys):
    from morl.cli import main

    path = tmp_path / "study.yaml"
    path.write_text(
        f"""\
name: minecart
output: {tmp_path / "out"}
envs:
  - id: minecart-v0
agents:
  - preset: dqn
scalarizers:
  - name: linear
    params: {{weights: [1, 1, 1]}}
seeds: [0]
steps: 1000
pareto:
  reference: [-1, -1, -200]
  known_front: true
"""
    )
    assert main(["study", str(path), "--dry-run"]) == 2
    header, error = capsys.readouterr().err.strip().splitlines()
    assert header.endswith("1 error in the study file")
    assert "pareto.known_front: minecart-v0 has no known optimal front" in error
    assert "envs with one: deep-sea-treasure-v0" in error
    assert not (tmp_path / "out").exists()
