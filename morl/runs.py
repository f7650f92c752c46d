"""Run types and their files: ``TrainConfig`` in, ``RunResult`` out, and the run folder.

A run folder holds config.json, run.json (objectives, wall seconds, resolved hyperparameters,
provenance records, the checkpoint's sha256), episodes.csv, evaluations.csv, metrics.csv,
final_evaluation.json and checkpoint.pt. This module reads and writes them; ``morl.train``
produces them.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import math
import os
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from morl.io import (
    DIGEST_KEY,
    atomic_write_bytes,
    atomic_write_json,
    atomic_write_text,
    read_verified,
    recorded_digests,
    sha256_hex,
)


@dataclass(frozen=True)
class TrainConfig:
    """One training run: environment, agent preset, scalarizer, seed and schedule."""

    env_id: str
    agent: str = "dqn"
    # Scalarizer config ({"name", "params"}); None means linear weights of ones over the objectives.
    scalarizer: dict | None = None
    seed: int = 0
    steps: int = 100_000
    env_kwargs: dict = field(default_factory=dict)
    overrides: dict = field(default_factory=dict)  # agent hyperparameters by name
    eval_every: int = 10_000  # environment steps between greedy evaluations; 0 = only the final
    eval_episodes: int = 10
    # Parallel envs; None means the agent preset's own choice (1 for the DQN family, 16 for
    # the thesis's A2C, ...). A run's saved config holds the number it used.
    num_envs: int | None = None
    device: str = "cpu"
    # Stop after this many finished training episodes (over all envs), if that comes before
    # ``steps``, which stays the run's upper bound; None: the steps alone. The run ends with
    # the vector step that reaches it: with several envs, up to num_envs - 1 more episodes may
    # end in that same step. Schedules tied to the run's length (epsilon, beta, a learning
    # rate annealed to 0) still count to ``steps``.
    max_episodes: int | None = None

    def __post_init__(self) -> None:
        problems = []
        if not isinstance(self.env_id, str) or not self.env_id:
            problems.append(f"env_id={self.env_id!r} (expected a gymnasium id)")
        if self.steps < 1:
            problems.append(f"steps={self.steps} (expected >= 1)")
        if self.eval_every < 0:
            problems.append(f"eval_every={self.eval_every} (expected >= 0)")
        if self.eval_episodes < 1:
            problems.append(f"eval_episodes={self.eval_episodes} (expected >= 1)")
        if self.max_episodes is not None and self.max_episodes < 1:
            problems.append(f"max_episodes={self.max_episodes} (expected None or >= 1)")
        if self.num_envs is not None and self.num_envs < 1:
            problems.append(f"num_envs={self.num_envs} (expected >= 1)")
        if self.device not in ("cpu", "cuda") and not str(self.device).startswith("cuda:"):
            problems.append(f"device={self.device!r} (expected 'cpu', 'cuda' or 'cuda:N')")
        if problems:
            raise ValueError("invalid TrainConfig: " + "; ".join(problems))

    def to_dict(self) -> dict[str, Any]:
        """JSON-able dict of every field, but ``max_episodes`` where it is None (a field added
        later: a config without it reads as it did before it existed)."""
        data = dataclasses.asdict(self)
        if data["max_episodes"] is None:
            del data["max_episodes"]
        return data

    def resolved(self) -> TrainConfig:
        """This config with ``num_envs`` filled in from the agent preset where it is None."""
        if self.num_envs is not None:
            return self
        from morl.agents import recommended_num_envs

        return dataclasses.replace(self, num_envs=recommended_num_envs(self.agent))

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> TrainConfig:
        """Inverse of ``to_dict``; unknown keys are an error that lists the valid ones."""
        names = [f.name for f in dataclasses.fields(cls)]
        unknown = sorted(set(data) - set(names))
        if unknown:
            raise ValueError(f"unknown TrainConfig field(s) {unknown}; valid: {', '.join(names)}")
        return cls(**data)


# The files of a run folder, as ``morl train --out`` writes them: a folder holding any of them
# holds an earlier run, which is never replaced without being asked (--overwrite / --resume).
RUN_FILES = (
    "config.json",
    "run.json",
    "episodes.csv",
    "evaluations.csv",
    "metrics.csv",
    "final_evaluation.json",
    "checkpoint.pt",
)
TENSORBOARD_DIR = "tensorboard"
CHECKPOINT = "checkpoint.pt"
EXISTING = ("refuse", "overwrite", "resume")  # what train() does with an earlier run in out_dir
DEFAULT_METRICS_EVERY = 250  # agent updates per row of metrics.csv


@dataclass(repr=False)
class RunResult:
    """What a run returns: its logs, final evaluation and checkpoint (written by ``save``).

    ``metrics`` is the per-update metrics log (``metrics.csv``: the agent's own metrics, e.g.
    loss, mean Q, gradient norm and epsilon for the DQN family, and steps per second) and ``records`` the run's provenance (morl's version, the git
    commit, the versions of Python and the main libraries, the command line; see
    ``run_records``).
    """

    config: TrainConfig
    objectives: tuple[str, ...]
    episodes: list[dict]
    evaluations: list[dict]
    final_evaluation: dict
    checkpoint: bytes
    wall_seconds: float
    # Every agent hyperparameter as the run used it (preset defaults with the overrides applied).
    agent_hyperparameters: dict = field(default_factory=dict)
    metrics: list[dict] = field(default_factory=list)
    records: dict = field(default_factory=dict)

    def __repr__(self) -> str:
        # The checkpoint alone is hundreds of KB: a summary, on one line, is what a REPL needs.
        final = self.final_evaluation
        utility = final.get("utility_mean", float("nan"))
        score = final.get("gymnasium_score_mean")
        score_text = "" if score is None else f", gymnasium_score_mean={score:.4g}"
        return (
            f"RunResult(env_id={self.config.env_id!r}, agent={self.config.agent!r}, "
            f"seed={self.config.seed}, steps={final.get('step', self.config.steps)}, "
            f"episodes={len(self.episodes)}, evaluations={len(self.evaluations)}, "
            f"metrics={len(self.metrics)}, utility_mean={utility:.4g}{score_text}, "
            f"checkpoint=<{len(self.checkpoint)} bytes>, wall_seconds={self.wall_seconds:.1f})"
        )

    def save(self, directory: str | os.PathLike[str], replaces: Sequence[str] = ()) -> None:
        """Write config.json (``TrainConfig.to_dict``), episodes.csv, evaluations.csv,
        metrics.csv, final_evaluation.json, run.json (objectives, wall seconds, the resolved
        agent hyperparameters, the run's records and the checkpoint's sha256), then
        checkpoint.pt. ``replaces``: the digests the folder's checkpoint may have now (see
        ``write_checkpoint``)."""
        out = Path(directory)
        out.mkdir(parents=True, exist_ok=True)
        atomic_write_json(out / "config.json", self.config.to_dict())
        write_logs(out, self.objectives, self.episodes, self.evaluations, self.metrics)
        atomic_write_json(out / "final_evaluation.json", self.final_evaluation)
        write_checkpoint(
            out,
            self.checkpoint,
            replaces,
            self.objectives,
            self.wall_seconds,
            self.agent_hyperparameters,
            self.records,
        )

    @classmethod
    def load(cls, directory: str | os.PathLike[str]) -> RunResult:
        """Read back what ``save`` wrote (CSV numbers come back as int or float)."""
        folder = Path(directory)
        run = json.loads((folder / "run.json").read_text())
        metrics_file = folder / "metrics.csv"  # absent from runs saved before it existed
        return cls(
            config=TrainConfig.from_dict(json.loads((folder / "config.json").read_text())),
            objectives=tuple(run["objectives"]),
            episodes=read_csv(folder / "episodes.csv"),
            evaluations=read_csv(folder / "evaluations.csv"),
            final_evaluation=json.loads((folder / "final_evaluation.json").read_text()),
            checkpoint=read_verified(folder / "checkpoint.pt"),
            wall_seconds=float(run["wall_seconds"]),
            agent_hyperparameters=dict(run.get("agent_hyperparameters", {})),
            metrics=read_csv(metrics_file) if metrics_file.is_file() else [],
            records=dict(run.get("records", {})),
        )


def write_run_json(
    out: Path,
    objectives: tuple[str, ...],
    wall_seconds: float,
    agent_hyperparameters: dict,
    records: dict,
    checkpoint_sha256: Sequence[str] = (),
) -> None:
    """Write run.json; ``checkpoint_sha256``: the digests the folder's checkpoint.pt may have
    (``morl.io.DIGEST_RECORDS``), none before it has one."""
    run = {
        "objectives": list(objectives),
        "wall_seconds": wall_seconds,
        "agent_hyperparameters": agent_hyperparameters,
        "records": records,
    }
    if checkpoint_sha256:
        run[DIGEST_KEY] = {CHECKPOINT: list(checkpoint_sha256)}
    atomic_write_json(out / "run.json", run)


def write_checkpoint(
    out: Path,
    checkpoint: bytes,
    replaces: Sequence[str],
    objectives: tuple[str, ...],
    wall_seconds: float,
    agent_hyperparameters: dict,
    records: dict,
) -> str:
    """Write run.json naming the new checkpoint's sha256, then the checkpoint; returns the digest.

    run.json is written first and also names ``replaces``, the digests of the checkpoint the
    folder holds now: a kill between the two writes leaves that one, which still checks out,
    and a kill after them leaves the new one, which does too.
    """
    digest = sha256_hex(checkpoint)
    write_run_json(
        out,
        objectives,
        wall_seconds,
        agent_hyperparameters,
        records,
        [digest, *(d for d in replaces if d != digest)],
    )
    atomic_write_bytes(out / CHECKPOINT, checkpoint)
    return digest


def run_records(command: str | None = None) -> dict[str, Any]:
    """The provenance of a run started now: what run.json keeps under ``records``.

    ``morl_version``; ``git_commit`` and ``git_dirty`` (uncommitted changes to tracked files)
    when morl runs from a git checkout, else None; ``versions`` of Python, torch, numpy,
    gymnasium and pymunk; ``command``, the command line (default: this process's argv);
    ``started_at`` (UTC).
    """
    import platform
    import shlex
    from importlib import metadata

    import morl

    versions: dict[str, str | None] = {"python": platform.python_version()}
    for name in ("torch", "numpy", "gymnasium", "pymunk"):
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    commit, dirty = _git_state(Path(morl.__file__).resolve().parent.parent)
    return {
        "morl_version": morl.__version__,
        "git_commit": commit,
        "git_dirty": dirty,
        "versions": versions,
        "command": command if command is not None else shlex.join(sys.argv),
        "started_at": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }


def _git_state(root: Path) -> tuple[str | None, bool | None]:
    """(commit, dirty) of the checkout at ``root``; (None, None) for an installed copy."""
    import subprocess

    if not (root / ".git").exists() or not (root / "morl").is_dir():
        return None, None
    try:
        commit = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
        status = subprocess.run(
            ["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout
    except (OSError, subprocess.SubprocessError):
        return None, None  # no git program, or not a repository after all
    return commit or None, bool(status.strip())


def read_csv(path: Path) -> list[dict]:
    rows = []
    with path.open(newline="") as handle:
        for row in csv.DictReader(handle):
            rows.append({k: int(v) if k in _INT_COLUMNS else float(v) for k, v in row.items()})
    return rows


_INT_COLUMNS = ("step", "episode", "length", "update")
GYMNASIUM_SCORE = "gymnasium_score"  # evaluation column: the episode's Gymnasium score
DISCOUNTED = "discounted_return_"  # evaluation columns: each objective's discounted return
# The DQN family's metrics; other algorithms log their own (see ``metrics_columns``).
METRICS_COLUMNS = ["step", "update", "loss", "q_mean", "grad_norm", "epsilon", "steps_per_second"]


def metrics_columns(rows: list[dict]) -> list[str]:
    """The columns of metrics.csv: step and update first, then each metric in the order the
    agent reports it, then steps per second."""
    if not rows:
        return list(METRICS_COLUMNS)
    names = [k for k in rows[0] if k not in ("step", "update", "steps_per_second")]
    return ["step", "update", *names, "steps_per_second"]


def _columns(objectives: tuple[str, ...], evaluation: bool, rows: list[dict]) -> list[str]:
    # Evaluations recorded their episodes' lengths from 2026-12-25 on; a run resumed from an
    # older folder keeps its earlier rows, with the length left empty.
    has_length = not evaluation or any("length" in row for row in rows)
    head = (
        ["step", "episode", "length", "utility"] if has_length else ["step", "episode", "utility"]
    )
    columns = head + [f"return_{name}" for name in objectives]
    if rows and GYMNASIUM_SCORE in rows[0]:  # an env reports it on every episode or never
        columns.append(GYMNASIUM_SCORE)
    if evaluation and rows and f"{DISCOUNTED}{objectives[0]}" in rows[0]:
        columns += [f"{DISCOUNTED}{name}" for name in objectives]
    return columns


def write_logs(
    out: Path,
    objectives: tuple[str, ...],
    episodes: list[dict],
    evaluations: list[dict],
    metrics: list[dict],
) -> None:
    """Write episodes.csv, evaluations.csv and metrics.csv (each atomically) into ``out``."""
    atomic_write_text(
        out / "episodes.csv", _csv_text(episodes, _columns(objectives, False, episodes))
    )
    atomic_write_text(
        out / "evaluations.csv", _csv_text(evaluations, _columns(objectives, True, evaluations))
    )
    atomic_write_text(out / "metrics.csv", _csv_text(metrics, metrics_columns(metrics)))


def _csv_text(rows: list[dict], columns: list[str]) -> str:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=columns, extrasaction="ignore", lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return buffer.getvalue()


class RunExistsError(ValueError):
    """``out_dir`` holds an earlier run, and train() was not asked to overwrite or resume it."""

    def __init__(self, folder: Path, files: list[str]) -> None:
        self.folder = folder
        self.files = files
        super().__init__(
            f"{folder} already holds a run ({', '.join(files)}); allowed: existing='resume' "
            "to continue it, existing='overwrite' to replace it, or another out_dir"
        )


def existing_run_files(folder: Path) -> list[str]:
    """The names of an earlier run's files in ``folder`` (empty when it holds none)."""
    names = [name for name in RUN_FILES if (folder / name).is_file()]
    if (folder / TENSORBOARD_DIR).is_dir():
        names.append(TENSORBOARD_DIR + "/")
    return names


def remove_run_files(folder: Path) -> None:
    """Delete an earlier run's files (and only those) from ``folder``, for existing='overwrite'."""
    import shutil

    for name in RUN_FILES:
        (folder / name).unlink(missing_ok=True)
    if (folder / TENSORBOARD_DIR).is_dir():
        shutil.rmtree(folder / TENSORBOARD_DIR)


@dataclass
class PreviousRun:
    """An earlier run read back for existing='resume'; its logs end at the checkpoint's step."""

    checkpoint: dict
    config: TrainConfig
    episodes: list[dict]
    evaluations: list[dict]
    metrics: list[dict]
    wall_seconds: float
    records: dict
    # The digests run.json records for the checkpoint (one of them is its own), for the next
    # run.json to name as the checkpoint it replaces.
    checkpoint_sha256: list[str] = field(default_factory=list)


def read_previous(folder: Path, config: TrainConfig) -> PreviousRun:
    """Read ``folder``'s checkpoint and logs to continue them under ``config`` (new steps)."""
    from morl.agents.checkpoint import read_checkpoint

    path = folder / "checkpoint.pt"
    if not path.is_file():
        raise ValueError(
            f"cannot resume {folder}: it holds no checkpoint.pt (allowed: a folder that an "
            "earlier morl train --out wrote)"
        )
    raw = read_checkpoint(path)  # checked against its recorded sha256
    recorded = recorded_digests(path)
    saved_dict = raw.get("metadata", {}).get("train_config")
    if saved_dict is None:
        raise ValueError(f"cannot resume {path}: the checkpoint holds no training config")
    saved = TrainConfig.from_dict(saved_dict)
    differences = config_differences(saved, config)
    if differences:
        raise ValueError(
            f"cannot resume {folder}: the configuration differs from the saved one in "
            f"{'; '.join(differences)} (allowed: the saved run's options, in "
            f"{folder / 'config.json'}; only the steps may change)"
        )
    done = int(raw["agent"]["steps"])
    if config.steps <= done:
        raise ValueError(
            f"cannot resume {folder}: it is already at step {done}, and steps={config.steps} "
            f"(allowed: steps above {done})"
        )

    def log(name: str) -> list[dict]:
        # A log written before the checkpoint (see write_progress) may run ahead of it.
        file = folder / name
        rows = read_csv(file) if file.is_file() else []
        return [row for row in rows if row["step"] <= done]

    run_file = folder / "run.json"
    run = json.loads(run_file.read_text()) if run_file.is_file() else {}
    return PreviousRun(
        checkpoint=raw,
        config=dataclasses.replace(saved, steps=config.steps),
        episodes=log("episodes.csv"),
        evaluations=log("evaluations.csv"),
        metrics=log("metrics.csv"),
        wall_seconds=float(run.get("wall_seconds", 0.0)),
        records=dict(run.get("records", {})),
        checkpoint_sha256=recorded[1] if recorded is not None else [],
    )


def config_differences(saved: TrainConfig, given: TrainConfig) -> list[str]:
    """How ``given`` differs from ``saved``, steps aside: ``name (saved X, given Y)`` each.

    Agent overrides are compared as the hyperparameters they resolve to, so that
    ``learning_rate=5e-4`` and ``learning_rate=0.0005`` are the same setting.
    """
    from morl.agents import make_config

    differences = []
    for item in dataclasses.fields(TrainConfig):
        if item.name in ("steps", "overrides"):
            continue
        before, after = getattr(saved, item.name), getattr(given, item.name)
        if before != after:
            differences.append(f"{item.name} (saved {before!r}, given {after!r})")
    if saved.agent == given.agent:  # else the preset's own options differ, named by agent
        before = make_config(saved.agent, saved.overrides).to_dict()
        after = make_config(given.agent, given.overrides).to_dict()
        for name in before:
            if before[name] != after[name]:
                differences.append(f"{name} (saved {before[name]!r}, given {after[name]!r})")
    return differences


LARGEST_SCALED_REWARD = 1e15
"""The largest |w . r| a linear scalarizer may make of one step's reward. Learned values reach
about that over (1 - gamma), and float32 squared TD errors overflow near 3.4e38, so beyond this
training would fail later with a non-finite loss and a half-written run."""


def resolve_scalarizer(spec: dict | None, reward_dim: int, objectives: tuple[str, ...]):
    """The scalarizer of a run, checked against the environment's objectives."""
    from morl import scalarizers

    if spec is None:
        scalarizer = scalarizers.get("linear", weights=[1.0] * reward_dim)
    else:
        scalarizer = scalarizers.from_config(spec)
    scalarizer.check_compatible(reward_dim, objectives, where="environment")
    return scalarizer


def check_reward_scale(weights: np.ndarray, reward_space: Any) -> None:
    """Refuse linear weights that make a step's scalar reward too large for float32 learning.

    Each objective counts with its bound in ``reward_space`` (1 where it is unbounded). The
    command line checks a user's weights with it before a run starts; the library itself
    trains any weights, and a run whose loss stops being finite ends with NonFiniteLossError.
    """
    low = np.asarray(reward_space.low, dtype=np.float64)
    high = np.asarray(reward_space.high, dtype=np.float64)
    bound = np.maximum(np.abs(low), np.abs(high))
    bound = np.where(np.isfinite(bound), bound, 1.0)
    with np.errstate(over="ignore"):
        largest = float(np.sum(np.abs(weights) * bound))
    if not math.isfinite(largest) or largest > LARGEST_SCALED_REWARD:
        raise ValueError(
            f"linear weights {weights.tolist()} scale one step's reward up to {largest:.3g} "
            f"(sum of |weight| x the reward's bound); learned values and their squared errors "
            f"would overflow float32 (allowed: weights whose scaled reward stays below "
            f"{LARGEST_SCALED_REWARD:.0e}: divide them by a common factor)"
        )


def episode_utility(scalarizer: Any, returns: np.ndarray) -> float:
    """The scalarizer's utility of a vector return; NaN for an ordering without a utility."""
    if not getattr(scalarizer, "has_utility", True):
        return float("nan")
    return float(scalarizer.utility(returns))
