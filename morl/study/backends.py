"""Where runs execute: a local process pool, or Ray tasks on a local instance or a cluster.

Both return each run's whole :class:`morl.train.RunResult` (logs, final evaluation, checkpoint
bytes) to the driver, which alone writes files, so workers never need the results folder.
"""

from __future__ import annotations

import concurrent.futures as futures
import ctypes
import json
import multiprocessing
import os
import shlex
import signal
import sys
import time
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

from morl.study.expand import RunSpec

BACKENDS = ("local", "ray")


@dataclass
class RunOutcome:
    """What comes back from one run: its result, or the error that stopped it."""

    run_id: str
    result: Any | None  # morl.train.RunResult
    error: str | None = None
    traceback: str | None = None
    seconds: float = 0.0
    pruned: bool = False  # a search's pruner stopped it (``error`` says where); not a failure
    pruned_at: int | None = None  # the step it stopped at

    @property
    def ok(self) -> bool:
        """Whether the run finished."""
        return self.result is not None


def training_config(config: dict[str, Any], hyperparameters: dict[str, Any] | None) -> Any:
    """The TrainConfig a worker trains for a run: its ``config`` with ``hyperparameters`` (the
    driver's resolved ones, when given) as the overrides."""
    from morl.train import TrainConfig

    if hyperparameters:
        config = {**config, "overrides": dict(hyperparameters)}
    return TrainConfig.from_dict(config)


def execute_run(
    run_id: str,
    config: dict[str, Any],
    hyperparameters: dict[str, Any] | None = None,
    command: str | None = None,
    pruning: Any | None = None,
    checkpoint: tuple[str, int | None] | None = None,
) -> RunOutcome:
    """Train one run in this process and return its outcome; exceptions become failed outcomes.

    ``hyperparameters``: every agent hyperparameter as the driver resolved them (RunSpec's). The
    run trains exactly these, whatever this worker's presets say, because the run id hashes
    them; ``config.json`` still holds ``config``, the study's own words. ``command``: the
    study driver's command line, for the run's records (a worker's own argv says nothing).
    ``pruning``: a search's training callback that stops the run (``RunPruned``) when the
    search's pruner says so; the outcome is then marked pruned, not failed. ``checkpoint``:
    ``(folder, every)`` trains in ``folder`` with a checkpoint every ``every`` steps (None: the
    run's default), resuming from the checkpoint an earlier, killed worker left there (see
    ``train_resumable``).
    """
    _one_thread()
    start = time.perf_counter()
    try:
        from morl.train import TrainConfig, train

        callbacks = () if pruning is None else (pruning,)
        training = training_config(config, hyperparameters)
        if checkpoint is None:
            result = train(training, progress=False, command=command, callbacks=callbacks)
        else:
            folder, every = checkpoint
            result = train_resumable(training, Path(folder), every, command, callbacks)
        result.config = TrainConfig.from_dict(config)
    except RunPruned as pruned:
        seconds = time.perf_counter() - start
        return RunOutcome(run_id, None, str(pruned), None, seconds, True, pruned.step)
    except Exception as error:  # a failed run is recorded, the study goes on
        return RunOutcome(
            run_id,
            None,
            f"{type(error).__name__}: {error}",
            traceback.format_exc(),
            time.perf_counter() - start,
        )
    return RunOutcome(run_id, result, seconds=time.perf_counter() - start)


def train_resumable(
    config: Any,
    folder: Path,
    every: int | None,
    command: str | None = None,
    callbacks: tuple = (),
) -> Any:
    """Train ``config`` in ``folder`` as ``morl train --out`` does, with a checkpoint (replay
    included) every ``every`` steps, and return its RunResult with the replay dropped from the
    final checkpoint, as a run trained in memory has it.

    A folder that already holds a checkpoint of this run (a killed worker's) is resumed from
    it, as ``morl train --resume`` does: training goes on from freshly reset envs, so a resumed
    run is not bit-identical to an uninterrupted one (its run.json records ``resumed_at_step``).
    A folder whose run already finished (a driver killed before recording it) is read back.
    """
    from morl.agents.checkpoint import checkpoint_bytes, load_agent, read_checkpoint
    from morl.runs import RunResult
    from morl.train import train

    existing = "overwrite"
    if (folder / "checkpoint.pt").is_file():
        saved_steps = int(read_checkpoint(folder / "checkpoint.pt")["agent"]["steps"])
        final = folder / "final_evaluation.json"
        # A final evaluation at the checkpoint's step: it finished (by its steps, or earlier
        # by an episode budget).
        if final.is_file() and json.loads(final.read_text()).get("step") == saved_steps:
            existing = "finished"
        elif saved_steps < config.steps:
            existing = "resume"
        # else: killed between its last checkpoint and its final evaluation; train afresh
    if existing == "finished":
        result = RunResult.load(folder)
    else:
        result = train(
            config,
            progress=False,
            out_dir=folder,
            checkpoint_every=every,
            existing=existing,
            command=command,
            callbacks=callbacks,
        )
    agent, metadata = load_agent(result.checkpoint)
    result.checkpoint = checkpoint_bytes(agent, metadata, include_replay=False)
    return result


class RunPruned(Exception):
    """A search's pruner stopped a run at ``step``."""

    def __init__(self, step: int) -> None:
        self.step = step
        super().__init__(f"pruned at step {step}")


def execute_task(
    runs: list[tuple[str, dict[str, Any], dict[str, Any] | None, Any, Any]],
    command: str | None = None,
) -> list[RunOutcome]:
    """Train a task, one run or a population (``(run_id, config, hyperparameters, pruning,
    checkpoint)`` each, as ``execute_run`` takes them), in this process; returns each run's
    outcome, in order. A population's members are never pruned nor checkpointed mid-run: both
    are per run.

    A population's members fail alone: a NaN loss in one is that run's failed outcome, and the
    others finish. An error that stops the whole population fails each of its runs.
    """
    if len(runs) == 1:
        run_id, config, hyperparameters, pruning, checkpoint = runs[0]
        return [execute_run(run_id, config, hyperparameters, command, pruning, checkpoint)]
    _one_thread()
    start = time.perf_counter()
    run_ids = [run_id for run_id, *_ in runs]
    try:
        from morl.train import TrainConfig
        from morl.train_population import train_population

        given = [TrainConfig.from_dict(config) for _, config, *_ in runs]
        training = [training_config(config, resolved) for _, config, resolved, *_ in runs]
        results = train_population(training, progress=False, command=command)
    except Exception as error:
        seconds = time.perf_counter() - start
        message, trace = f"{type(error).__name__}: {error}", traceback.format_exc()
        return [RunOutcome(run_id, None, message, trace, seconds) for run_id in run_ids]
    seconds = time.perf_counter() - start
    outcomes = []
    for run_id, config, result in zip(run_ids, given, results, strict=True):
        if isinstance(result, Exception):
            trace = "".join(traceback.format_exception(result))
            outcomes.append(
                RunOutcome(run_id, None, f"{type(result).__name__}: {result}", trace, seconds)
            )
        else:
            result.config = config
            outcomes.append(RunOutcome(run_id, result, seconds=seconds))
    return outcomes


def _task_arguments(
    task: list[RunSpec],
) -> list[tuple[str, dict[str, Any], dict[str, Any], Any, Any]]:
    return [
        (run.run_id, run.config, run.hyperparameters, run.pruning, run.checkpoint) for run in task
    ]


def driver_command() -> str:
    """The command line of this (the driver's) process, as run records keep it."""
    return shlex.join(sys.argv)


def default_workers() -> int:
    """One worker per core this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def _one_thread() -> None:
    # Small networks train fastest on one thread, and N workers on N cores must not oversubscribe.
    # The variables reach libraries loaded from now on (and child processes); numpy's BLAS is
    # loaded already by then and read them at load time, so its pools are limited in place: a
    # 183 x 90 matmul took 12 ms on two BLAS threads beside another worker, 0.1 ms on one.
    for name in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        os.environ[name] = "1"
    from threadpoolctl import threadpool_limits

    threadpool_limits(1)
    import torch

    torch.set_num_threads(1)


def init_helper_process() -> None:
    """Set up a process the driver starts (a worker, the pruning oracle's manager): the kernel
    kills it when the driver dies (Linux), and Ctrl-C is left to the driver."""
    # A helper outlives a killed driver otherwise, burning a core on results nobody will write.
    try:
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        pr_set_pdeathsig = 1
        libc.prctl(pr_set_pdeathsig, signal.SIGKILL)
    except OSError:
        pass
    # Ctrl-C goes to the driver, which decides; helpers must not print their own tracebacks.
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _init_local_worker() -> None:
    init_helper_process()
    _one_thread()


class Backend(Protocol):
    """Runs tasks (one RunSpec, or a population of them) and hands back each run's RunOutcome
    as its task finishes."""

    workers: int

    @property
    def running(self) -> int:
        """How many runs are in flight."""

    def submit(self, task: list[RunSpec]) -> None:
        """Start a task: its runs train together, in one worker."""

    def wait(self, timeout: float) -> list[RunOutcome]:
        """The runs of the tasks that finished within ``timeout`` seconds (possibly none)."""

    def close(self, abort: bool = False) -> None:
        """Stop the workers; ``abort`` kills runs in flight instead of waiting for them."""


class LocalBackend:
    """A pool of ``workers`` spawned processes, one torch thread each."""

    def __init__(self, workers: int | None = None, max_retries: int = 1):
        self.workers = workers or default_workers()
        self.max_retries = max_retries
        # spawn, not fork (torch and threads do not survive fork) nor forkserver (its workers
        # are the server's children, so they would outlive a killed driver).
        self._context = multiprocessing.get_context("spawn")
        self._pool = self._new_pool()
        self._in_flight: dict[futures.Future, tuple[list[RunSpec], int]] = {}
        self._retries: list[tuple[list[RunSpec], int]] = []

    def _new_pool(self) -> futures.ProcessPoolExecutor:
        return futures.ProcessPoolExecutor(
            max_workers=self.workers, mp_context=self._context, initializer=_init_local_worker
        )

    def submit(self, task: list[RunSpec], attempt: int = 0) -> None:
        """Start a task in the pool."""
        future = self._pool.submit(execute_task, _task_arguments(task), driver_command())
        self._in_flight[future] = (task, attempt)

    def wait(self, timeout: float) -> list[RunOutcome]:
        """Finished runs; a worker that died is retried up to ``max_retries`` times."""
        done, _ = futures.wait(
            list(self._in_flight), timeout=timeout, return_when=futures.FIRST_COMPLETED
        )
        outcomes: list[RunOutcome] = []
        broken = False
        for future in done:
            task, attempt = self._in_flight.pop(future)
            try:
                outcomes.extend(future.result())
            except futures.process.BrokenProcessPool as error:
                broken = True
                outcomes.extend(self._retry_or_fail(task, attempt, error))
        if broken:
            # Every run of a broken pool is lost with it; they start again in a new pool.
            lost = list(self._in_flight.values())
            self._in_flight.clear()
            self._pool.shutdown(wait=False, cancel_futures=True)
            self._pool = self._new_pool()
            for task, attempt in lost:
                outcomes.extend(self._retry_or_fail(task, attempt, "its pool broke"))
            for task, attempt in self._retries:
                self.submit(task, attempt)
            self._retries.clear()
        return outcomes

    def _retry_or_fail(self, task: list[RunSpec], attempt: int, error: object) -> list[RunOutcome]:
        if attempt < self.max_retries:
            self._retries.append((task, attempt + 1))
            return []
        return [RunOutcome(run.run_id, None, f"worker process died: {error}") for run in task]

    @property
    def running(self) -> int:
        """How many tasks are in the pool now."""
        return len(self._in_flight)

    def close(self, abort: bool = False) -> None:
        """Stop the pool; ``abort`` kills the runs in flight instead of waiting for them."""
        if abort:
            # The executor has no public kill before Python 3.14; its processes are plain ones.
            for process in list(getattr(self._pool, "_processes", {}).values()):
                process.kill()
        self._pool.shutdown(wait=not abort, cancel_futures=True)


class RayBackend:
    """Each task (a run, or a whole population) is a Ray task (num_cpus=1, retried when its
    worker dies)."""

    def __init__(
        self, address: str | None = None, workers: int | None = None, max_retries: int = 3
    ):
        import ray

        self._ray = ray
        if address is None:
            # No address starts a local instance with one CPU per worker.
            self.workers = workers or default_workers()
            ray.init(
                num_cpus=self.workers,
                include_dashboard=False,
                log_to_driver=False,
                ignore_reinit_error=True,
            )
        else:
            ray.init(address=address, log_to_driver=False, ignore_reinit_error=True)
            self.workers = workers or max(1, int(ray.cluster_resources().get("CPU", 1)))
        # A population is one task: its members step together in one worker process.
        self._task = ray.remote(num_cpus=1, max_retries=max_retries)(execute_task)
        self._in_flight: dict[Any, list[RunSpec]] = {}

    def submit(self, task: list[RunSpec]) -> None:
        """Start a task (one run or a population) as a Ray task."""
        ref = self._task.remote(_task_arguments(task), driver_command())
        self._in_flight[ref] = task

    def wait(self, timeout: float) -> list[RunOutcome]:
        """Runs whose tasks finished; a task that failed after its retries becomes a failure."""
        if not self._in_flight:
            return []
        ready, _ = self._ray.wait(list(self._in_flight), num_returns=1, timeout=timeout)
        outcomes = []
        for ref in ready:
            task = self._in_flight.pop(ref)
            try:
                outcomes.extend(self._ray.get(ref))
            except Exception as error:  # Ray wraps worker deaths in several types
                message = f"{type(error).__name__}: {error}"
                outcomes.extend(RunOutcome(run.run_id, None, message) for run in task)
        return outcomes

    @property
    def running(self) -> int:
        """How many tasks are in flight now."""
        return len(self._in_flight)

    def close(self, abort: bool = False) -> None:
        """Cancel unfinished tasks and disconnect (stopping a local instance)."""
        for ref in self._in_flight:
            self._ray.cancel(ref, force=True)
        self._ray.shutdown()


def make_backend(name: str, address: str | None = None, workers: int | None = None) -> Backend:
    """The backend called ``name`` (one of BACKENDS)."""
    if name == "local":
        if address is not None:
            raise ValueError("--address is for --backend ray; the local backend has no address")
        return LocalBackend(workers)
    if name == "ray":
        return RayBackend(address, workers)
    raise ValueError(f"unknown backend {name!r} (allowed: {', '.join(BACKENDS)})")
