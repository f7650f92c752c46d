"""The driver's loop: keep a backend's workers busy with tasks, and record each run's outcome as
it comes back.

Both a grid study (:mod:`morl.study.runner`, a fixed :class:`TaskQueue`) and a search
(:mod:`morl.study.search`, whose tasks depend on earlier outcomes) run their runs through
:func:`drive`.
"""

from __future__ import annotations

import sys
from collections import deque
from collections.abc import Iterable
from dataclasses import replace
from typing import Protocol, TextIO

from tqdm.auto import tqdm

from morl.study.backends import Backend, RunOutcome
from morl.study.expand import RunSpec
from morl.study.layout import ResultsLayout


class TaskSource(Protocol):
    """Where the backend loop gets its tasks and sends each run's outcome."""

    def next_task(self) -> list[RunSpec] | None:
        """The next task (a run, or a population), or None when there is none now."""

    def finished(self, run: RunSpec, outcome: RunOutcome) -> None:
        """Take one run's outcome, once the driver has recorded it."""


class TaskQueue:
    """A fixed list of tasks, handed out in order."""

    def __init__(self, tasks: Iterable[list[RunSpec]]) -> None:
        self.tasks = deque(tasks)

    def next_task(self) -> list[RunSpec] | None:
        """The next task of the list."""
        return self.tasks.popleft() if self.tasks else None

    def finished(self, run: RunSpec, outcome: RunOutcome) -> None:
        """Nothing to do: a grid's tasks do not depend on outcomes."""


def drive(
    pool: Backend,
    source: TaskSource,
    *,
    total: int,
    already: int,
    desc: str,
    layout: ResultsLayout,
    checkpoint_every: int | None = None,
    progress: bool = True,
    out: TextIO | None = None,
) -> list[RunOutcome]:
    """Keep ``pool``'s workers busy with ``source``'s tasks, record each run as it comes back
    (a pruned run leaves no folder), report it, and close the pool; returns the failed runs'
    outcomes. ``total`` and ``already`` size the progress bar. A run trained alone gets
    mid-run checkpoints in its partial folder with ``checkpoint_every``, or when that folder
    holds one already; its partial folder goes once the run is recorded (a failed run keeps
    it, so that a rerun resumes)."""
    out = out or sys.stdout
    by_id: dict[str, RunSpec] = {}
    failed: list[RunOutcome] = []
    bar = tqdm(
        total=total,
        initial=already,
        unit="run",
        desc=desc,
        disable=not progress,
        dynamic_ncols=True,
        file=sys.stderr,
    )
    finished = already
    submitted = already  # runs handed to the pool, counted like ``finished``

    def show_counts() -> None:
        # Runs, not tasks: a population of K runs in flight counts K.
        bar.set_postfix_str(
            f"done={finished - len(failed)} running={submitted - finished} failed={len(failed)}",
            refresh=True,
        )

    try:
        while True:
            while pool.running < pool.workers:
                task = source.next_task()
                if task is None:
                    break
                if len(task) == 1:
                    task = [_with_checkpoints(task[0], layout, checkpoint_every)]
                by_id.update((run.run_id, run) for run in task)
                pool.submit(task)
                submitted += len(task)
            if not pool.running:
                break
            show_counts()
            for outcome in pool.wait(timeout=1.0):
                run = by_id[outcome.run_id]
                finished += 1
                if outcome.ok:
                    layout.record_success(run.run_id, outcome.result, run.identity)
                    layout.remove_partial(run.run_id)
                elif outcome.pruned:
                    layout.remove_partial(run.run_id)
                else:
                    layout.record_failure(
                        run.run_id,
                        outcome.error or "unknown error",
                        outcome.traceback or "",
                        run.config,
                    )
                    failed.append(outcome)
                source.finished(run, outcome)
                line = _finished_line(run, outcome, finished, max(total, finished))
                if progress:
                    bar.write(line, file=out)
                else:
                    print(line, file=out, flush=True)
                bar.update(1)
                show_counts()
    except BaseException:
        bar.close()
        pool.close(abort=True)
        raise
    bar.close()
    pool.close()
    return failed


def _with_checkpoints(run: RunSpec, layout: ResultsLayout, every: int | None) -> RunSpec:
    if every is None and not layout.has_partial(run.run_id):
        return run
    return replace(run, checkpoint=(str(layout.partial_dir(run.run_id)), every))


def _finished_line(run: RunSpec, outcome: RunOutcome, index: int, total: int) -> str:
    head = (
        f"[{index}/{total}] {'done  ' if outcome.ok else 'FAILED'} {run.run_id}  {run.agent}  "
        f"{run.scalarizer_label}  seed={run.seed}"
    )
    if outcome.pruned:
        return head.replace("FAILED", "pruned") + f"  {outcome.error}"
    if not outcome.ok:
        return f"{head}  {outcome.error}"
    final = outcome.result.final_evaluation
    means = "  ".join(
        f"{name}={mean:.4g}" for name, mean in zip(final["objectives"], final["mean"], strict=True)
    )
    score = final.get("gymnasium_score_mean")
    score_text = "" if score is None else f"  gymnasium_score={score:.4g}"
    return (
        f"{head}  {means}  utility={final['utility_mean']:.4g}{score_text}  "
        f"({outcome.seconds:.0f} s)"
    )
