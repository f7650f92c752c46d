"""What a run folder records besides its results: provenance in run.json, the per-update
metrics in metrics.csv, and (with the extra installed) TensorBoard events."""

from __future__ import annotations

import csv
import json
import math
import platform
import subprocess
import sys
from importlib import metadata
from pathlib import Path

import numpy as np
import pytest
from repo_paths import REPO

import morl
from morl.agents import DQNLearner, make_config
from morl.agents.protocol import RunSettings
from morl.cli import main
from morl.runs import METRICS_COLUMNS, resolve_scalarizer
from morl.train import RunResult, TrainConfig, train

ARGV = ["train", "--env", "CartPole-v1", "--steps", "800", "--seed", "2", "--eval-every", "400"]
ARGV += ["--eval-episodes", "1", "--set", "learning_starts=64", "--metrics-every", "50"]


@pytest.fixture(scope="module")
def run_folder(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("records") / "run"
    assert main([*ARGV, "--out", str(out), "--no-progress"]) == 0
    return out


def test_run_json_records_versions_commit_and_command(run_folder):
    records = json.loads((run_folder / "run.json").read_text())["records"]
    assert records["morl_version"] == morl.__version__
    assert records["versions"]["python"] == platform.python_version()
    for name in ("torch", "numpy", "gymnasium", "pymunk"):
        assert records["versions"][name] == metadata.version(name)
    assert records["command"] == "morl " + " ".join([*ARGV, "--out", str(run_folder)]) + (
        " --no-progress"
    )
    if (REPO / ".git").exists():  # run from a checkout, as the tests are
        head = subprocess.run(
            ["git", "-C", str(REPO), "rev-parse", "HEAD"], capture_output=True, text=True
        ).stdout.strip()
        assert records["git_commit"] == head and isinstance(records["git_dirty"], bool)
    assert RunResult.load(run_folder).records == records


def test_metrics_csv_logs_every_n_updates(run_folder):
    with (run_folder / "metrics.csv").open(newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert list(rows[0]) == METRICS_COLUMNS
    updates = [int(row["update"]) for row in rows]
    # 800 steps, learning from step 64, one update per 4 steps: 185 updates. A row every 50,
    # and shorter ones at the checkpoints (steps 400 and 800) so that no loss goes unlogged.
    assert updates == [50, 85, 100, 150, 185]
    assert [int(row["step"]) for row in rows][1::3] == [400, 800]
    for row in rows:
        assert math.isfinite(float(row["loss"])) and float(row["loss"]) >= 0
        assert math.isfinite(float(row["q_mean"])) and float(row["grad_norm"]) > 0
        assert 0 < float(row["epsilon"]) <= 1 and float(row["steps_per_second"]) > 0
    epsilons = [float(row["epsilon"]) for row in rows]
    assert epsilons == sorted(epsilons, reverse=True)


@pytest.mark.parametrize("backend", ["numpy", "torch"])
def test_learner_metrics_are_the_updates_own_figures(backend):
    scalarizer = resolve_scalarizer(None, 1, ("reward",))
    config = make_config("dqn", {"learning_starts": 0, "backend": backend, "max_grad_norm": 1e-3})
    learner = DQNLearner(config, 2, RunSettings((4,), 1, scalarizer, total_steps=1000))
    rng = np.random.default_rng(0)
    for _ in range(100):
        obs = rng.normal(size=(1, 4)).astype(np.float32)
        learner.nstep.push(0, obs[0], 1, np.ones(1, np.float32), obs[0], False, False)
    losses = [learner.train_step() for _ in range(5)]
    metrics = learner.take_metrics()
    assert metrics["loss"] == pytest.approx(np.mean(losses), rel=1e-12)
    assert metrics["update"] == 5 and metrics["epsilon"] == learner.epsilon
    # The norm before clipping: far above the 1e-3 the gradient was clipped to.
    assert metrics["grad_norm"] > 1e-2 and math.isfinite(metrics["q_mean"])
    assert math.isnan(learner.take_metrics()["loss"])  # nothing since the last reading


def test_metrics_change_nothing_the_run_computes():
    def run(every):
        config = TrainConfig(
            env_id="CartPole-v1",
            agent="pdqn",
            steps=1500,
            seed=5,
            overrides={"learning_starts": 64},
            eval_every=0,
            eval_episodes=1,
        )
        return train(config, progress=False, metrics_every=every)

    often, rarely = run(1), run(10**9)
    assert len(often.metrics) > 300 and len(rarely.metrics) == 1
    assert often.episodes == rarely.episodes and often.final_evaluation == rarely.final_evaluation
    assert often.checkpoint == rarely.checkpoint


def test_tensorboard_events_hold_the_metrics(tmp_path):
    pytest.importorskip("tensorboard")
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    out = tmp_path / "tb"
    assert main([*ARGV, "--out", str(out), "--no-progress", "--tensorboard"]) == 0
    events = EventAccumulator(str(out / "tensorboard"))
    events.Reload()
    losses = [(e.step, e.value) for e in events.Scalars("train/loss")]
    logged = [(row["step"], row["loss"]) for row in RunResult.load(out).metrics]
    assert [s for s, _ in losses] == [s for s, _ in logged]
    assert [v for _, v in losses] == pytest.approx([v for _, v in logged], rel=1e-6)
    assert {"episode/utility", "evaluation/utility_mean"} <= set(events.Tags()["scalars"])


def test_tensorboard_missing_is_one_line_saying_to_install_the_extra(tmp_path):
    # Where tensorboard is installed, the child hides it, as an interpreter without it would be.
    hide = "import sys; sys.modules['tensorboard'] = None; " if _installed("tensorboard") else ""
    argv = [*ARGV, "--out", "tb", "--no-progress", "--tensorboard"]
    code = f"{hide}from morl.cli import main; sys.exit(main({argv!r}))"
    done = subprocess.run(
        [sys.executable, "-c", "import sys; " + code],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 2
    assert "Traceback" not in done.stderr and len(done.stderr.splitlines()) == 1
    assert (
        "needs the tensorboard package" in done.stderr
        and "pip install 'morl-lab[tensorboard]'" in done.stderr
    )
    assert not (tmp_path / "tb").exists()


def _installed(name: str) -> bool:
    try:
        metadata.version(name)
    except metadata.PackageNotFoundError:
        return False
    return True
