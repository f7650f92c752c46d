"""A study killed with SIGKILL midway resumes: every run done once, finished files untouched."""

from __future__ import annotations

import hashlib
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from study_files import cartpole_study

from morl.cli import main
from morl.study.layout import DONE_MARKER


def _command(study: Path, *options: str) -> list[str]:
    return [
        sys.executable,
        "-m",
        "morl.cli",
        "study",
        str(study),
        "--no-progress",
        "--workers",
        "2",
        *options,
    ]


def _done(runs: Path) -> set[str]:
    if not runs.is_dir():
        return set()
    return {d.name for d in runs.iterdir() if (d / DONE_MARKER).is_file()}


def _children(pid: int) -> set[int]:
    children = set()
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            children.add(int(stat.parent.name))
    return children


def _alive(pids: set[int]) -> set[int]:
    alive = set()
    for pid in pids:
        try:
            state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if state != "Z":
            alive.add(pid)
    return alive


def _files(run: Path) -> dict[str, bytes]:
    return {f.name: f.read_bytes() for f in sorted(run.iterdir()) if f.is_file()}


# Alone, and in populations of 2 trained one after the other: killed after the first
# population is written, the rerun trains only the members not done, in new populations.
SEEDS = (0, 1, 2, 3)
MODES = {"alone": ("--population", "off"), "populations": ("--population", "2", "--workers", "1")}


@pytest.mark.parametrize("options", MODES.values(), ids=MODES)
def test_killed_study_resumes_without_repeating_or_touching_finished_runs(tmp_path, options):
    output = tmp_path / "results"
    study = tmp_path / "resume.yaml"
    study.write_text(cartpole_study("resume", 1500, output=output, seeds=SEEDS))
    runs = output / "resume" / "runs"
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}

    first = subprocess.Popen(
        _command(study, *options),
        cwd=tmp_path,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    deadline = time.monotonic() + 120
    while not _done(runs) and first.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    workers = _children(first.pid)
    first.send_signal(signal.SIGKILL)
    first.wait()
    # The workers die with their driver instead of training on for nobody.
    deadline = time.monotonic() + 10
    while _alive(workers) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert workers and not _alive(workers), (workers, _alive(workers))
    assert first.returncode == -signal.SIGKILL, first.stderr.read().decode()
    done_before = _done(runs)
    # Midway: some runs finished, some did not.
    assert 1 <= len(done_before) < 4, done_before
    kept = {run_id: _files(runs / run_id) for run_id in done_before}

    second = subprocess.run(
        _command(study, *options),
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert second.returncode == 0, second.stderr
    assert (
        f"resume: 4 runs, {len(done_before)} already done, {4 - len(done_before)} to run"
        in second.stdout
    )
    if "2" in options:  # the unfinished members trained as a population again
        assert "1 population of 2 runs" in second.stdout, second.stdout
    finished_now = re.findall(r"^\[\d/4\] done +([0-9a-f]{12}) ", second.stdout, re.MULTILINE)
    # Each run is done exactly once over both invocations.
    assert len(finished_now) == len(set(finished_now)) == 4 - len(done_before)
    assert set(finished_now).isdisjoint(done_before)
    assert _done(runs) == done_before | set(finished_now)
    assert len(_done(runs)) == 4
    # Runs finished before the kill are byte for byte what they were (done.json included).
    for run_id, files in kept.items():
        assert _files(runs / run_id) == files
    for run in runs.iterdir():
        assert {
            "config.json",
            "episodes.csv",
            "evaluations.csv",
            "final_evaluation.json",
            "checkpoint.pt",
            DONE_MARKER,
        } <= {f.name for f in run.iterdir()}
        assert not [f.name for f in run.iterdir() if ".tmp" in f.name], list(run.iterdir())
        # The done marker vouches for every other file of the run, by its digest.
        marker = json.loads((run / DONE_MARKER).read_text())
        others = {f.name: f.read_bytes() for f in run.iterdir() if f.name != DONE_MARKER}
        assert marker["sha256"] == {
            name: hashlib.sha256(data).hexdigest() for name, data in others.items()
        }

    summary = pd.read_parquet(output / "resume" / "summary.parquet")
    assert sorted(summary["status"]) == ["done"] * 4 + ["reference"]
    assert set(summary.loc[summary["status"] == "done", "run_id"]) == _done(runs)
    assert summary["mean_reward"].notna().all()
    assert (output / "resume" / "report.md").is_file()

    # A third run finds nothing to do and changes no run.
    snapshot = {run_id: _files(runs / run_id) for run_id in _done(runs)}
    assert main(["study", str(study), "--no-progress", "--no-analysis"]) == 0
    assert {run_id: _files(runs / run_id) for run_id in _done(runs)} == snapshot

    # A changed config gets new ids: nothing old would be overwritten.
    changed = tmp_path / "changed.yaml"
    changed.write_text(cartpole_study("resume", 1600, output=output, seeds=SEEDS))
    result = subprocess.run(
        [*_command(changed), "--dry-run"],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr
    planned = re.findall(r"^\d +([0-9a-f]{12}) .* to run$", result.stdout, re.MULTILINE)
    assert len(planned) == 4 and set(planned).isdisjoint(snapshot)
    assert {run_id: _files(runs / run_id) for run_id in _done(runs)} == snapshot


def test_debris_of_a_killed_write_is_removed_and_nothing_else(tmp_path):
    from morl.io import atomic_write_text
    from morl.study.layout import ResultsLayout

    layout = ResultsLayout(tmp_path / "study")
    atomic_write_text(layout.run_dir("abc") / "config.json", "{}\n")
    atomic_write_text(layout.summary, "kept\n")
    debris = [
        layout.run_dir("abc") / ".checkpoint.pt.x1y2.tmp",
        layout.figures / ".pareto_front.png.tmp.png",
        layout.root / ".summary.parquet.q9.tmp",
    ]
    for path in debris:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(b"half")
    assert sorted(layout.remove_debris()) == sorted(debris)
    left = sorted(p.relative_to(layout.root).as_posix() for p in layout.root.rglob("*"))
    assert left == ["figures", "runs", "runs/abc", "runs/abc/config.json", "summary.parquet"]


CHANGING = """\
name: changing
output: {output}
envs:
  - id: CartPole-v1
agents:
  - preset: dqn
  - preset: double_dqn
scalarizers:
  - name: linear
    params: {{weights: [1]}}
seeds: [0]
steps: 300
evaluation: {{every: 0, episodes: 1}}
pareto:
  reference: [0]
"""


def test_a_changed_preset_default_reruns_its_runs_and_says_so(tmp_path, monkeypatch, capsys):
    import morl.agents.dqn.presets as presets

    output = tmp_path / "results"
    study = tmp_path / "changing.yaml"
    study.write_text(CHANGING.format(output=output))
    runs = output / "changing" / "runs"
    command = ["study", str(study), "--no-progress", "--workers", "2"]
    assert main([*command, "--no-analysis"]) == 0
    first = capsys.readouterr().out
    assert "no longer match" not in first
    before = {run_id: _files(runs / run_id) for run_id in _done(runs)}
    assert len(before) == 2
    by_preset = {json.loads(files["config.json"])["agent"]: rid for rid, files in before.items()}

    # The YAML is the same; the dqn preset's default learning rate is not.
    changed = {**presets.PRESETS, "dqn": {**presets.PRESETS["dqn"], "learning_rate": 5e-4}}
    monkeypatch.setattr(presets, "PRESETS", changed)
    assert main(command) == 0
    second = capsys.readouterr().out
    new_ids = _done(runs) - set(before)
    assert len(new_ids) == 1
    (new_id,) = new_ids
    old_id = by_preset["dqn"]
    assert "changing: 2 runs, 1 already done, 1 to run" in second
    assert (
        f"1 earlier run no longer matches this study (their resolved settings changed) and will "
        f"not be reused: ids {old_id} (now {new_id}: learning_rate 0.001 -> 0.0005)" in second
    )
    # The old run is kept as it was; the new one trained with the resolved settings it hashes.
    for run_id, files in before.items():
        assert _files(runs / run_id) == files
    rerun = runs / new_id
    assert json.loads((rerun / "config.json").read_text()) == json.loads(
        before[old_id]["config.json"]
    )
    hyperparameters = json.loads((rerun / "run.json").read_text())["agent_hyperparameters"]
    assert hyperparameters["learning_rate"] == 5e-4
    assert (
        json.loads((rerun / DONE_MARKER).read_text())["identity"]["hyperparameters"][
            "learning_rate"
        ]
        == 5e-4
    )
    # Only the study's current runs are analysed.
    summary = pd.read_parquet(output / "changing" / "summary.parquet")
    done = set(summary.loc[summary["status"] == "done", "run_id"])
    assert done == {new_id, by_preset["double_dqn"]}
