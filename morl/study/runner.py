"""The study driver: validate, expand, run what is not done yet, record, then analyse.

The driver alone writes the results folder. A run is written the moment it comes back, each file
atomically and its done marker last, so killing the driver at any moment loses at most the runs
still in flight; running the study again picks up where it stopped.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any, TextIO

from morl import explorer
from morl.extras import MissingExtraError, require
from morl.io import DamagedFileError, folder_problem
from morl.study import analysis as study_analysis
from morl.study import search as searching
from morl.study.backends import Backend, RunOutcome, default_workers, make_backend
from morl.study.drive import TaskQueue, drive
from morl.study.errors import StudyValidationError
from morl.study.expand import EXECUTION_ONLY, RunSpec, expand
from morl.study.layout import ResultsLayout, fresh_root
from morl.study.populations import plan_tasks
from morl.study.report import plot_results
from morl.study.search_report import analyse_search, describe_search
from morl.study.validate import LoadedStudy, load_study


def run_study(
    path: str | Path,
    *,
    backend: str = "local",
    address: str | None = None,
    workers: int | None = None,
    population: str | int = "auto",
    checkpoint_every: int | None = None,
    fresh: bool = False,
    dry_run: bool = False,
    analyse: bool = True,
    progress: bool = True,
    out: TextIO | None = None,
    videos: bool = True,
) -> int:
    """Run the study file at ``path`` end to end; returns the exit status.

    0: every run finished (and the analysis was written); 1: some runs failed (recorded in
    their ``error.json``; the rest of the study and the analysis still went ahead);
    2: the study file is invalid, and nothing was created.

    ``population``: ``"auto"`` (runs that differ only in scalarizer and seed train together,
    in populations sized for the machine), ``"off"``, or the largest population K.

    ``checkpoint_every``: each run trained alone writes a checkpoint (replay included) every
    this many steps into ``partial/<id>/``, and a driver started after a kill resumes such a
    run from its checkpoint instead of from step 0 (``morl.study.backends.train_resumable``);
    the local backend, or Ray without an address, whose workers share the driver's disk.
    A run's partial folder, wherever it came from, is always resumed, never thrown away.

    ``videos``: the analysis's explorer page (``explorer.html``) shows each run's greedy
    episode as an animation; False leaves them out.
    """
    out = out or sys.stdout
    try:
        loaded = load_study(path)
    except StudyValidationError as error:
        print(error.report(), file=sys.stderr)
        return 2
    layout = ResultsLayout(Path(loaded.study.output) / loaded.study.name)
    problem = _start_problem(path, loaded, layout, backend, address, checkpoint_every, dry_run)
    if problem is not None:
        print(f"morl study: {problem}", file=sys.stderr)
        return 2
    if loaded.study.search is not None:
        return _run_search_study(
            loaded, layout, backend, address, workers, fresh, dry_run, analyse, progress, out
        )
    runs = expand(loaded)
    if dry_run:
        _print_dry_run(runs, layout, backend, population, workers, out)
        return 0
    with layout.lock():
        _start_afresh(layout, fresh, out)
        layout.remove_debris()
        layout.write_study(loaded.resolved())
        _mention_earlier_runs(runs, layout, out)
        for line in set_aside_damaged(runs, layout):
            print(line, file=out, flush=True)
        failed = execute_runs(
            loaded,
            runs,
            layout,
            backend=backend,
            address=address,
            workers=workers,
            population=population,
            checkpoint_every=checkpoint_every,
            progress=progress,
            out=out,
        )
        analysis_damaged = False
        if analyse:
            try:
                analyse_results(layout.root, out, videos=videos)
            except DamagedFileError as error:  # damaged since this driver checked it
                print(f"morl study: {error}", file=sys.stderr)
                analysis_damaged = True
    _print_outcome(loaded.study.name, runs, layout, failed, out)
    return 1 if failed or analysis_damaged else 0


def _start_problem(
    path: str | Path,
    loaded: LoadedStudy,
    layout: ResultsLayout,
    backend: str,
    address: str | None,
    checkpoint_every: int | None,
    dry_run: bool,
) -> str | None:
    """Why the study cannot start, in one line, or None: checked before anything is written,
    so that a study that cannot start leaves no study.yaml behind."""
    problem = folder_problem(layout.root)
    if problem is not None:
        return (
            f"{path}: output: {layout.root}: {problem} (allowed: a folder this user can write; "
            "set output: in the study file)"
        )
    if backend == "ray" and not dry_run:
        try:
            require("ray", extra="ray", purpose="--backend ray")
        except MissingExtraError as error:
            return str(error)
    if checkpoint_every is not None:
        return _checkpointing_problem(checkpoint_every, backend, address, loaded) or None
    return None


def _print_dry_run(
    runs: list[RunSpec],
    layout: ResultsLayout,
    backend: str,
    population: str | int,
    workers: int | None,
    out: TextIO,
) -> None:
    """``--dry-run``: the runs, what earlier runs there are, and how they would be grouped."""
    print(format_run_table(runs, layout), file=out)
    for line in describe_earlier_runs(runs, layout):
        print(line, file=out)
    pending = [run for run in runs if not layout.is_done(run.run_id)]
    if pending and backend == "local":
        tasks = plan_tasks(pending, population, workers or default_workers())
        plan = _describe_tasks(tasks).removeprefix("; ")
        if plan:
            print(f"--population {population}: {plan}", file=out)
    print(f"{len(runs)} runs; nothing was run (--dry-run)", file=out)


def _print_outcome(
    name: str, runs: list[RunSpec], layout: ResultsLayout, failed: list, out: TextIO
) -> None:
    """The study's last lines: runs done and failed, and where each failure is recorded."""
    done = sum(layout.is_done(run.run_id) for run in runs)
    print(
        f"{name}: {done}/{len(runs)} runs done, {len(failed)} failed; results in {layout.root}",
        file=out,
    )
    for outcome in failed:
        print(
            f"  failed {outcome.run_id}: {outcome.error} (see {layout.error_of(outcome.run_id)})",
            file=out,
        )


def _run_search_study(
    loaded: LoadedStudy,
    layout: ResultsLayout,
    backend: str,
    address: str | None,
    workers: int | None,
    fresh: bool,
    dry_run: bool,
    analyse: bool,
    progress: bool,
    out: TextIO,
) -> int:
    if dry_run:
        print(describe_search(loaded, layout), file=out)
        print("nothing was run (--dry-run)", file=out)
        return 0
    try:
        # Before the lock and study.yaml: a search that cannot run leaves nothing behind.
        searching.check_search_extra()
    except MissingExtraError as error:
        print(f"morl study: {error}", file=sys.stderr)
        return 2
    with layout.lock():
        _start_afresh(layout, fresh, out)
        try:
            opened = searching.open_search(loaded, layout)
        except searching.SearchChangedError as error:
            print(f"morl study: {error}", file=sys.stderr)
            return 2
        layout.remove_debris()
        layout.write_study(loaded.resolved())
        failed = searching.run_search(
            loaded,
            layout,
            opened,
            backend=backend,
            address=address,
            workers=workers,
            progress=progress,
            out=out,
        )
        if analyse:
            for line in analyse_search(loaded, layout):
                print(line, file=out)
    print(
        f"{loaded.study.name}: search finished, {len(failed)} runs failed; results in "
        f"{layout.root}",
        file=out,
    )
    return 1 if failed else 0


def _checkpointing_problem(
    every: int, backend: str, address: str | None, loaded: LoadedStudy
) -> str | None:
    if every < 1:
        return f"--checkpoint-every must be at least 1 step, got {every}"
    if backend == "ray" and address is not None:
        return (
            "--checkpoint-every writes each run's checkpoints into the results folder, which "
            "the workers of a Ray cluster at --address may not share (allowed: the local "
            "backend, or --backend ray without --address)"
        )
    if loaded.study.search is not None:
        return (
            "--checkpoint-every applies to grid studies; a search's trials train in memory "
            "(allowed: a study file without a search: block)"
        )
    return None


def set_aside_damaged(runs: Sequence[RunSpec], layout: ResultsLayout) -> list[str]:
    """Move every damaged finished run of ``runs``, and every damaged mid-run checkpoint,
    into ``damaged/`` (``ResultsLayout.set_aside``), so that its run trains again (from step
    0); returns a line about each. Only call it while holding the study's lock."""
    lines = []
    for run in runs:
        if layout.is_done(run.run_id):
            problem = layout.damage(run.run_id)
            if problem is not None:
                moved = layout.set_aside(run.run_id)
                lines.append(
                    f"run {run.run_id} is damaged: {problem}; its folder was moved to {moved}, "
                    "and the run trains again"
                )
        elif layout.has_partial(run.run_id):
            path = layout.partial_dir(run.run_id) / "checkpoint.pt"
            problem = layout.partial_damage(run.run_id)
            if problem is not None:
                moved = layout.set_aside(run.run_id, partial=True)
                lines.append(
                    f"warning: run {run.run_id}: its mid-run checkpoint {path} {problem}; its "
                    f"partial folder was moved to {moved}, and the run restarts from step 0"
                )
    return lines


def _start_afresh(layout: ResultsLayout, fresh: bool, out: TextIO) -> None:
    # --fresh: the previous results move aside (never deleted), and the study starts anew.
    if fresh:
        moved = fresh_root(layout.root)
        if moved is not None:
            print(f"--fresh: previous results moved to {moved}", file=out)


def execute_runs(
    loaded: LoadedStudy,
    runs: Sequence[RunSpec],
    layout: ResultsLayout,
    *,
    backend: str = "local",
    address: str | None = None,
    workers: int | None = None,
    population: str | int = "auto",
    checkpoint_every: int | None = None,
    progress: bool = True,
    out: TextIO | None = None,
) -> list[RunOutcome]:
    """Run every run without a done marker, alone or in populations (see ``run_study``);
    return the outcomes of those that failed. A run with a partial folder (a mid-run
    checkpoint) trains alone, resumed from it."""
    out = out or sys.stdout
    pending_runs = [run for run in runs if not layout.is_done(run.run_id)]
    already = len(runs) - len(pending_runs)
    head = (
        f"{loaded.study.name}: {len(runs)} runs, {already} already done, {len(pending_runs)} to run"
    )
    if not pending_runs:
        print(head, file=out, flush=True)
        return []
    # Only unfinished runs are grouped: a population killed midway reruns just its
    # unfinished members, in whatever populations they form now. A run with a checkpoint
    # saved midway goes on alone from it.
    partial = {run.run_id for run in pending_runs if layout.has_partial(run.run_id)}
    resumed = [[run] for run in pending_runs if run.run_id in partial]
    fresh_runs = [run for run in pending_runs if run.run_id not in partial]
    if backend == "local":
        planned = workers or default_workers()
        pending = resumed + plan_tasks(fresh_runs, population, planned)
        # A pool starts all of its workers at once; more workers than tasks would idle.
        pool: Backend = make_backend(backend, address, min(planned, len(pending)))
    else:
        pool = make_backend(backend, address, workers)
        pending = resumed + plan_tasks(fresh_runs, population, pool.workers)
    if checkpoint_every is not None and any(len(task) > 1 for task in pending):
        print(
            "--checkpoint-every: runs trained in populations are not checkpointed midway "
            "(--population off checkpoints every run)",
            file=out,
        )
    where = f"backend {backend}" + (f" at {address}" if address else "")
    print(
        f"{head} ({where}, {pool.workers} workers{_describe_tasks(pending)})",
        file=out,
        flush=True,
    )
    if resumed:
        print(f"{len(resumed)} run(s) resume from their mid-run checkpoints", file=out)
    return drive(
        pool,
        TaskQueue(pending),
        total=len(runs),
        already=already,
        desc=loaded.study.name,
        layout=layout,
        checkpoint_every=checkpoint_every,
        progress=progress,
        out=out,
    )


def _describe_tasks(tasks: Sequence[list[RunSpec]]) -> str:
    sizes = [len(task) for task in tasks if len(task) > 1]
    if not sizes:
        return ""
    alone = len(tasks) - len(sizes)
    noun = "population" if len(sizes) == 1 else "populations"
    text = f"; {len(sizes)} {noun} of {min(sizes)} to {max(sizes)} runs"
    if min(sizes) == max(sizes):
        text = f"; {len(sizes)} {noun} of {sizes[0]} runs"
    return text + (f", {alone} runs alone" if alone else "")


def _mention_earlier_runs(runs: Sequence[RunSpec], layout: ResultsLayout, out: TextIO) -> None:
    for line in describe_earlier_runs(runs, layout):
        print(line, file=out)


def describe_earlier_runs(runs: Sequence[RunSpec], layout: ResultsLayout) -> list[str]:
    """Lines about run folders that no planned run uses; such folders are never reused or deleted.

    A folder made for the same study entry as a planned run (the same config as the file gives
    it) but under another id is a run whose resolved settings changed since, e.g. a preset's
    default: it is named, with what changed where its done.json says, because its run goes
    again under the new id. Other folders belong to an earlier version of the study file.
    Neither kind is part of the analysis, which reads only the planned runs.
    """
    if not layout.runs.is_dir():
        return []
    planned = {run.run_id for run in runs}
    by_entry = {_entry(run.config): run for run in runs}
    changed: list[tuple[str, RunSpec]] = []
    unrelated = 0
    for directory in sorted(layout.runs.iterdir()):
        if not directory.is_dir() or directory.name in planned:
            continue
        config = layout.recorded_config(directory.name)
        match = by_entry.get(_entry(config)) if config is not None else None
        if match is None:
            unrelated += 1
        else:
            changed.append((directory.name, match))
    lines = []
    if changed:
        shown = [
            f"{old} (now {run.run_id}: {_what_changed(layout.recorded_identity(old), run)})"
            for old, run in changed[:_LISTED]
        ]
        if len(changed) > _LISTED:
            shown.append(f"and {len(changed) - _LISTED} more")
        runs_word = "run no longer matches" if len(changed) == 1 else "runs no longer match"
        lines.append(
            f"{len(changed)} earlier {runs_word} this study (their resolved settings changed) "
            f"and will not be reused: ids {', '.join(shown)}; the old folders stay in "
            f"{layout.runs}, out of the analysis, and these runs run again under the new ids"
        )
    if unrelated:
        lines.append(
            f"{unrelated} run folder(s) in {layout.runs} belong to an earlier version of "
            "the study; they are kept and left out of the analysis"
        )
    return lines


_LISTED = 10  # old ids named in full; a long list would bury the rest of the output


def _entry(config: dict[str, Any] | None) -> str:
    # A run as the study file states it (preset name, overrides as written), without the
    # settings that never change results and so never change ids.
    if not isinstance(config, dict):
        return ""
    entry = {key: value for key, value in config.items() if key not in EXECUTION_ONLY}
    overrides = entry.get("overrides")
    if isinstance(overrides, dict):
        entry["overrides"] = {k: v for k, v in overrides.items() if k not in EXECUTION_ONLY}
    return json.dumps(entry, sort_keys=True, default=str)


def _what_changed(old: dict[str, Any] | None, run: RunSpec) -> str:
    if old is None:
        return "written before results format 2, whose ids hashed unresolved settings"
    new = run.identity
    differences = []
    if old.get("results_format") != new["results_format"]:
        differences.append(f"results format {old.get('results_format')} -> {new['results_format']}")
    before, after = old.get("hyperparameters") or {}, new["hyperparameters"]
    for name in sorted(set(before) | set(after)):
        if before.get(name, "unset") != after.get(name, "unset"):
            differences.append(f"{name} {before.get(name, 'unset')} -> {after.get(name, 'unset')}")
    for name in sorted(set(old) | set(new)):
        if name not in ("hyperparameters", "results_format") and old.get(name) != new.get(name):
            differences.append(f"{name} {old.get(name)} -> {new.get(name)}")
    if not differences:
        return "its resolved settings differ"
    return "; ".join(differences[:3]) + ("; ..." if len(differences) > 3 else "")


def format_run_table(runs: Sequence[RunSpec], layout: ResultsLayout) -> str:
    """The expanded runs as a plain-text table, with each run's status in ``layout``."""
    rows = [("#", "run id", "env", "agent", "scalarizer", "seed", "steps", "status")]
    for number, run in enumerate(runs, start=1):
        if layout.is_done(run.run_id):
            status = "done" if layout.damage(run.run_id) is None else "damaged (runs again)"
        elif layout.error_of(run.run_id).is_file():
            status = "failed"
        else:
            status = "to run"
        rows.append(
            (
                str(number),
                run.run_id,
                run.env_label,
                run.agent,
                run.scalarizer_label,
                str(run.seed),
                str(run.config["steps"]),
                status,
            )
        )
    widths = [max(len(row[column]) for row in rows) for column in range(len(rows[0]))]
    lines = [
        "  ".join(cell.ljust(width) for cell, width in zip(row, widths, strict=True)).rstrip()
        for row in rows
    ]
    lines.insert(1, "  ".join("-" * width for width in widths))
    return "\n".join(lines)


def analyse_results(root: Path, out: TextIO, videos: bool = True) -> None:
    """Write summary.parquet, pareto.csv, indicators.csv, the figures, report.md and the
    explorer page (explorer.html; with ``videos``, each run's greedy episode in it)."""
    analysis = study_analysis.analyse(root)
    plot_results(root, analysis)
    page = explorer.write_explorer(root, analysis, videos=videos)
    print(
        f"analysis: {root / 'summary.parquet'}, {root / 'pareto.csv'}, "
        f"{root / 'figures'}/, {root / 'report.md'}, {page}",
        file=out,
    )
