"""A multi-policy run (Envelope) in a study: trained once for every weight, evaluated by the
analysis under equally spaced weights, each weight's policy a point beside single-policy runs."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from morl.pareto import non_dominated
from morl.policy_front import policy_label
from morl.study.analysis import analyse
from morl.study.report import plot_results
from morl.study.runner import run_study
from morl.study.validate import StudyValidationError, load_study_text
from morl.weight_layout import equally_spaced_weights

STUDY = """\
name: envelope_small
output: {output}
envs:
  - id: deep-sea-treasure-v0
agents:
  - preset: envelope
    overrides: {{learning_starts: 50, batch_size: 16, hidden_sizes: [32, 32]}}
    scalarizers: [default]
  - preset: dqn
    scalarizers: [sweep]
scalarizers:
  - name: linear
    label: default
    params: {{weights: [1, 1]}}
  - name: linear
    label: sweep
    sweep:
      list:
        - [1, 0]
        - [0, 1]
seeds: [0, 1]
steps: 400
evaluation: {{every: 0, episodes: 1}}
pareto:
  reference: [0, -25]
  policy_weights: 3
  policy_episodes: 2
"""


def test_envelope_front_joins_the_analysis_beside_single_policy_runs(tmp_path):
    study = tmp_path / "study.yaml"
    study.write_text(STUDY.format(output=tmp_path))
    assert run_study(study, workers=1, progress=False, analyse=False) == 0
    root = tmp_path / "envelope_small"
    analyse(root)
    summary = pd.read_parquet(root / "summary.parquet")
    runs = summary[summary["agent"] != "random"]
    # The envelope trains once per seed (its one entry); dqn once per swept weight and seed.
    assert sorted(runs["agent"].value_counts().items()) == [("dqn", 4), ("envelope", 2)]
    points = pd.read_csv(root / "points.csv", keep_default_na=False)
    envelope = points[points["agent"] == "envelope"]
    assert len(envelope) == 2 * 3  # 2 seeds x 3 weights
    assert set(envelope["policy"]) == {policy_label(w) for w in equally_spaced_weights(2, 3)}
    assert (points.loc[points["agent"] == "dqn", "policy"] == "").all()
    # Each run's front is cached in its folder with the settings it was taken with.
    for run_id in runs.loc[runs["agent"] == "envelope", "run_id"]:
        folder = root / "runs" / run_id
        front = pd.read_csv(folder / "front.csv")
        assert len(front) == 3 and (front["episodes"] == 2).all()
        assert json.loads((folder / "front.json").read_text()) == {
            "weights": 3,
            "episodes": 2,
            "seed": int(runs.loc[runs["run_id"] == run_id, "seed"].iloc[0]),
        }
        # A weight's utility is its own w . mean return.
        np.testing.assert_allclose(
            front["utility_mean"],
            front["weight_treasure"] * front["mean_treasure"]
            + front["weight_time_penalty"] * front["mean_time_penalty"],
        )
    # The front of means has a row per envelope weight, and per dqn scalarizer.
    means = pd.read_csv(root / "pareto_means.csv", keep_default_na=False)
    assert len(means[means["agent"] == "envelope"]) == 3
    assert (means.loc[means["agent"] == "envelope", "seeds"] == 2).all()
    assert len(means[means["agent"] == "dqn"]) == 2
    # Per-seed indicators are taken over each agent's own points too.
    by_seed = pd.read_csv(root / "indicators_seeds.csv")
    assert set(by_seed["scope"]) == {"overall", "dqn", "envelope"}
    # A second analysis (with the figures and report) reads the cached fronts instead of
    # evaluating again, and the report says how the points were taken.
    cached = {p: p.stat().st_mtime_ns for p in root.glob("runs/*/front.csv")}
    plot_results(root)
    report = (root / "report.md").read_text()
    assert "Multi-policy runs (`envelope`) were evaluated greedily under 3 equally spaced" in report
    assert "2 episodes each" in report and (root / "figures" / "pareto_front.png").is_file()
    assert {p: p.stat().st_mtime_ns for p in root.glob("runs/*/front.csv")} == cached
    # Each envelope run's fronts by undiscounted and by discounted returns, side by side.
    fronts = pd.read_csv(root / "policy_fronts.csv", keep_default_na=False)
    assert len(fronts) == 2 * 3 and set(fronts["agent"]) == {"envelope"}
    for _, run in fronts.groupby("run_id"):
        for column, on in (("mean", "on_front"), ("discounted_mean", "on_discounted_front")):
            values = run[[f"{column}_treasure", f"{column}_time_penalty"]].to_numpy()
            expected = np.zeros(len(run), dtype=bool)
            expected[non_dominated(values)] = True
            assert run[on].astype(bool).tolist() == expected.tolist()
    # The discounted returns are the undiscounted ones' discounting: never larger in size.
    assert (fronts["discounted_mean_time_penalty"] >= fronts["mean_time_penalty"]).all()
    assert "## Multi-policy fronts, undiscounted and discounted" in report


def test_agent_scalarizers_must_name_entries_of_the_study(tmp_path):
    text = STUDY.format(output=tmp_path).replace("scalarizers: [sweep]", "scalarizers: [swep]")
    with pytest.raises(StudyValidationError) as error:
        load_study_text(text)
    message = str(error.value)
    assert "agents[1].scalarizers" in message and "did you mean 'sweep'?" in message
    assert "allowed: default, sweep" in message


def test_an_agent_may_train_for_its_own_steps(tmp_path):
    from morl.study.expand import expand

    text = STUDY.format(output=tmp_path).replace(
        "    scalarizers: [default]\n", "    scalarizers: [default]\n    steps: 1200\n"
    )
    runs = expand(load_study_text(text))
    steps = {(run.agent, run.config["steps"]) for run in runs}
    assert steps == {("envelope", 1200), ("dqn", 400)}


def test_agent_scalarizers_refuse_a_name_that_two_entries_share(tmp_path):
    text = STUDY.format(output=tmp_path).replace("    label: default\n", "")
    text = text.replace("    label: sweep\n", "").replace("[default]", "[linear]")
    with pytest.raises(StudyValidationError, match="'linear' names 2 scalarizer entries"):
        load_study_text(text)


def test_entries_that_differ_only_in_steps_get_labels_of_their_own(tmp_path):
    from morl.study.expand import agent_labels

    text = STUDY.format(output=tmp_path).replace(
        "  - preset: dqn\n    scalarizers: [sweep]\n",
        "  - preset: dqn\n    scalarizers: [sweep]\n  - preset: dqn\n    steps: 800\n",
    )
    labels = agent_labels(load_study_text(text).study)
    assert labels[0] == "envelope" and len(set(labels)) == 3


def test_a_gpi_ls_run_in_a_study_is_a_front_of_its_weights(tmp_path):
    from morl.agents.checkpoint import load_agent
    from morl.agents.dqn.gpi_ls import GPILSLearner

    text = STUDY.format(output=tmp_path).replace("name: envelope_small", "name: gpi_small")
    text = text.replace(
        "  - preset: envelope\n    overrides: {learning_starts: 50, batch_size: 16, "
        "hidden_sizes: [32, 32]}",
        "  - preset: gpi_ls\n    overrides: {learning_starts: 50, batch_size: 16, "
        "hidden_sizes: [32, 32], steps_per_weight: 100}",
    )
    text = text.replace("seeds: [0, 1]", "seeds: [0]")
    study = tmp_path / "study.yaml"
    study.write_text(text)
    assert run_study(study, workers=1, progress=False, analyse=False) == 0
    root = tmp_path / "gpi_small"
    analyse(root)
    points = pd.read_csv(root / "points.csv", keep_default_na=False)
    gpi = points[points["agent"] == "gpi_ls"]
    assert set(gpi["policy"]) == {policy_label(w) for w in equally_spaced_weights(2, 3)}
    (run_id,) = gpi["run_id"].unique()
    agent, _ = load_agent(root / "runs" / run_id / "checkpoint.pt")
    # 400 steps in rounds of 100: four weights proposed, each trained on.
    assert isinstance(agent, GPILSLearner) and agent.rounds == 4
    assert (root / "runs" / run_id / "front.csv").is_file()
