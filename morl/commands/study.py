"""``morl study FILE``: validate a study file, run what is not done yet, analyse it."""

from __future__ import annotations

import argparse
import os
import sys
from typing import Any

from morl import limits

MAX_WORKERS = 4096
"""The most tasks a study runs at once (--workers)."""


def register(subparsers: Any) -> None:
    """Add the ``study`` subcommand."""
    parser = subparsers.add_parser(
        "study",
        help="run a study file: validate, run every run (resuming), then analyse",
        description="Validate a study file, run each of its runs that is not done yet, then write "
        "summary.parquet, pareto.csv, figures, report.md and explorer.html into "
        "<output>/<name>/.",
    )
    parser.add_argument("file", help="the study's YAML file")
    parser.add_argument("--dry-run", action="store_true", help="print the runs; run nothing")
    parser.add_argument(
        "--fresh",
        action="store_true",
        help="start over: move existing results aside to <name>.<time> (nothing is deleted)",
    )
    parser.add_argument(
        "--backend",
        choices=("local", "ray"),
        default="local",
        help="local process pool (default) or Ray tasks",
    )
    parser.add_argument(
        "--address",
        default=None,
        help="Ray cluster address; without it a local Ray instance starts",
    )
    parser.add_argument(
        "--workers",
        type=int,
        default=None,
        help="tasks (runs or populations) at once (default: one per core)",
    )
    parser.add_argument(
        "--population",
        default="auto",
        metavar="auto|off|K",
        help="train runs that differ only in scalarizer and seed together, their networks "
        "batched: auto (default) sizes populations for the machine, off trains every run "
        "alone, K caps a population at K runs",
    )
    parser.add_argument(
        "--checkpoint-every",
        type=int,
        default=None,
        metavar="STEPS",
        help="each run trained alone saves a checkpoint (with its replay) every STEPS steps "
        "in <output>/<name>/partial/<id>/, so that a study killed midway resumes its runs "
        "from there, not from step 0 (a resumed run goes on from fresh env resets, so it is "
        "not bit-identical to an uninterrupted one; its run.json says where it resumed)",
    )
    parser.add_argument(
        "--no-analysis",
        action="store_true",
        help="skip the Pareto analysis and figures after the runs",
    )
    parser.add_argument(
        "--no-videos",
        action="store_true",
        help="leave the runs' greedy-episode animations out of the explorer page "
        "(explorer.html), which the analysis then writes in less time and space",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument(
        "--max-runs",
        default=None,
        metavar="N",
        help=f"the most runs the study may make, also the most seeds and weight vectors per "
        f"sweep, and a hundredth of the file's bytes (default: {limits.RUNS.variable} or "
        f"{limits.RUNS.default:,})",
    )
    parser.set_defaults(func=_study_command)


def _study_command(args: argparse.Namespace) -> int:
    from morl.study.layout import StudyLockedError
    from morl.study.runner import run_study

    if args.address is not None and args.backend != "ray":
        print("morl study: --address needs --backend ray", file=sys.stderr)
        return 2
    if args.workers is not None and args.workers < 1:
        print(f"morl study: --workers must be at least 1, got {args.workers}", file=sys.stderr)
        return 2
    if args.workers is not None and args.workers > MAX_WORKERS:
        # Each worker is a process (or a Ray task slot); the pool would fail to size itself.
        print(
            f"morl study: --workers {args.workers} is not allowed (allowed: 1 to "
            f"{MAX_WORKERS} tasks at once)",
            file=sys.stderr,
        )
        return 2
    if args.max_runs is not None:
        try:
            max_runs = limits.parse_count(args.max_runs)
        except ValueError:
            max_runs = 0
        if not 1 <= max_runs <= limits.CEILING:
            print(
                f"morl study: --max-runs {args.max_runs} is not allowed (allowed: a whole number "
                f"from 1 to {limits.CEILING:,})",
                file=sys.stderr,
            )
            return 2
        # Through the variable, so that everything this command runs reads the same limit:
        # the analysis re-reads the study file, and pool workers inherit the environment.
        os.environ[limits.RUNS.variable] = str(max_runs)
    from morl.study.populations import parse_population

    try:
        population = parse_population(args.population)
    except ValueError as error:
        print(f"morl study: {error}", file=sys.stderr)
        return 2
    try:
        return run_study(
            args.file,
            backend=args.backend,
            address=args.address,
            workers=args.workers,
            population=population,
            checkpoint_every=args.checkpoint_every,
            fresh=args.fresh,
            dry_run=args.dry_run,
            analyse=not args.no_analysis,
            progress=not args.no_progress,
            videos=not args.no_videos,
        )
    except StudyLockedError as error:
        print(f"morl study: {error}", file=sys.stderr)
        return 2
