"""What the paper_figs scripts share: the budget (published or quick), writing and running a
study file through ``morl.study.runner.run_study``, reading its runs' logs, and the figures'
plotting backend.

Every script takes ``--quick`` (fewer seeds and steps, labelled as such in its figures and in
REPORT.md) and writes ``paper_figs/out/<name>*.png`` and ``paper_figs/out/<name>.json``, the
numbers that ``paper_figs/report.py`` sets beside the published ones.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import shutil
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from morl.runs import CHECKPOINT, RUN_FILES

HERE = Path(__file__).resolve().parent
OUT = HERE / "out"
RESULTS = OUT / "results"  # the studies' results folders
# The small files of every run at the published budget, kept in git so that REPORT.md's
# numbers can be recomputed (tests/reproductions/test_paper_report.py): no checkpoints, no replay.
KEPT = OUT / "kept"
KEPT_FILES = tuple(name for name in RUN_FILES if name != CHECKPOINT)
SUMMARY = "summary.parquet"


@dataclass(frozen=True)
class Budget:
    """Seeds and steps of one reproduction; ``quick`` marks a reduced one."""

    seeds: tuple[int, ...]
    steps: int
    quick: bool
    finished_only: bool = False  # train nothing: report the runs finished so far

    @property
    def suffix(self) -> str:
        """What the names of a quick run's studies and outputs end with."""
        return "-quick" if self.quick else ""

    @property
    def label(self) -> str:
        """How figures and the report name the budget."""
        kind = "QUICK (reduced budget)" if self.quick else "published budget"
        label = f"{kind}: {len(self.seeds)} seeds x {self.steps:,} steps"
        return label + (", the runs finished so far" if self.finished_only else "")


def parse_budget(
    description: str,
    full: Budget,
    quick: Budget,
    argv: list[str] | None = None,
    offer_finished_only: bool = False,
) -> Budget:
    """``--quick`` picks ``quick``, else ``full``; with ``offer_finished_only``, the script
    also takes ``--finished-only`` (for studies longer than one sitting)."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--quick", action="store_true", help=quick.label)
    if offer_finished_only:
        parser.add_argument(
            "--finished-only",
            action="store_true",
            help="train nothing: the table and figure from the runs finished so far "
            "(REPORT.md still lists the script as not run to the end)",
        )
    args = parser.parse_args(argv)
    budget = quick if args.quick else full
    if getattr(args, "finished_only", False):
        budget = dataclasses.replace(budget, finished_only=True)
    return budget


def pyplot() -> Any:
    """matplotlib's pyplot on the file-only Agg backend (the scripts run headless)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


LINEAR_SINGLE = ({"name": "linear", "params": {"weights": [1]}},)  # a one-objective env's reward


def study_file(
    script: str,
    name: str,
    budget: Budget,
    envs: list[dict[str, Any]],
    agents: list[dict[str, Any]],
    *,
    scalarizers: tuple[dict[str, Any], ...] = LINEAR_SINGLE,
    steps: int | None = None,
    evaluation_every: int | None = None,
    pareto: dict[str, Any] | None = None,
) -> str:
    """A study file (YAML text) of one reproduction: the script and budget in its first line,
    ``budget``'s seeds, ``steps`` (the budget's by default), and 10 greedy evaluation
    episodes every ``evaluation_every`` steps (a tenth of the run by default)."""
    import yaml

    steps = budget.steps if steps is None else steps
    study = {
        "name": name,
        "output": str(RESULTS),
        "envs": envs,
        "agents": agents,
        "scalarizers": list(scalarizers),
        "seeds": list(budget.seeds),
        "steps": steps,
        "evaluation": {
            "every": steps // 10 if evaluation_every is None else evaluation_every,
            "episodes": 10,
        },
        "pareto": pareto or {"reference": [-1000]},
    }
    body = yaml.safe_dump(study, sort_keys=False, default_flow_style=None, width=100)
    return f"# paper_figs/{script} ({budget.label})\n{body}"


def run_study_text(name: str, text: str, checkpoint_every: int | None = None) -> tuple[Path, float]:
    """Write the study ``text`` as ``out/studies/<name>.yaml`` and run it (resuming what is
    already done; ``checkpoint_every``: mid-run checkpoints, so that a killed run goes on from
    its last one); returns its results folder and the wall seconds of this call."""
    from morl.study.runner import run_study

    path = write_study_text(name, text)
    start = time.perf_counter()
    status = run_study(path, progress=True, analyse=True, checkpoint_every=checkpoint_every)
    if status != 0:
        raise SystemExit(f"study {path} ended with status {status}; see its results folder")
    return RESULTS / name, time.perf_counter() - start


def finished_so_far(name: str, text: str) -> Path:
    """The results folder of study ``name`` (file ``text``), its summary re-read from the runs
    finished so far (``morl pareto``'s analysis), for ``--finished-only``; nothing is trained.
    In a fresh clone, which holds only the finished runs, the study's resolved copy is written
    first."""
    from morl.study.analysis import analyse
    from morl.study.layout import ResultsLayout
    from morl.study.validate import load_study

    layout = ResultsLayout(RESULTS / name)
    if not layout.runs.is_dir():
        raise SystemExit(
            f"--finished-only: {layout.root} holds no runs yet; run the script without it first"
        )
    if not layout.study_file.is_file():
        layout.write_study(load_study(write_study_text(name, text)).resolved())
    analyse(layout.root)
    return layout.root


def write_study_text(name: str, text: str) -> Path:
    """Write the study ``text`` as ``out/studies/<name>.yaml``; returns its path."""
    studies = OUT / "studies"
    studies.mkdir(parents=True, exist_ok=True)
    path = studies / f"{name}.yaml"
    path.write_text(text)
    return path


def keep_runs(roots: Iterable[Path]) -> None:
    """Copy each study's finished runs' small files (``KEPT_FILES``) and its summary into
    ``out/kept/<study>/``, replacing what was kept of it before. Each file is checked against
    the sha256 its run recorded first, so nothing damaged is kept."""
    from morl.study.layout import ResultsLayout

    for root in roots:
        layout = ResultsLayout(root)
        target = KEPT / root.name
        staging = KEPT / f".{root.name}.new"
        shutil.rmtree(staging, ignore_errors=True)
        for run_id in finished_runs(root)["run_id"]:
            problem = layout.damage(run_id, checkpoint=False)
            if problem is not None:
                raise SystemExit(f"{layout.run_dir(run_id)}: {problem}; not kept")
            (staging / "runs" / run_id).mkdir(parents=True)
            for name in KEPT_FILES:
                source = layout.run_dir(run_id) / name
                if source.is_file():
                    shutil.copy2(source, staging / "runs" / run_id / name)
        shutil.copy2(root / SUMMARY, staging / SUMMARY)
        shutil.rmtree(target, ignore_errors=True)
        staging.rename(target)


def kept(study: str) -> Path:
    """The kept copy of study ``study``'s run files (a results folder to read, not to train)."""
    return KEPT / study


def finished_runs(root: Path) -> pd.DataFrame:
    """The study's summary rows of finished runs."""
    summary = pd.read_parquet(root / SUMMARY)
    return summary[summary["status"] == "done"].reset_index(drop=True)


def run_log(root: Path, run_id: str, name: str) -> pd.DataFrame:
    """A run's ``episodes.csv``, ``metrics.csv`` or ``evaluations.csv``."""
    return pd.read_csv(root / "runs" / run_id / f"{name}.csv")


def final_evaluation(root: Path, run_id: str) -> dict[str, Any]:
    """A run's ``final_evaluation.json``."""
    return json.loads((root / "runs" / run_id / "final_evaluation.json").read_text())


def evaluation_curves(root: Path, run_ids: Any, column: str = "return_reward") -> pd.DataFrame:
    """The runs' greedy evaluation curves: the mean of ``column`` over each evaluation's
    episodes, one column per run, indexed by step."""
    curves = [
        run_log(root, run_id, "evaluations").groupby("step")[column].mean().rename(run_id)
        for run_id in run_ids
    ]
    return pd.concat(curves, axis=1)


def final_mean(root: Path, run_id: str, objective: int = 0) -> float:
    """The mean return of one objective in a run's final evaluation."""
    return float(final_evaluation(root, run_id)["mean"][objective])


def last_episodes(root: Path, run_id: str, column: str, count: int) -> np.ndarray:
    """``column`` of a run's last ``count`` training episodes."""
    return run_log(root, run_id, "episodes")[column].to_numpy()[-count:]


def training_panel(
    axis: Any,
    root: Path,
    run_ids: Any,
    steps: int,
    window: int,
    color: str,
    label: str,
    column: str = "return_reward",
) -> None:
    """Draw runs as published training returns are reported: the running mean of ``window``
    training episodes on a common step grid (median of the runs in a min-max band), with the
    greedy evaluations' median dashed beside it."""
    grid = np.linspace(0, steps, 201)
    training = np.stack(
        [
            np.interp(grid, log["step"], running_mean(log[column], window))
            for log in (run_log(root, run_id, "episodes") for run_id in run_ids)
        ]
    )
    axis.plot(grid, np.median(training, axis=0), color=color, label=f"{label}: training")
    axis.fill_between(grid, training.min(axis=0), training.max(axis=0), color=color, alpha=0.2)
    table = evaluation_curves(root, run_ids, column)
    axis.plot(
        table.index,
        table.median(axis=1),
        color=color,
        linestyle="--",
        linewidth=0.9,
        label=f"{label}: greedy evaluation",
    )


def banded(
    axis: Any,
    curves: list[np.ndarray],
    color: str,
    label: str,
    raws: Sequence[np.ndarray] = (),
    first: int = 0,
) -> None:
    """The seeds' curves as a median line in a min-max band, over their common length, with
    the ``raws`` (the values the curves average) faint beneath; x counts from ``first``."""
    for raw in raws:
        axis.plot(first + np.arange(len(raw)), raw, color=color, alpha=0.12, linewidth=0.5)
    length = min(len(curve) for curve in curves)
    stacked = np.stack([curve[:length] for curve in curves])
    x = first + np.arange(length)
    axis.plot(x, np.median(stacked, axis=0), color=color, label=label)
    axis.fill_between(x, stacked.min(axis=0), stacked.max(axis=0), color=color, alpha=0.25)


def running_mean(values: np.ndarray, window: int) -> np.ndarray:
    """The mean of the last ``window`` values at each index (of fewer at the start)."""
    array = np.asarray(values, dtype=np.float64)
    cumulative = np.concatenate([[0.0], np.cumsum(array)])
    end = np.arange(1, len(array) + 1)
    begin = np.maximum(0, end - window)
    return (cumulative[end] - cumulative[begin]) / (end - begin)


def median_spread(values: list[float]) -> dict[str, float]:
    """Median, min and max over seeds."""
    array = np.asarray(values, dtype=np.float64)
    return {
        "median": float(np.median(array)),
        "min": float(array.min()),
        "max": float(array.max()),
        "seeds": len(array),
    }


def run_wall_seconds(runs: pd.DataFrame) -> dict[str, float]:
    """Median, min and max over ``runs`` (summary rows) of each run's own training clock, from
    its run.json; the members of a population share the population's clock, so each reports
    the time the population took."""
    return median_spread(list(runs["wall_seconds"]))


def write_numbers(name: str, numbers: dict[str, Any]) -> Path:
    """``out/<name>.json``, for the report."""
    OUT.mkdir(parents=True, exist_ok=True)
    path = OUT / f"{name}.json"
    path.write_text(json.dumps(numbers, indent=1, default=float) + "\n")
    return path
