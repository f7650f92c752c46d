"""Mid-run checkpoints in studies (--checkpoint-every): an uninterrupted run is the run a study
without them trains, file for file; a run killed midway resumes from its checkpoint, not step 0."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import torch
from study_files import cartpole_study

from morl.agents.checkpoint import read_checkpoint
from morl.cli import main
from morl.study.layout import DONE_MARKER


def _study(tmp_path: Path, name: str, steps: int) -> tuple[Path, Path]:
    path = tmp_path / f"{name}.yaml"
    path.write_text(cartpole_study(name, steps, output=tmp_path / "results"))
    return path, tmp_path / "results" / name


def _only_run(root: Path) -> Path:
    (run,) = [d for d in (root / "runs").iterdir() if (d / DONE_MARKER).is_file()]
    return run


def _assert_same_state(ours: object, theirs: object, where: str = "checkpoint") -> None:
    if isinstance(ours, dict):
        assert isinstance(theirs, dict) and ours.keys() == theirs.keys(), where
        for key in ours:
            _assert_same_state(ours[key], theirs[key], f"{where}/{key}")
    elif isinstance(ours, (list, tuple)):
        assert type(ours) is type(theirs) and len(ours) == len(theirs), where
        for index, (a, b) in enumerate(zip(ours, theirs, strict=True)):
            _assert_same_state(a, b, f"{where}[{index}]")
    elif isinstance(ours, torch.Tensor):
        assert ours.dtype == theirs.dtype and torch.equal(ours, theirs), where
    elif isinstance(ours, np.ndarray):
        assert ours.dtype == theirs.dtype and np.array_equal(ours, theirs), where
    else:
        assert ours == theirs, where


def test_an_uninterrupted_checkpointed_run_is_the_run_a_plain_study_trains(tmp_path):
    plain, plain_root = _study(tmp_path, "plain", 2000)
    checkpointed, checkpointed_root = _study(tmp_path, "checkpointed", 2000)
    assert main(["study", str(plain), "--no-progress", "--no-analysis"]) == 0
    options = ["--no-progress", "--no-analysis", "--checkpoint-every", "500"]
    assert main(["study", str(checkpointed), *options]) == 0
    ours, theirs = _only_run(checkpointed_root), _only_run(plain_root)
    assert ours.name == theirs.name  # checkpointing is not part of a run's identity
    # Byte for byte; the final checkpoint holds the same state, without the replay, as a run
    # trained in memory has it (its zip is not laid out alike); not the records of when and
    # how fast (run.json, done.json, and metrics.csv, whose rows also close at checkpoints).
    for name in ("config.json", "episodes.csv", "evaluations.csv"):
        assert (ours / name).read_bytes() == (theirs / name).read_bytes(), name
    assert (ours / "final_evaluation.json").read_bytes() == (
        theirs / "final_evaluation.json"
    ).read_bytes()
    _assert_same_state(read_checkpoint(ours), read_checkpoint(theirs))
    assert read_checkpoint(ours / "checkpoint.pt")["agent"]["replay"] is None
    # The partial folder went once the run was recorded.
    assert not (checkpointed_root / "partial").exists()


def test_a_run_killed_midway_resumes_from_its_checkpoint_not_from_step_zero(tmp_path):
    study, root = _study(tmp_path, "killed", 12_000)
    command = [sys.executable, "-m", "morl.cli", "study", str(study), "--no-progress"]
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    first = subprocess.Popen(
        [*command, "--checkpoint-every", "1000"],
        cwd=tmp_path,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    partial = root / "partial"
    deadline = time.monotonic() + 120

    def saved_step() -> int:
        files = list(partial.glob("*/checkpoint.pt")) if partial.is_dir() else []
        try:
            return int(read_checkpoint(files[0])["agent"]["steps"]) if files else 0
        except Exception:  # written while being read: wait for the next one
            return 0

    while saved_step() < 2000 and first.poll() is None:
        assert time.monotonic() < deadline, "no checkpoint in time"
        time.sleep(0.05)
    first.send_signal(signal.SIGKILL)
    first.wait()
    assert first.returncode == -signal.SIGKILL, first.stderr.read().decode()
    (folder,) = partial.iterdir()
    resumed_at = int(read_checkpoint(folder / "checkpoint.pt")["agent"]["steps"])
    assert 2000 <= resumed_at < 12_000
    assert not (root / "runs" / folder.name / DONE_MARKER).exists()
    episodes_before = (folder / "episodes.csv").read_text().splitlines()

    # Resumed without the option: a partial folder is never thrown away.
    second = subprocess.run(command, cwd=tmp_path, env=env, capture_output=True, text=True)
    assert second.returncode == 0, second.stderr
    assert "1 run(s) resume from their mid-run checkpoints" in second.stdout
    run = _only_run(root)
    assert run.name == folder.name
    records = json.loads((run / "run.json").read_text())["records"]
    assert records["resumed_at_step"] == resumed_at
    # The logs go on from the checkpoint: the rows up to it are the killed run's own.
    episodes = (run / "episodes.csv").read_text().splitlines()
    header, *rows = episodes
    kept = [
        line for line in episodes_before[1:] if int(line.split(",")[0]) <= resumed_at
    ]  # the logs may run ahead of the checkpoint; a resume cuts them back to it
    assert header == episodes_before[0]
    assert rows[: len(kept)] == kept
    assert int(rows[-1].split(",")[0]) <= 12_000 < int(rows[-1].split(",")[0]) + 501
    evaluations = [
        int(line.split(",")[0]) for line in (run / "evaluations.csv").read_text().splitlines()[1:]
    ]
    assert sorted(set(evaluations)) == list(range(500, 12_001, 500))
    assert json.loads((run / "final_evaluation.json").read_text())["step"] == 12_000
    assert read_checkpoint(run / "checkpoint.pt")["agent"]["replay"] is None
    assert not partial.exists()


@pytest.mark.parametrize(
    ("options", "says"),
    [
        (["--checkpoint-every", "0"], "--checkpoint-every must be at least 1 step, got 0"),
        (
            ["--checkpoint-every", "100", "--backend", "ray", "--address", "10.0.0.1:6379"],
            "may not share (allowed: the local backend, or --backend ray without --address)",
        ),
    ],
)
def test_bad_checkpoint_options_are_one_line_errors_before_anything_runs(
    tmp_path, capsys, options, says
):
    study, root = _study(tmp_path, "bad", 1000)
    assert main(["study", str(study), "--no-progress", *options]) == 2
    error = capsys.readouterr().err.strip()
    assert says in error and len(error.splitlines()) == 1
    assert not root.exists()
