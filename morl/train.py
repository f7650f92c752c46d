"""The training loop: a collector that steps the envs with any agent, and callbacks around it.

The collector knows the ``Agent`` protocol and nothing of any algorithm: it asks for actions,
steps the ``EnvBatch``, hands the agent the ``VectorStep`` and turns ended episodes into log
records. Everything else a run does is a callback with one job: the episode log, greedy
evaluations, the metrics log, checkpoints (with the logs), TensorBoard events and the progress
bar. Each sees the ``Run`` being trained.
"""

from __future__ import annotations

import math
import os
import signal
import sys
import threading
import time
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from morl import limits
from morl.extras import MissingExtraError, require
from morl.io import atomic_write_json
from morl.runs import (
    DEFAULT_METRICS_EVERY,
    DISCOUNTED,
    EXISTING,
    GYMNASIUM_SCORE,
    TENSORBOARD_DIR,
    PreviousRun,
    RunExistsError,
    RunResult,
    TrainConfig,
    episode_utility,
    existing_run_files,
    read_previous,
    remove_run_files,
    resolve_scalarizer,
    run_records,
    write_checkpoint,
    write_logs,
    write_run_json,
)

__all__ = [
    "Callback",
    "MissingExtraError",
    "Run",
    "RunResult",
    "TrainConfig",
    "TrainingInterrupted",
    "train",
]


class TrainingInterrupted(KeyboardInterrupt):
    """Ctrl-C stopped a run between two steps, after its checkpoint and logs were written."""


@dataclass
class Run:
    """A run in progress, as the callbacks see it."""

    config: TrainConfig
    agent: Any  # an Agent (morl.agents.protocol)
    envs: Any  # an EnvBatch
    scalarizer: Any
    objectives: tuple[str, ...]
    out_path: Path | None
    metadata: dict
    hyperparameters: dict
    records: dict
    start_time: float
    earlier_seconds: float = 0.0
    episodes: list[dict] = field(default_factory=list)
    evaluations: list[dict] = field(default_factory=list)
    metrics: list[dict] = field(default_factory=list)
    # (step, EvaluationResult) of the last greedy evaluation, reused as the final one when current.
    last_evaluation: tuple[int, Any] | None = None
    # The sha256 digests the checkpoint in out_path may have (run.json names them).
    checkpoint_sha256: list[str] = field(default_factory=list)
    callbacks: list[Callback] = field(default_factory=list)

    def wall_seconds(self) -> float:
        """Seconds of training so far, earlier sessions of a resumed run included."""
        return self.earlier_seconds + time.perf_counter() - self.start_time

    def notify(self, hook: str, *args: Any) -> None:
        """Call ``hook`` (e.g. ``"on_episode"``) of every callback with this run and ``args``."""
        for callback in self.callbacks:
            getattr(callback, hook)(self, *args)

    def returns_record(self, returns: np.ndarray, **head: Any) -> dict:
        """A log row: ``head`` (step, episode, ...), the utility, then a return per objective."""
        record = {**head, "utility": episode_utility(self.scalarizer, returns)}
        record.update(
            {f"return_{n}": float(v) for n, v in zip(self.objectives, returns, strict=True)}
        )
        return record


class Callback:
    """Hooks of the training loop; each subclass does one job and overrides what it needs.

    ``on_step(run, before)`` runs after each vector step, once the ended episodes are logged;
    ``before`` is the agent's step count before it, so that a schedule "every k steps" fires
    when ``before // k != run.agent.steps // k``.
    """

    def on_start(self, run: Run) -> None:
        """Once the run is set up, before its first step."""

    def on_episode(self, run: Run, record: dict) -> None:
        """For each ended training episode (its log record)."""

    def on_step(self, run: Run, before: int) -> None:
        """After each vector step."""

    def on_interrupt(self, run: Run) -> None:
        """On Ctrl-C, between two steps, before the loop stops."""

    def on_evaluation(self, run: Run, rows: list[dict]) -> None:
        """After each greedy evaluation (its log rows, one per episode)."""

    def on_metrics(self, run: Run, row: dict) -> None:
        """After each row of the metrics log."""

    def on_checkpoint(self, run: Run) -> None:
        """After the logs and a checkpoint were written to the run folder."""

    def on_end(self, run: Run) -> None:
        """After the last step (also after an error or interrupt, to release resources)."""


def _crossed(before: int, after: int, every: int) -> bool:
    return bool(every) and after // every != before // every


# ----------------------------------------------------------------------------- the callbacks
def evaluation_discount(run: Run) -> float | None:
    """The discount of a run's evaluations: its agent's gamma (None for an agent without)."""
    gamma = run.hyperparameters.get("gamma")
    return None if gamma is None else float(gamma)


class PeriodicEvaluation(Callback):
    """Greedy evaluation episodes every ``every`` steps (0: only the final one, which
    ``final`` runs unless the last scheduled one is at the final step).

    With ``deferred`` set to a list, a due evaluation is not played but the run is appended
    to it, for a caller that plays several runs' evaluations together and hands each its
    result through ``record`` (population training does).
    """

    def __init__(self, every: int) -> None:
        self.every = every
        self.deferred: list[Run] | None = None

    def evaluate(self, run: Run) -> Any:
        """Play the run's evaluation episodes now; log and return their ``EvaluationResult``."""
        from morl.evaluate import evaluate_episodes

        config = run.config
        evaluation = evaluate_episodes(
            config.env_id,
            config.env_kwargs,
            run.agent.policy(),
            config.eval_episodes,
            config.seed,
            discount=evaluation_discount(run),
        )
        self.record(run, evaluation)
        return evaluation

    def record(self, run: Run, evaluation: Any) -> None:
        """Log ``evaluation``, played at the agent's current step, as the run's evaluation."""
        step = run.agent.steps
        scores = evaluation.gymnasium_scores
        discounted = evaluation.discounted_returns
        lengths = evaluation.lengths
        rows = []
        for k, returns in enumerate(evaluation.returns):
            record = run.returns_record(returns, step=step, episode=k)
            if lengths is not None:
                record["length"] = int(lengths[k])
            if scores is not None:
                record[GYMNASIUM_SCORE] = float(scores[k])
            if discounted is not None:
                for name, value in zip(run.objectives, discounted[k], strict=True):
                    record[f"{DISCOUNTED}{name}"] = float(value)
            rows.append(record)
        run.evaluations.extend(rows)
        run.last_evaluation = (step, evaluation)
        run.notify("on_evaluation", rows)

    def on_step(self, run: Run, before: int) -> None:
        if _crossed(before, run.agent.steps, self.every):
            if self.deferred is not None:
                self.deferred.append(run)
            else:
                self.evaluate(run)

    def is_final_due(self, run: Run) -> bool:
        """Whether ``final`` has to play episodes (no evaluation at the last step yet)."""
        return run.last_evaluation is None or run.last_evaluation[0] != run.agent.steps

    def final(self, run: Run) -> Any:
        """The evaluation at the run's last step (reusing a scheduled one made there)."""
        if not self.is_final_due(run):
            return run.last_evaluation[1]
        return self.evaluate(run)


class WeightRounds(Callback):
    """For an agent that picks the weights it learns (GPI-LS: ``selects_weights``): begin
    each round when it is due, measuring the agent's policies with greedy episodes of the run's
    env, discounted by its gamma. A round's episodes are seeded by the run's seed and the
    round, apart from the training and evaluation episodes."""

    def on_start(self, run: Run) -> None:
        self.begin_due_round(run)

    def on_step(self, run: Run, before: int) -> None:
        self.begin_due_round(run)

    def begin_due_round(self, run: Run) -> None:
        """Begin the agent's next round if it is due now."""
        from morl.evaluate import evaluate_episodes_together
        from morl.seeding import WEIGHT_SELECTION, derive_seeds

        agent, config = run.agent, run.config
        if not agent.round_due():
            return
        (seed,) = derive_seeds(config.seed, f"{WEIGHT_SELECTION}-{agent.rounds}", 1)
        discount = evaluation_discount(run)

        def values(greedy: Callable[..., np.ndarray], weights: np.ndarray) -> np.ndarray:
            weights = np.asarray(weights, dtype=np.float32)

            def act(obs: np.ndarray) -> np.ndarray:
                return greedy(obs, weights)

            results = evaluate_episodes_together(
                config.env_id,
                config.env_kwargs,
                act,
                agent.config.gpi_eval_episodes,
                [seed] * len(weights),
                discount=discount,
            )
            return np.stack([result.discounted_returns.mean(axis=0) for result in results])

        agent.begin_round(values)


class MetricsLog(Callback):
    """A row of the agent's training metrics every ``every`` updates (``take_metrics``), with
    the steps per second since the previous row; a shorter row closes the log."""

    def __init__(self, every: int) -> None:
        self.every = every

    def on_start(self, run: Run) -> None:
        self.logged_updates = run.agent.updates
        self.clock = (run.agent.steps, time.perf_counter())

    def log(self, run: Run) -> None:
        """Add a row for the updates since the previous one, if there were any."""
        agent = run.agent
        if agent.updates <= self.logged_updates:
            return
        row = agent.take_metrics()
        now = time.perf_counter()
        steps, then = self.clock
        row["steps_per_second"] = (agent.steps - steps) / max(now - then, 1e-9)
        self.clock = (agent.steps, now)
        self.logged_updates = agent.updates
        run.metrics.append(row)
        run.notify("on_metrics", row)

    def on_step(self, run: Run, before: int) -> None:
        if run.agent.updates // self.every != self.logged_updates // self.every:
            self.log(run)

    def on_end(self, run: Run) -> None:
        self.log(run)


class Checkpoints(Callback):
    """The logs, run.json and a checkpoint in the run folder every ``every`` steps and on
    Ctrl-C. Logs first, then the checkpoint: a kill in between leaves logs that run ahead of
    the checkpoint, which a resume cuts back to it (the other order would lose rows)."""

    def __init__(self, every: int, metrics: MetricsLog) -> None:
        self.every = every
        self.metrics = metrics

    def write(self, run: Run) -> None:
        """Write the run's progress so far."""
        from morl.agents.checkpoint import checkpoint_bytes

        out = run.out_path
        self.metrics.log(run)  # the loss so far, which the checkpoint lacks
        write_logs(out, run.objectives, run.episodes, run.evaluations, run.metrics)
        # The replay buffer too, so that a resumed run learns from the same memory.
        checkpoint = checkpoint_bytes(run.agent, run.metadata, include_replay=True)
        digest = write_checkpoint(
            out,
            checkpoint,
            run.checkpoint_sha256,
            run.objectives,
            run.wall_seconds(),
            run.hyperparameters,
            run.records,
        )
        run.checkpoint_sha256 = [digest]
        run.notify("on_checkpoint")

    def on_step(self, run: Run, before: int) -> None:
        if _crossed(before, run.agent.steps, self.every):
            self.write(run)

    def on_interrupt(self, run: Run) -> None:
        self.write(run)


class TensorBoardLog(Callback):
    """Episodes, evaluations and metrics as TensorBoard events in ``OUT/tensorboard``."""

    def __init__(self, log_dir: Path) -> None:
        writer_class = _summary_writer_class()
        self.writer = writer_class(log_dir=str(log_dir))

    def on_episode(self, run: Run, record: dict) -> None:
        for key, value in record.items():
            if key not in ("step", "episode"):
                self.writer.add_scalar(f"episode/{key}", value, record["step"])

    def on_evaluation(self, run: Run, rows: list[dict]) -> None:
        # The mean of each column over the evaluation's episodes.
        for key in rows[0]:
            if key not in ("step", "episode"):
                mean = float(np.mean([r[key] for r in rows]))
                self.writer.add_scalar(f"evaluation/{key}_mean", mean, rows[0]["step"])

    def on_metrics(self, run: Run, row: dict) -> None:
        for name, value in row.items():
            if name not in ("step", "update"):
                self.writer.add_scalar(f"train/{name}", value, row["step"])

    def on_checkpoint(self, run: Run) -> None:
        # Events on disk as far as the checkpoint: a resumed run appends to them.
        self.writer.flush()

    def on_end(self, run: Run) -> None:
        self.writer.close()


class ProgressBar(Callback):
    """A tqdm bar: episodes, the recent mean utility, the agent's own numbers, steps/s."""

    def __init__(self, enabled: bool) -> None:
        self.enabled = enabled
        self.recent: deque[float] = deque(maxlen=20)

    def on_start(self, run: Run) -> None:
        from tqdm import tqdm

        self.bar = tqdm(
            total=run.config.steps,
            initial=run.agent.steps,
            unit="step",
            disable=not self.enabled,
            dynamic_ncols=True,
            mininterval=0.5,
        )
        self.shown = run.agent.steps
        self.clock = time.perf_counter()

    def on_episode(self, run: Run, record: dict) -> None:
        self.recent.append(record["utility"])

    def on_step(self, run: Run, before: int) -> None:
        after = run.agent.steps
        if not self.enabled or after - self.shown < 1000:
            return
        now = time.perf_counter()
        self.bar.update(after - self.shown)
        shown = {k: f"{v:.3g}" for k, v in run.agent.progress().items()}
        self.bar.set_postfix(
            episodes=len(run.episodes),
            ret=f"{np.mean(self.recent):.1f}" if self.recent else "-",
            **shown,
            sps=f"{(after - self.shown) / max(now - self.clock, 1e-9):.0f}",
            refresh=False,
        )
        self.shown, self.clock = after, now

    def on_evaluation(self, run: Run, rows: list[dict]) -> None:
        # A line per evaluation above the bar, so that learning can be followed as it goes.
        if not self.enabled or not rows:
            return
        self.bar.write(evaluation_line(run, rows), file=sys.stderr)

    def on_end(self, run: Run) -> None:
        self.bar.update(run.agent.steps - self.shown)
        self.bar.close()


def evaluation_line(run: Run, rows: list[dict]) -> str:
    """``step N: evaluation (K episodes): name mean, ...; utility mean`` for one evaluation."""
    means = ", ".join(
        f"{name} {np.mean([row[f'return_{name}'] for row in rows]):.2f}" for name in run.objectives
    )
    text = f"step {rows[0]['step']}: evaluation ({len(rows)} episodes): {means}"
    utilities = [row["utility"] for row in rows]
    if not np.isnan(utilities).all():
        text += f"; utility {np.mean(utilities):.2f}"
    if GYMNASIUM_SCORE in rows[0]:
        text += f"; Gymnasium score {np.mean([row[GYMNASIUM_SCORE] for row in rows]):.2f}"
    return text


class InterruptAtStepBoundary:
    """Turns the first Ctrl-C into a flag that the loop checks between steps.

    The checkpoint written on Ctrl-C is then of a consistent agent (never half way through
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

    def __enter__(self) -> InterruptAtStepBoundary:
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


# ---------------------------------------------------------------------------- the collector
class EpisodeTracker:
    """The collector's bookkeeping of one run after each vector step: episode returns and
    lengths, the log records of ended episodes, moving the envs on, and the step hooks.

    ``step`` is one ``VectorStep`` over the env batch's own arrays, filled in place by every
    env step; whoever chooses the actions stores them in ``step.actions``.
    """

    def __init__(self, run: Run) -> None:
        from morl.agents.protocol import VectorStep

        envs = run.envs
        self.run = run
        self.returns = np.zeros((envs.n, envs.reward_dim), dtype=np.float64)
        self.lengths = np.zeros(envs.n, dtype=np.int64)
        self.step = VectorStep(
            envs.obs, np.empty(0), envs.rewards, envs.next_obs, envs.terminated, envs.truncated
        )

    def after_step(self, before: int) -> None:
        """Log the episodes that ended, move the envs on and call the step hooks; ``before``
        is the agent's step count before this step."""
        run, envs = self.run, self.run.envs
        self.returns += envs.rewards
        self.lengths += 1
        done = envs.terminated | envs.truncated
        if done.any():
            self.end_episodes(done)
        envs.advance()
        run.notify("on_step", before)

    def end_episodes(self, done: np.ndarray) -> None:
        """Log the episodes of the envs where ``done`` holds, and start their counts afresh
        (the returns and lengths must already include this step)."""
        run = self.run
        for i in np.flatnonzero(done):
            record = run.returns_record(
                self.returns[i],
                step=run.agent.steps,
                episode=len(run.episodes),
                length=int(self.lengths[i]),
            )
            run.episodes.append(record)
            run.notify("on_episode", record)
            self.returns[i] = 0.0
            self.lengths[i] = 0


def collect(run: Run) -> None:
    """Step the envs with the agent until ``run.config.steps``, or until
    ``run.config.max_episodes`` training episodes have ended if that comes first; the
    callbacks do the rest."""
    agent, envs, config = run.agent, run.envs, run.config
    tracker = EpisodeTracker(run)
    step = tracker.step
    episodes = math.inf if config.max_episodes is None else config.max_episodes
    with InterruptAtStepBoundary() as interrupt:
        while agent.steps < config.steps and len(run.episodes) < episodes:
            if interrupt.requested:
                # Between two steps: the agent, its memory and the logs agree with each other.
                run.notify("on_interrupt")
                raise TrainingInterrupted
            before = agent.steps
            step.actions = agent.act(envs.obs)
            envs.step(step.actions)
            agent.observe(step)
            tracker.after_step(before)


class RunSession:
    """One run from set-up to result: its envs, agent, callbacks, final evaluation and files.

    ``open_run`` builds it; ``start`` starts the callbacks; after the steps, ``finish`` takes
    the final evaluation and ``close`` ends the callbacks and the envs (always, also after an
    error); ``result`` is then the run's ``RunResult`` (written to the run folder if any).
    """

    def __init__(self, run: Run, metrics: MetricsLog, evaluation: PeriodicEvaluation) -> None:
        self.run = run
        self.metrics = metrics
        self.evaluation = evaluation
        self.started: list[Callback] = []
        self.final: Any = None
        self.closed = False

    def start(self) -> None:
        """Start every callback (those that started are the ones ``close`` ends)."""
        for callback in self.run.callbacks:
            callback.on_start(self.run)
            self.started.append(callback)

    def finish(self) -> None:
        """Close the metrics log and take the final evaluation."""
        self.metrics.log(self.run)  # the updates since the last full row
        self.final = self.evaluation.final(self.run)

    def close(self) -> None:
        """End the callbacks that started (a writer, a bar) and close the envs; idempotent."""
        if self.closed:
            return
        self.closed = True
        try:
            for callback in self.started:
                callback.on_end(self.run)
        finally:
            self.run.envs.close()

    def result(self) -> RunResult:
        """The finished run's result, saved to its folder when it has one."""
        from morl.agents.checkpoint import checkpoint_bytes

        run = self.run
        result = RunResult(
            config=run.config,
            objectives=run.objectives,
            episodes=run.episodes,
            evaluations=run.evaluations,
            final_evaluation=_final_evaluation(run, self.final),
            checkpoint=checkpoint_bytes(
                run.agent, run.metadata, include_replay=run.out_path is not None
            ),
            wall_seconds=run.wall_seconds(),
            agent_hyperparameters=run.hyperparameters,
            metrics=run.metrics,
            records=run.records,
        )
        if run.out_path is not None:
            result.save(run.out_path, replaces=run.checkpoint_sha256)
        return result


def open_run(
    config: TrainConfig,
    *,
    progress: bool = True,
    out_dir: str | os.PathLike[str] | None = None,
    checkpoint_every: int | None = None,
    existing: str = "refuse",
    metrics_every: int = DEFAULT_METRICS_EVERY,
    tensorboard: bool = False,
    command: str | None = None,
    callbacks: Sequence[Callback] = (),
) -> RunSession:
    """Set a run up as ``train`` describes (envs, agent, run folder, callbacks), ready to step."""
    from morl.agents import make_config
    from morl.env_batch import EnvBatch, check_env_kwargs
    from morl.seeding import derive_seeds

    start_time = time.perf_counter()
    if existing not in EXISTING:
        raise ValueError(f"existing={existing!r} (allowed: {', '.join(map(repr, EXISTING))})")
    if metrics_every < 1:
        raise ValueError(f"metrics_every={metrics_every} (allowed: an integer >= 1)")
    config = config.resolved()
    # Before the envs are made: 100,000 of them take a minute, and a run of 1e12 steps never ends.
    limits.check_run(config.steps, config.num_envs, config.eval_episodes)
    out_path = Path(out_dir) if out_dir is not None else None
    if tensorboard and out_path is None:
        raise ValueError("tensorboard=True needs an out_dir to write the events into")
    if tensorboard:
        _summary_writer_class()  # a missing extra is reported before anything runs
    config, previous = _previous_run(config, out_path, existing)
    check_env_kwargs(config.env_id, config.env_kwargs)
    agent_config = make_config(config.agent, config.overrides)
    records, purpose = _session_records(command, previous)
    # One seed per env, unrelated to other runs' and to the evaluation episodes' seeds.
    seeds = derive_seeds(config.seed, purpose, config.num_envs)
    envs = EnvBatch(config.env_id, config.env_kwargs, config.num_envs, seeds)
    try:
        objectives = envs.objectives
        scalarizer = resolve_scalarizer(config.scalarizer, envs.reward_dim, objectives)
        agent = _run_agent(config, envs, scalarizer, previous)
    except BaseException:
        envs.close()
        raise
    run = Run(
        config=config,
        agent=agent,
        envs=envs,
        scalarizer=scalarizer,
        objectives=objectives,
        out_path=out_path,
        metadata={"train_config": config.to_dict(), "objectives": list(objectives)},
        hyperparameters=agent_config.to_dict(),
        records=records,
        start_time=start_time,
    )
    if previous is not None:
        run.episodes, run.evaluations, run.metrics = (
            previous.episodes,
            previous.evaluations,
            previous.metrics,
        )
        run.earlier_seconds = previous.wall_seconds
        run.checkpoint_sha256 = list(previous.checkpoint_sha256)
    if checkpoint_every is None:
        checkpoint_every = config.eval_every or max(1, config.steps // 10)
    metrics = MetricsLog(metrics_every)
    evaluation = PeriodicEvaluation(config.eval_every)
    try:
        if out_path is not None:
            _start_run_folder(run, out_path, existing)
        built_in = _built_in_callbacks(
            agent, metrics, evaluation, out_path, checkpoint_every, tensorboard, progress
        )
        run.callbacks = [*built_in, *callbacks]
    except BaseException:
        envs.close()
        raise
    return RunSession(run, metrics, evaluation)


def _built_in_callbacks(
    agent: Any,
    metrics: MetricsLog,
    evaluation: PeriodicEvaluation,
    out_path: Path | None,
    checkpoint_every: int,
    tensorboard: bool,
    progress: bool,
) -> list[Callback]:
    """The callbacks every run has, in the order they run after each step: GPI-LS's weight
    rounds (first, so that a round's weights are in place before the step's evaluation
    plays), the metrics log, the periodic evaluation, checkpoints and TensorBoard (with a run
    folder), and the progress bar."""
    built_in: list[Callback] = [metrics, evaluation]
    if getattr(agent, "selects_weights", False):
        built_in.insert(0, WeightRounds())
    if out_path is not None:
        built_in.append(Checkpoints(checkpoint_every, metrics))
        if tensorboard:
            built_in.append(TensorBoardLog(out_path / TENSORBOARD_DIR))
    built_in.append(ProgressBar(progress))
    return built_in


def _previous_run(
    config: TrainConfig, out_path: Path | None, existing: str
) -> tuple[TrainConfig, PreviousRun | None]:
    """The run to resume in ``out_path`` and its config (``existing="resume"``), or none; a
    folder that already holds a run is refused where ``existing`` says so."""
    if out_path is None:
        return config, None
    found = existing_run_files(out_path)
    if existing == "resume":
        previous = read_previous(out_path, config)
        return previous.config, previous
    if found and existing == "refuse":
        raise RunExistsError(out_path, found)
    return config, None


def _session_records(command: str | None, previous: PreviousRun | None) -> tuple[dict, str]:
    """What run.json records of this session (with the earlier sessions of a resumed run),
    and the purpose its env seeds are derived for."""
    from morl.seeding import TRAINING

    records = run_records(command)
    if previous is None:
        return records, TRAINING
    resumed_at = int(previous.checkpoint["agent"]["steps"])
    # Fresh episodes of their own: the first start's seeds would replay its first episodes.
    purpose = f"{TRAINING}-resumed-at-{resumed_at}" if resumed_at else TRAINING
    records["resumed_at_step"] = resumed_at
    earlier = previous.records.pop("earlier_sessions", [])
    records["earlier_sessions"] = [*earlier, previous.records] if previous.records else earlier
    return records, purpose


def _run_agent(
    config: TrainConfig, envs: Any, scalarizer: Any, previous: PreviousRun | None
) -> Any:
    """A new agent of the run's preset for ``envs``, or the resumed run's, from its checkpoint."""
    from morl.agents import make_agent
    from morl.agents.checkpoint import load_agent

    if previous is not None:
        # Partial n-step windows end as truncations, partial rollouts are dropped: the envs
        # start afresh.
        agent, _ = load_agent(previous.checkpoint, device=config.device)
        return agent
    return make_agent(
        config.agent,
        config.overrides,
        envs.observation_space,
        envs.action_space,
        envs.reward_dim,
        scalarizer,
        total_steps=config.steps,
        num_envs=config.num_envs,
        seed=config.seed,
        device=config.device,
    )


def _start_run_folder(run: Run, out_path: Path, existing: str) -> None:
    """Write config.json and run.json first, so that the folder tells what it is from the
    start, should the run be killed (a run folder replaced with ``existing="overwrite"``)."""
    if existing == "overwrite":
        remove_run_files(out_path)
    atomic_write_json(out_path / "config.json", run.config.to_dict())
    write_run_json(
        out_path,
        run.objectives,
        run.earlier_seconds,
        run.hyperparameters,
        run.records,
        run.checkpoint_sha256,
    )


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
    callbacks: Sequence[Callback] = (),
) -> RunResult:
    """Train one agent of any algorithm and evaluate it greedily; deterministic for a seed on
    the CPU.

    With ``out_dir``, config.json and run.json are written there once the run is set up, and
    the logs and a checkpoint (with the replay buffer of an off-policy agent, so that a resumed
    run learns from the same memory) every ``checkpoint_every`` steps (default: at each
    evaluation, or every tenth of the run) and on Ctrl-C; a NaN/inf loss raises
    ``NonFiniteLossError`` and leaves the last good checkpoint in place. A folder that holds an
    earlier run is refused (``RunExistsError``) unless ``existing`` is ``"overwrite"`` (its run
    files are deleted once this run is set up) or ``"resume"``: the agent is restored from its
    checkpoint, its logs are read back, and training goes on to ``config.steps`` from freshly
    reset envs; ``config`` must equal the saved one but for ``steps``. A resumed DQN keeps the
    replay capacity and prioritized-replay beta schedule of the run's first start.

    ``metrics_every``: gradient updates per row of the metrics log (see the agent's
    ``take_metrics``); a shorter row closes the log at each checkpoint and at the end, so that
    no update's loss is lost, not even on a resume. ``tensorboard``: also write the metrics,
    episodes and evaluations as TensorBoard events into ``out_dir/tensorboard`` (needs the
    ``tensorboard`` extra). ``command``: the command line for run.json (default: this
    process's argv). ``on_start(config, step)`` is called once the run is set up, before its
    first step. ``callbacks`` run after the built-in ones, at each of their hooks.
    """
    session = open_run(
        config,
        progress=progress,
        out_dir=out_dir,
        checkpoint_every=checkpoint_every,
        existing=existing,
        metrics_every=metrics_every,
        tensorboard=tensorboard,
        command=command,
        callbacks=callbacks,
    )
    try:
        session.start()
        if on_start is not None:
            on_start(session.run.config, session.run.agent.steps)
        collect(session.run)
        session.finish()
    finally:
        session.close()
    return session.result()


def _final_evaluation(run: Run, final: Any) -> dict[str, Any]:
    returns = final.returns
    utilities = np.array([episode_utility(run.scalarizer, row) for row in returns])
    out = {
        "objectives": list(run.objectives),
        "step": run.agent.steps,
        "mean": returns.mean(axis=0).tolist(),
        "std": returns.std(axis=0).tolist(),
        "utility_mean": float(utilities.mean()),
        "utility_std": float(utilities.std()),
        "returns": returns.tolist(),
    }
    if final.discounted_returns is not None:
        # The return the agent optimises, beside the undiscounted one that tables show.
        out["discount"] = final.discount
        out["discounted_mean"] = final.discounted_returns.mean(axis=0).tolist()
        out["discounted_std"] = final.discounted_returns.std(axis=0).tolist()
    if final.gymnasium_scores is not None:
        scores = final.gymnasium_scores
        out["gymnasium_score_mean"] = float(scores.mean())
        out["gymnasium_score_std"] = float(scores.std())
        out["gymnasium_scores"] = scores.tolist()
    return out


def _summary_writer_class() -> Any:
    """torch's TensorBoard ``SummaryWriter``, or a MissingExtraError saying how to install it."""
    tensorboard = require(
        "torch.utils.tensorboard",
        package="tensorboard",
        extra="tensorboard",
        purpose="TensorBoard output",
    )
    return tensorboard.SummaryWriter
