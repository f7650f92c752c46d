"""What a study's greedy evaluations cost: each evaluation episode's length is recorded, and
report.md sets their env steps against the runs' training steps."""

from __future__ import annotations

import hashlib
import json

import numpy as np
import pandas as pd
from study_files import cartpole_study

from morl.cli import main
from morl.evaluate import evaluate_episodes, evaluate_episodes_together


def test_evaluation_lengths_are_the_episodes_env_steps():
    # CartPole pays 1 a step, so an episode's return is its length.
    alone = evaluate_episodes("CartPole-v1", None, None, 4, seed=3)
    assert alone.lengths is not None and alone.lengths.dtype == np.int64
    assert np.array_equal(alone.lengths, alone.returns[:, 0].astype(np.int64))
    together = evaluate_episodes_together(
        "CartPole-v1", None, lambda obs: np.zeros(len(obs), dtype=np.int64), 3, [0, 1]
    )
    for result in together:
        assert np.array_equal(result.lengths, result.returns[:, 0].astype(np.int64))


def test_the_report_says_what_the_evaluations_cost_and_which_runs_it_could_not_count(
    tmp_path, capsys
):
    study = tmp_path / "cost.yaml"
    text = cartpole_study(
        "cost", 1000, output=tmp_path / "results", seeds=(0, 1), evaluation_every=500
    )
    study.write_text(text)
    assert main(["study", str(study), "--no-progress"]) == 0
    root = tmp_path / "results" / "cost"
    logs = [pd.read_csv(path) for path in sorted(root.glob("runs/*/evaluations.csv"))]
    assert len(logs) == 2 and all(log["length"].ge(1).all() for log in logs)
    episodes = sum(len(log) for log in logs)  # 2 episodes at steps 500 and 1000, each run
    steps = sum(int(log["length"].sum()) for log in logs)
    assert episodes == 8
    report = (root / "report.md").read_text()
    assert "## What the evaluations cost" in report
    assert (
        f"The greedy evaluations (2 episodes every 500 steps and at the end) played "
        f"{episodes:,} episodes, {steps:,} env steps in all, against the runs' 2,000 training "
        f"steps: {steps / 2000:.2f} env steps of evaluation per training step."
    ) in report

    # A run folder written before lengths were recorded (its done.json recording that file's
    # digest, as the earlier version wrote it) is left out, and the report says so.
    first = sorted(root.glob("runs/*/evaluations.csv"))[0]
    logs[0].drop(columns="length").to_csv(first, index=False)
    done = first.parent / "done.json"
    record = json.loads(done.read_text())
    record["sha256"]["evaluations.csv"] = hashlib.sha256(first.read_bytes()).hexdigest()
    done.write_text(json.dumps(record))
    capsys.readouterr()
    assert main(["plot", str(root)]) == 0
    report = (root / "report.md").read_text()
    kept = int(logs[1]["length"].sum())
    assert f"played 4 episodes, {kept:,} env steps in all, against the runs' 1,000" in report
    assert "1 run(s) recorded no episode lengths" in report
