"""Training runs: ``TrainConfig`` in, ``RunResult`` out, and the ``morl train`` command."""

from __future__ import annotations

import argparse
import csv
import dataclasses
import io
import json
import math
import os
import signal
import sys
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from morl.io import atomic_write_bytes, atomic_write_json, atomic_write_text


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
    num_envs: int = 1
    device: str = "cpu"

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
        if self.num_envs < 1:
            problems.append(f"num_envs={self.num_envs} (expected >= 1)")
        if self.device not in ("cpu", "cuda") and not str(self.device).startswith("cuda:"):
            problems.append(f"device={self.device!r} (expected 'cpu', 'cuda' or 'cuda:N')")
        if problems:
            raise ValueError("invalid TrainConfig: " + "; ".join(problems))

    def to_dict(self) -> dict[str, Any]:
        """JSON-able dict of every field."""
        return dataclasses.asdict(self)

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
EXISTING = ("refuse", "overwrite", "resume")  # what train() does with an earlier run in out_dir
DEFAULT_METRICS_EVERY = 250  # gradient updates per row of metrics.csv


@dataclass(repr=False)
class RunResult:
    """What a run returns: its logs, final evaluation and checkpoint (written by ``save``).

    ``metrics`` is the per-update metrics log (``metrics.csv``: loss, mean Q, gradient norm,
    epsilon, steps per second) and ``records`` the run's provenance (morl's version, the git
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

    def save(self, directory: str | os.PathLike[str]) -> None:
        """Write config.json (``TrainConfig.to_dict``), episodes.csv, evaluations.csv,
        metrics.csv, final_evaluation.json, checkpoint.pt and run.json (objectives, wall
        seconds, the resolved agent hyperparameters and the run's records)."""
        out = Path(directory)
        out.mkdir(parents=True, exist_ok=True)
        atomic_write_json(out / "config.json", self.config.to_dict())
        _write_logs(out, self.objectives, self.episodes, self.evaluations, self.metrics)
        atomic_write_json(out / "final_evaluation.json", self.final_evaluation)
        atomic_write_bytes(out / "checkpoint.pt", self.checkpoint)
        _write_run_json(
            out, self.objectives, self.wall_seconds, self.agent_hyperparameters, self.records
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
            episodes=_read_csv(folder / "episodes.csv"),
            evaluations=_read_csv(folder / "evaluations.csv"),
            final_evaluation=json.loads((folder / "final_evaluation.json").read_text()),
            checkpoint=(folder / "checkpoint.pt").read_bytes(),
            wall_seconds=float(run["wall_seconds"]),
            agent_hyperparameters=dict(run.get("agent_hyperparameters", {})),
            metrics=_read_csv(metrics_file) if metrics_file.is_file() else [],
            records=dict(run.get("records", {})),
        )


def _write_run_json(
    out: Path,
    objectives: tuple[str, ...],
    wall_seconds: float,
    agent_hyperparameters: dict,
    records: dict,
) -> None:
    atomic_write_json(
        out / "run.json",
        {
            "objectives": list(objectives),
            "wall_seconds": wall_seconds,
            "agent_hyperparameters": agent_hyperparameters,
            "records": records,
        },
    )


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


def _read_csv(path: Path) -> list[dict]:
    rows = []
    with path.open(newline="") as handle:
        for row in csv.DictReader(handle):
            rows.append({k: int(v) if k in _INT_COLUMNS else float(v) for k, v in row.items()})
    return rows


_INT_COLUMNS = ("step", "episode", "length", "update")
GYMNASIUM_SCORE = "gymnasium_score"  # evaluation column: the episode's Gymnasium score
METRICS_COLUMNS = ["step", "update", "loss", "q_mean", "grad_norm", "epsilon", "steps_per_second"]


def _columns(objectives: tuple[str, ...], evaluation: bool, rows: list[dict]) -> list[str]:
    head = (
        ["step", "episode", "utility"] if evaluation else ["step", "episode", "length", "utility"]
    )
    columns = head + [f"return_{name}" for name in objectives]
    if rows and GYMNASIUM_SCORE in rows[0]:  # an env reports it on every episode or never
        columns.append(GYMNASIUM_SCORE)
    return columns


def _write_logs(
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
    atomic_write_text(out / "metrics.csv", _csv_text(metrics, METRICS_COLUMNS))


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


def _remove_run_files(folder: Path) -> None:
    """Delete an earlier run's files (and only those) from ``folder``, for existing='overwrite'."""
    import shutil

    for name in RUN_FILES:
        (folder / name).unlink(missing_ok=True)
    if (folder / TENSORBOARD_DIR).is_dir():
        shutil.rmtree(folder / TENSORBOARD_DIR)


@dataclass
class _Previous:
    """An earlier run read back for existing='resume'; its logs end at the checkpoint's step."""

    checkpoint: dict
    config: TrainConfig
    episodes: list[dict]
    evaluations: list[dict]
    metrics: list[dict]
    wall_seconds: float
    records: dict


def _read_previous(folder: Path, config: TrainConfig) -> _Previous:
    """Read ``folder``'s checkpoint and logs to continue them under ``config`` (new steps)."""
    from morl.agents.checkpoint import read_checkpoint

    path = folder / "checkpoint.pt"
    if not path.is_file():
        raise ValueError(
            f"cannot resume {folder}: it holds no checkpoint.pt (allowed: a folder that an "
            "earlier morl train --out wrote)"
        )
    raw = read_checkpoint(path)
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
        rows = _read_csv(file) if file.is_file() else []
        return [row for row in rows if row["step"] <= done]

    run_file = folder / "run.json"
    run = json.loads(run_file.read_text()) if run_file.is_file() else {}
    return _Previous(
        checkpoint=raw,
        config=dataclasses.replace(saved, steps=config.steps),
        episodes=log("episodes.csv"),
        evaluations=log("evaluations.csv"),
        metrics=log("metrics.csv"),
        wall_seconds=float(run.get("wall_seconds", 0.0)),
        records=dict(run.get("records", {})),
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


def check_env_kwargs(env_id: str, env_kwargs: dict[str, Any], where: str = "env_kwargs") -> None:
    """Refuse keyword arguments that ``env_id``'s constructor does not take, listing those it
    does (read from its signature); an env that takes ``**kwargs`` is left to check its own."""
    import gymnasium

    from morl.study.errors import allowed_list, suggest
    from morl.study.registry import env_kwarg_names

    try:
        allowed = env_kwarg_names(env_id)
    except gymnasium.error.Error:
        return  # an unknown id: make_env reports it
    if allowed is None:
        return
    for key in env_kwargs:
        if key not in allowed:
            raise ValueError(
                f"{where} {key}={env_kwargs[key]!r}: {env_id} takes no keyword argument "
                f"{key!r}{suggest(key, allowed)} (allowed: {allowed_list(allowed)})"
            )


def resolve_scalarizer(spec: dict | None, reward_dim: int, objectives: tuple[str, ...]):
    """The scalarizer of a run, checked against the environment's objectives."""
    from morl import scalarizers

    if spec is None:
        scalarizer = scalarizers.get("linear", weights=[1.0] * reward_dim)
    else:
        scalarizer = scalarizers.from_config(spec)
    scalarizer.check_compatible(reward_dim, objectives, where="environment")
    return scalarizer


def _utility(scalarizer, returns: np.ndarray) -> float:
    if not getattr(scalarizer, "has_utility", True):
        return float("nan")
    return float(scalarizer.utility(returns))


class _Envs:
    """Training environments seen as a batch of ``n``; episodes end and restart within a step.

    After ``step``, ``next_obs`` holds each transition's next state (the true last observation
    where an episode ended); ``advance`` then moves ``obs`` to the observations to act on next.
    """

    def __init__(
        self, env_id: str, env_kwargs: dict, num_envs: int, seed: int, purpose: str | None = None
    ) -> None:
        from morl.envs.adapters import make_env, make_vector_env
        from morl.seeding import TRAINING, derive_seeds

        self.n = num_envs
        # One seed per env, unrelated to other runs' and to the evaluation episodes' seeds
        # (a resumed run passes its own purpose, so it does not replay the first episodes).
        env_seeds = derive_seeds(seed, purpose or TRAINING, num_envs)
        if num_envs == 1:
            self.env = make_env(env_id, **env_kwargs)
            self.vector = None
            probe = self.env
            first_obs, _ = self.env.reset(seed=env_seeds[0])
        else:
            self.vector = make_vector_env(env_id, num_envs, **env_kwargs)
            self.env = None
            probe = self.vector.envs[0]
            first_obs, _ = self.vector.reset(seed=env_seeds)
        self.action_space = probe.action_space
        self.observation_space = probe.observation_space
        self.reward_dim = probe.reward_dim
        self.objectives = tuple(probe.objectives)
        shape = self.observation_space.shape
        self.obs = np.zeros((num_envs, *shape), dtype=np.float32)
        self.obs[:] = first_obs
        self.next_obs = np.zeros_like(self.obs)
        self.rewards = np.zeros((num_envs, self.reward_dim), dtype=np.float32)
        self.terminated = np.zeros(num_envs, dtype=bool)
        self.truncated = np.zeros(num_envs, dtype=bool)

    def step(self, actions: np.ndarray) -> None:
        """Advance every env; fills next_obs, rewards, terminated, truncated (obs is not yet moved)."""
        if self.env is not None:
            obs, reward, terminated, truncated, _ = self.env.step(int(actions[0]))
            self.next_obs[0] = obs
            self.rewards[0] = reward
            self.terminated[0] = terminated
            self.truncated[0] = truncated
            self._after = obs
            return
        obs, rewards, terminated, truncated, info = self.vector.step(actions)
        self.next_obs[:] = obs
        final_mask = info.get("_final_obs")
        if final_mask is not None:
            for i in np.flatnonzero(final_mask):
                self.next_obs[i] = info["final_obs"][i]
        self.rewards[:] = rewards
        self.terminated[:] = terminated
        self.truncated[:] = truncated
        self._after = obs

    def advance(self) -> None:
        """Move to the observations to act on next (resetting the single env where it ended)."""
        if self.env is not None:
            if self.terminated[0] or self.truncated[0]:
                obs, _ = self.env.reset()
                self.obs[0] = obs
            else:
                self.obs[0] = self._after
            return
        self.obs[:] = self._after

    def close(self) -> None:
        if self.env is not None:
            self.env.close()
        if self.vector is not None:
            self.vector.close()


class TrainingInterrupted(KeyboardInterrupt):
    """Ctrl-C stopped a run between two steps, after its checkpoint and logs were written."""


class _InterruptAtStepBoundary:
    """Turns the first Ctrl-C into a flag that the loop checks between steps.

    The checkpoint written on Ctrl-C is then of a consistent learner (never half way through
    a step). A second Ctrl-C interrupts at once, writing nothing more. A Ctrl-C during the last
    step or the final evaluation lets the run finish, since it is complete by then. Where
    SIGINT is ignored (study workers), handled outside Python, or cannot be caught (not the
    main thread), nothing changes.
    """

    def __init__(self) -> None:
        self.requested = False
        self._previous: Any = None
        self._installed = False

    def _handle(self, signum: int, frame: Any) -> None:
        if self.requested:
            raise KeyboardInterrupt
        self.requested = True

    def __enter__(self) -> _InterruptAtStepBoundary:
        if threading.current_thread() is threading.main_thread():
            previous = signal.getsignal(signal.SIGINT)
            # None: a handler installed outside Python, which could not be put back afterwards.
            if previous is not signal.SIG_IGN and previous is not None:
                self._previous = previous
                signal.signal(signal.SIGINT, self._handle)
                self._installed = True
        return self

    def __exit__(self, *exc_info: Any) -> None:
        if self._installed:
            signal.signal(signal.SIGINT, self._previous)
            self._installed = False


def train(
    config: TrainConfig,
    *,
    progress: bool = True,
    out_dir: str | os.PathLike[str] | None = None,
    checkpoint_every: int | None = None,
    existing: str = "refuse",
    metrics_every: int = DEFAULT_METRICS_EVERY,
    tensorboard: bool = False,
    command: str | None = None,
    on_start: Callable[[TrainConfig, int], None] | None = None,
) -> RunResult:
    """Train one agent and evaluate it greedily; deterministic for a seed on the CPU.

    With ``out_dir``, config.json and run.json are written there once the run is set up, and
    the logs and a checkpoint (with the replay buffer, so that a resumed run learns from the
    same memory) every ``checkpoint_every`` steps (default: at each evaluation, or every tenth
    of the run) and on Ctrl-C; a NaN/inf loss raises ``NonFiniteLossError`` and leaves the last
    good checkpoint in place. A folder that holds an earlier run is refused
    (``RunExistsError``) unless ``existing`` is ``"overwrite"`` (its run files are deleted once
    this run is set up) or ``"resume"``: the learner is restored from its checkpoint, its logs
    are read back, and training goes on to ``config.steps`` from freshly reset envs;
    ``config`` must equal the saved one but for ``steps``. A resumed learner keeps the replay
    capacity and prioritized-replay beta schedule of the run's first start.

    ``metrics_every``: gradient updates per row of the metrics log (see
    ``OffPolicyLearner.take_metrics``); a shorter row closes the log at each checkpoint and at
    the end, so that no update's loss is lost, not even on a resume. ``tensorboard``: also
    write the metrics, episodes and evaluations as TensorBoard events into
    ``out_dir/tensorboard`` (needs the ``tensorboard`` extra). ``command``: the command line
    for run.json (default: this process's argv). ``on_start(config, step)`` is called once
    the run is set up, before its first step.
    """
    from gymnasium.spaces import Discrete
    from tqdm import tqdm

    from morl.agents import OffPolicyLearner, make_config
    from morl.agents.checkpoint import checkpoint_bytes, load_learner
    from morl.seeding import TRAINING

    start_time = time.perf_counter()
    if existing not in EXISTING:
        raise ValueError(f"existing={existing!r} (allowed: {', '.join(map(repr, EXISTING))})")
    if metrics_every < 1:
        raise ValueError(f"metrics_every={metrics_every} (allowed: an integer >= 1)")
    out_path = Path(out_dir) if out_dir is not None else None
    if tensorboard and out_path is None:
        raise ValueError("tensorboard=True needs an out_dir to write the events into")
    writer_class = _summary_writer_class() if tensorboard else None
    previous: _Previous | None = None
    if out_path is not None:
        found = existing_run_files(out_path)
        if existing == "resume":
            previous = _read_previous(out_path, config)
            config = previous.config
        elif found and existing == "refuse":
            raise RunExistsError(out_path, found)
    check_env_kwargs(config.env_id, config.env_kwargs)
    agent_config = make_config(config.agent, config.overrides)
    records = run_records(command)
    if previous is None:
        envs = _Envs(config.env_id, config.env_kwargs, config.num_envs, config.seed)
    else:
        resumed_at = int(previous.checkpoint["agent"]["steps"])
        # Fresh episodes of their own: the first start's seeds would replay its first episodes.
        purpose = f"{TRAINING}-resumed-at-{resumed_at}" if resumed_at else None
        envs = _Envs(config.env_id, config.env_kwargs, config.num_envs, config.seed, purpose)
        records["resumed_at_step"] = resumed_at
        earlier = previous.records.pop("earlier_sessions", [])
        records["earlier_sessions"] = [*earlier, previous.records] if previous.records else earlier
    try:
        if not isinstance(envs.action_space, Discrete):
            raise ValueError(
                f"{config.env_id} has action space {envs.action_space}; DQN agents need Discrete"
            )
        objectives = envs.objectives
        scalarizer = resolve_scalarizer(config.scalarizer, envs.reward_dim, objectives)
        if previous is None:
            learner = OffPolicyLearner(
                agent_config,
                envs.observation_space.shape,
                int(envs.action_space.n),
                envs.reward_dim,
                scalarizer,
                total_steps=config.steps,
                num_envs=config.num_envs,
                seed=config.seed,
                device=config.device,
            )
        else:
            # The saved partial n-step windows end as truncations: the envs start afresh.
            learner, _ = load_learner(previous.checkpoint, device=config.device)
    except BaseException:
        envs.close()
        raise
    metadata = {"train_config": config.to_dict(), "objectives": list(objectives)}
    if checkpoint_every is None:
        checkpoint_every = config.eval_every or max(1, config.steps // 10)

    episodes: list[dict] = [] if previous is None else previous.episodes
    evaluations: list[dict] = [] if previous is None else previous.evaluations
    metrics: list[dict] = [] if previous is None else previous.metrics
    earlier_seconds = 0.0 if previous is None else previous.wall_seconds
    returns = np.zeros((config.num_envs, envs.reward_dim), dtype=np.float64)
    lengths = np.zeros(config.num_envs, dtype=np.int64)
    recent_utility: deque[float] = deque(maxlen=20)
    last_eval: tuple[int, Any] | None = None
    writer = None

    if out_path is not None:
        if existing == "overwrite":
            _remove_run_files(out_path)
        # The folder tells what it is from the start, should the run be killed.
        atomic_write_json(out_path / "config.json", config.to_dict())
        _write_run_json(out_path, objectives, earlier_seconds, agent_config.to_dict(), records)
        if writer_class is not None:
            writer = writer_class(log_dir=str(out_path / TENSORBOARD_DIR))
    if on_start is not None:
        on_start(config, learner.steps)

    def run_evaluation():
        nonlocal last_eval
        from morl.evaluate import evaluate_episodes

        evaluation = evaluate_episodes(
            config.env_id, config.env_kwargs, learner.policy(), config.eval_episodes, config.seed
        )
        scores = evaluation.gymnasium_scores
        for k, row in enumerate(evaluation.returns):
            record = {"step": learner.steps, "episode": k, "utility": _utility(scalarizer, row)}
            record.update({f"return_{n}": float(v) for n, v in zip(objectives, row, strict=True)})
            if scores is not None:
                record[GYMNASIUM_SCORE] = float(scores[k])
            evaluations.append(record)
        last_eval = (learner.steps, evaluation)
        if writer is not None:
            _tensorboard_evaluation(writer, learner.steps, evaluations[-config.eval_episodes :])
        return evaluation

    logged_updates = learner.updates
    metrics_clock = (learner.steps, time.perf_counter())

    def log_metrics() -> None:
        nonlocal logged_updates, metrics_clock
        row = learner.take_metrics()
        now = time.perf_counter()
        steps, then = metrics_clock
        row["steps_per_second"] = (learner.steps - steps) / max(now - then, 1e-9)
        metrics_clock = (learner.steps, now)
        logged_updates = learner.updates
        metrics.append(row)
        if writer is not None:
            for name in METRICS_COLUMNS[2:]:
                writer.add_scalar(f"train/{name}", row[name], row["step"])

    def write_progress() -> None:
        """Logs first, then the checkpoint: a kill in between leaves logs that run ahead of
        the checkpoint, which a resume cuts back to it (the other order would lose rows)."""
        if out_path is None:
            return
        if learner.updates > logged_updates:  # the loss so far, which the checkpoint lacks
            log_metrics()
        _write_logs(out_path, objectives, episodes, evaluations, metrics)
        seconds = earlier_seconds + time.perf_counter() - start_time
        _write_run_json(out_path, objectives, seconds, agent_config.to_dict(), records)
        atomic_write_bytes(
            out_path / "checkpoint.pt", checkpoint_bytes(learner, metadata, include_replay=True)
        )
        if writer is not None:
            writer.flush()

    bar = tqdm(
        total=config.steps,
        initial=learner.steps,
        unit="step",
        disable=not progress,
        dynamic_ncols=True,
        mininterval=0.5,
    )
    shown = learner.steps
    bar_time = time.perf_counter()
    try:
        with _InterruptAtStepBoundary() as interrupt:
            while learner.steps < config.steps:
                if interrupt.requested:
                    # Between two steps: the learner, replay and logs agree with each other.
                    write_progress()
                    raise TrainingInterrupted
                before = learner.steps
                actions = learner.act(envs.obs)
                envs.step(actions)
                learner.observe(
                    envs.obs, actions, envs.rewards, envs.next_obs, envs.terminated, envs.truncated
                )
                returns += envs.rewards
                lengths += 1
                done = envs.terminated | envs.truncated
                if done.any():
                    for i in np.flatnonzero(done):
                        utility = _utility(scalarizer, returns[i])
                        record = {
                            "step": learner.steps,
                            "episode": len(episodes),
                            "length": int(lengths[i]),
                            "utility": utility,
                        }
                        record.update(
                            {
                                f"return_{n}": float(v)
                                for n, v in zip(objectives, returns[i], strict=True)
                            }
                        )
                        episodes.append(record)
                        if writer is not None:
                            _tensorboard_episode(writer, record)
                        recent_utility.append(utility)
                        returns[i] = 0.0
                        lengths[i] = 0
                envs.advance()
                after = learner.steps
                if learner.updates // metrics_every != logged_updates // metrics_every:
                    log_metrics()
                if config.eval_every and after // config.eval_every != before // config.eval_every:
                    run_evaluation()
                if out_path is not None and after // checkpoint_every != before // checkpoint_every:
                    write_progress()
                if progress and after - shown >= 1000:
                    now = time.perf_counter()
                    bar.update(after - shown)
                    bar.set_postfix(
                        episodes=len(episodes),
                        ret=f"{np.mean(recent_utility):.1f}" if recent_utility else "-",
                        eps=f"{learner.epsilon:.3f}",
                        sps=f"{(after - shown) / max(now - bar_time, 1e-9):.0f}",
                        refresh=False,
                    )
                    shown, bar_time = after, now
            bar.update(learner.steps - shown)
        if learner.updates > logged_updates:  # the updates since the last full row
            log_metrics()

        if last_eval is not None and last_eval[0] == learner.steps:
            final = last_eval[1]
        else:
            final = run_evaluation()
    finally:
        bar.close()
        envs.close()
        if writer is not None:
            writer.close()
    final_returns = final.returns
    utilities = np.array([_utility(scalarizer, row) for row in final_returns])
    final_evaluation = {
        "objectives": list(objectives),
        "step": learner.steps,
        "mean": final_returns.mean(axis=0).tolist(),
        "std": final_returns.std(axis=0).tolist(),
        "utility_mean": float(utilities.mean()),
        "utility_std": float(utilities.std()),
        "returns": final_returns.tolist(),
    }
    if final.gymnasium_scores is not None:
        scores = final.gymnasium_scores
        final_evaluation["gymnasium_score_mean"] = float(scores.mean())
        final_evaluation["gymnasium_score_std"] = float(scores.std())
        final_evaluation["gymnasium_scores"] = scores.tolist()
    result = RunResult(
        config=config,
        objectives=objectives,
        episodes=episodes,
        evaluations=evaluations,
        final_evaluation=final_evaluation,
        checkpoint=checkpoint_bytes(learner, metadata, include_replay=out_path is not None),
        wall_seconds=earlier_seconds + time.perf_counter() - start_time,
        agent_hyperparameters=agent_config.to_dict(),
        metrics=metrics,
        records=records,
    )
    if out_path is not None:
        result.save(out_path)
    return result


class MissingExtraError(ImportError):
    """An optional feature was asked for whose extra is not installed; says how to install it."""


def _summary_writer_class() -> Any:
    """torch's TensorBoard ``SummaryWriter``, or a MissingExtraError saying how to install it."""
    try:
        from torch.utils.tensorboard import SummaryWriter
    except ImportError:
        raise MissingExtraError(
            "TensorBoard output needs the tensorboard package, which is not installed; "
            f"install the extra: pip install '{_distribution()}[tensorboard]'"
        ) from None
    return SummaryWriter


def _distribution() -> str:
    from importlib import metadata

    names = metadata.packages_distributions().get("morl") or ["morl"]
    return names[0]


def _tensorboard_episode(writer: Any, record: dict) -> None:
    for key, value in record.items():
        if key not in ("step", "episode"):
            writer.add_scalar(f"episode/{key}", value, record["step"])


def _tensorboard_evaluation(writer: Any, step: int, rows: list[dict]) -> None:
    for key in rows[0]:
        if key not in ("step", "episode"):
            writer.add_scalar(
                f"evaluation/{key}_mean", float(np.mean([r[key] for r in rows])), step
            )


# ------------------------------------------------------------------------------------ the CLI
RUNS_FOLDER = "runs"  # where `morl train` without --out puts a new run folder

REPLAY_NOTE = (
    "Checkpoints in the run folder include the replay buffer, so that --resume continues "
    "learning from the same memory as an uninterrupted run would (at the cost of disk: about "
    "(2 x observation + reward + 16) bytes per stored transition); the episodes in progress "
    "are not saved, and a resumed run starts from freshly reset envs, with the replay capacity "
    "and prioritized-replay beta schedule of its first start."
)


def _parse_assignments(items: list[str] | None, flag: str) -> dict[str, str]:
    out: dict[str, str] = {}
    for item in items or []:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise ValueError(f"{flag} {item!r}: expected key=value")
        out[key.strip()] = value
    return out


def _parse_env_kwargs(items: list[str] | None) -> dict[str, Any]:
    parsed = {}
    for key, value in _parse_assignments(items, "--env-set").items():
        try:
            parsed[key] = json.loads(value)
        except json.JSONDecodeError:
            parsed[key] = value
    return parsed


def new_run_folder(config: TrainConfig, parent: str | os.PathLike[str] = RUNS_FOLDER) -> Path:
    """A folder name under ``parent`` that no run uses yet: ``ENV-AGENT-seedN-YYYYmmdd-HHMMSS``
    (``-2``, ``-3``... appended when two runs start in the same second). Nothing is created."""
    import re

    env = re.sub(r"[^A-Za-z0-9._-]+", "_", config.env_id)
    stem = f"{env}-{config.agent}-seed{config.seed}-{time.strftime('%Y%m%d-%H%M%S')}"
    folder, count = Path(parent) / stem, 1
    while folder.exists():
        count += 1
        folder = Path(parent) / f"{stem}-{count}"
    return folder


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``train`` subcommand."""
    from morl.cli import int_at_least

    parser = subparsers.add_parser(
        "train",
        help="train a DQN-family agent",
        description="Train one agent; writes its config, logs (episodes, evaluations, "
        "per-update metrics), run records and checkpoints to --out. A folder that holds an "
        "earlier run is refused unless --resume or --overwrite is given. " + REPLAY_NOTE,
    )
    parser.add_argument("--env", required=True, help="gymnasium id, e.g. morl/MOLunarLander-v0")
    parser.add_argument(
        "--agent",
        default="dqn",
        help="preset: basic_dqn, dqn, double_dqn, dueling_dqn, pdqn, n_step_dqn (see morl list "
        "agents)",
    )
    parser.add_argument(
        "--scalarizer",
        default=None,
        help="NAME or NAME:key=value;... e.g. gymnasium, linear:[1,0,1,1] (default: weights of "
        "ones; see morl list scalarizers)",
    )
    parser.add_argument(
        "--steps", type=int_at_least(1), default=100_000, help="environment steps to train for"
    )
    parser.add_argument("--seed", type=int_at_least(0), default=0, help="the run's seed")
    parser.add_argument(
        "--out",
        default=None,
        help=f"run folder (default: a new folder {RUNS_FOLDER}/ENV-AGENT-seedN-TIME)",
    )
    existing = parser.add_mutually_exclusive_group()
    existing.add_argument(
        "--resume",
        action="store_true",
        help="continue the run in --out from its checkpoint up to --steps, appending to its "
        "logs; every other option must be as the run was started",
    )
    existing.add_argument(
        "--overwrite", action="store_true", help="replace the run in --out (its files go)"
    )
    parser.add_argument(
        "--set", action="append", metavar="KEY=VALUE", help="agent hyperparameter override"
    )
    parser.add_argument(
        "--env-set", action="append", metavar="KEY=VALUE", help="keyword argument of the env"
    )
    parser.add_argument(
        "--eval-every",
        type=int_at_least(0),
        default=10_000,
        help="steps between greedy evaluations; 0: only the final one",
    )
    parser.add_argument(
        "--eval-episodes", type=int_at_least(1), default=10, help="episodes per evaluation"
    )
    parser.add_argument(
        "--num-envs", type=int_at_least(1), default=1, help="environments stepped together"
    )
    parser.add_argument("--device", default="cpu", help="torch device: cpu, cuda or cuda:N")
    parser.add_argument(
        "--checkpoint-every",
        type=int_at_least(1),
        default=None,
        help="steps between checkpoints (default: at each evaluation, or every tenth of the run)",
    )
    parser.add_argument(
        "--metrics-every",
        type=int_at_least(1),
        default=DEFAULT_METRICS_EVERY,
        help="gradient updates per row of metrics.csv",
    )
    parser.add_argument(
        "--tensorboard",
        action="store_true",
        help="also write TensorBoard events to OUT/tensorboard (needs the tensorboard extra)",
    )
    parser.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    parser.set_defaults(func=_train_command)


def _train_command(args: argparse.Namespace) -> int:
    from morl import scalarizers
    from morl.agents import NonFiniteLossError, UnknownHyperparameterError, UnknownPresetError

    out: Path | None = None

    def announce(config: TrainConfig, step: int) -> None:
        doing = f"resuming at step {step} of {config.steps}" if step else "training"
        print(f"morl train: {doing}; run folder {out}", file=sys.stderr, flush=True)

    try:
        if args.resume and args.out is None:
            raise ValueError("--resume needs --out DIR, the folder of the run to continue")
        if args.overwrite and args.out is None:
            raise ValueError("--overwrite needs --out DIR, the folder of the run to replace")
        spec = None if args.scalarizer is None else scalarizers.parse(args.scalarizer).to_config()
        env_kwargs = _parse_env_kwargs(args.env_set)
        check_env_kwargs(args.env, env_kwargs, where="--env-set")
        config = TrainConfig(
            env_id=args.env,
            agent=args.agent,
            scalarizer=spec,
            seed=args.seed,
            steps=args.steps,
            env_kwargs=env_kwargs,
            overrides=_parse_assignments(args.set, "--set"),
            eval_every=args.eval_every,
            eval_episodes=args.eval_episodes,
            num_envs=args.num_envs,
            device=args.device,
        )
        out = Path(args.out) if args.out is not None else new_run_folder(config)
        result = train(
            config,
            progress=not args.no_progress,
            out_dir=out,
            checkpoint_every=args.checkpoint_every,
            existing="resume" if args.resume else "overwrite" if args.overwrite else "refuse",
            metrics_every=args.metrics_every,
            tensorboard=args.tensorboard,
            command=getattr(args, "command_line", None),
            on_start=announce,
        )
    except NonFiniteLossError as error:
        kept = out / "checkpoint.pt" if out is not None else None
        note = f"; last good checkpoint: {kept}" if kept is not None and kept.exists() else ""
        print(f"morl train: {error}{note}", file=sys.stderr)
        return 1
    except TrainingInterrupted:
        print(
            f"morl train: interrupted (checkpoint and logs saved in {out}; continue with "
            f"--out {out} --resume)",
            file=sys.stderr,
        )
        return 130
    except KeyboardInterrupt:
        kept = out / "checkpoint.pt" if out is not None else None
        note = f"; last periodic checkpoint: {kept}" if kept is not None and kept.exists() else ""
        print(f"morl train: interrupted at once, nothing more saved{note}", file=sys.stderr)
        return 130
    except RunExistsError as error:
        print(
            f"morl train: --out {error.folder} already holds a run ({', '.join(error.files)}); "
            "allowed: --resume to continue it up to --steps, --overwrite to replace it, or "
            "another --out",
            file=sys.stderr,
        )
        return 2
    except (ValueError, MissingExtraError, UnknownHyperparameterError, UnknownPresetError) as error:
        print(f"morl train: {error}", file=sys.stderr)
        return 2
    final = result.final_evaluation
    summary = ", ".join(
        f"{name} {mean:.2f} ± {std:.2f}"
        for name, mean, std in zip(final["objectives"], final["mean"], final["std"], strict=True)
    )
    utility = final["utility_mean"]
    utility_text = (
        "" if math.isnan(utility) else f"; utility {utility:.2f} ± {final['utility_std']:.2f}"
    )
    score_text = ""
    if "gymnasium_score_mean" in final:
        score_text = (
            f"; Gymnasium score {final['gymnasium_score_mean']:.2f} ± "
            f"{final['gymnasium_score_std']:.2f}"
        )
    episodes = result.config.eval_episodes
    print(f"final evaluation ({episodes} episodes): {summary}{utility_text}{score_text}")
    print(f"wrote {out}")
    return 0
