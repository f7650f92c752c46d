"""A failing run (a NaN loss) is recorded and the study goes on; --fresh starts over safely."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
from PIL import Image

from morl.cli import main

STUDY = """\
name: failing
output: {output}
envs:
  - id: CartPole-v1
agents:
  - preset: dqn
    overrides: {learning_rate: 1.0e+30}
  - preset: basic_dqn
scalarizers:
  - name: linear
    params: {weights: [1]}
seeds: [0]
steps: 400
evaluation: {every: 0, episodes: 2}
pareto:
  reference: [0]
"""


def test_failed_run_is_recorded_and_the_rest_goes_on(tmp_path, capsys):
    study = tmp_path / "failing.yaml"
    study.write_text(STUDY.replace("{output}", str(tmp_path / "results")))
    root = tmp_path / "results" / "failing"
    assert main(["study", str(study), "--no-progress"]) == 1
    out = capsys.readouterr().out
    assert "failing: 1/2 runs done, 1 failed" in out
    errors = list(root.glob("runs/*/error.json"))
    assert len(errors) == 1
    record = json.loads(errors[0].read_text())
    assert record["error"].startswith("NonFiniteLossError: non-finite TD loss")
    assert record["config"]["agent"] == "dqn"
    assert "Traceback" in record["traceback"]
    assert not (errors[0].parent / "done.json").exists()
    summary = pd.read_parquet(root / "summary.parquet")
    statuses = dict(zip(summary["agent"], summary["status"], strict=True))
    assert statuses == {"dqn": "failed", "basic_dqn": "done", "random": "reference"}
    failed = summary[summary["status"] == "failed"].iloc[0]
    assert failed["error"] == record["error"] and pd.isna(failed["mean_reward"])
    report = (root / "report.md").read_text()
    assert "## Failed runs" in report and record["run_id"] in report

    # The analysis commands work on the folder alone.
    assert main(["pareto", str(root)]) == 0
    out = capsys.readouterr().out
    assert "Pareto front (reward; maximised):" in out and "1 run(s) failed" in out
    assert main(["plot", str(root)]) == 0
    printed = capsys.readouterr().out.split()
    assert printed[-1] == str(root / "report.md")
    assert sorted(Path(p).name for p in printed[:-1]) == [
        "final_returns.png",
        "learning_curves.png",
        "objective_pairs.png",
    ]
    for name in printed[:-1]:
        with Image.open(name) as image:
            assert image.format == "PNG" and image.size[0] > 500

    # --fresh moves the old results aside, untouched, and runs everything again.
    old_files = {p.relative_to(root): p.read_bytes() for p in root.rglob("*") if p.is_file()}
    assert main(["study", str(study), "--no-progress", "--fresh", "--no-analysis"]) == 1
    out = capsys.readouterr().out
    moved = [p for p in (tmp_path / "results").iterdir() if p.name.startswith("failing.")]
    assert len(moved) == 1 and f"previous results moved to {moved[0]}" in out
    assert {
        p.relative_to(moved[0]): p.read_bytes() for p in moved[0].rglob("*") if p.is_file()
    } == old_files
    assert "failing: 2 runs, 0 already done, 2 to run" in out
    assert len(list(root.glob("runs/*/done.json"))) == 1
