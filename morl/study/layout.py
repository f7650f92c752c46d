"""The results folder of a study, and the rules that keep it consistent.

::

    results/<study>/
        study.yaml            the resolved study (every default filled in)
        runs/<id>/            config.json, episodes.csv, evaluations.csv, final_evaluation.json,
                              checkpoint.pt, then done.json last; or error.json for a failed run
        partial/<id>/         a run in progress with mid-run checkpoints (morl study
                              --checkpoint-every): a morl train --out folder, resumed from its
                              checkpoint after a kill and deleted once runs/<id>/ is written
        summary.parquet, pareto.csv, indicators.csv, figures/*.png, report.md

A run counts as finished only when ``done.json`` exists, and it is written after every other file
of the run, each of them atomically. A run killed midway therefore never looks finished.
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import os
import shutil
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import yaml

from morl.io import atomic_write_json, atomic_write_text

DONE_MARKER = "done.json"
ERROR_RECORD = "error.json"
RUN_FILES = (
    "config.json",
    "episodes.csv",
    "evaluations.csv",
    "final_evaluation.json",
    "checkpoint.pt",
)
"""The files every finished run has (``RunResult.save`` may write more; done.json hashes all)."""


class ResultsLayout:
    """Paths inside one study's results folder."""

    def __init__(self, root: str | Path):
        self.root = Path(root)

    @property
    def study_file(self) -> Path:
        """The resolved copy of the study file."""
        return self.root / "study.yaml"

    @property
    def runs(self) -> Path:
        """The folder of all runs."""
        return self.root / "runs"

    def run_dir(self, run_id: str) -> Path:
        """The folder of one run."""
        return self.runs / run_id

    def partial_dir(self, run_id: str) -> Path:
        """Where a run with mid-run checkpoints trains until it is recorded in ``run_dir``."""
        return self.root / "partial" / run_id

    def has_partial(self, run_id: str) -> bool:
        """Whether a run in progress left a mid-run checkpoint to resume from."""
        return (self.partial_dir(run_id) / "checkpoint.pt").is_file()

    def remove_partial(self, run_id: str) -> None:
        """Delete a recorded run's partial folder (its checkpoint holds the replay: large)."""
        folder = self.partial_dir(run_id)
        if folder.is_dir():
            shutil.rmtree(folder)
        parent = folder.parent
        if parent.is_dir() and not any(parent.iterdir()):
            parent.rmdir()

    def is_done(self, run_id: str) -> bool:
        """Whether the run finished and all of its files were written."""
        return (self.run_dir(run_id) / DONE_MARKER).is_file()

    def error_of(self, run_id: str) -> Path:
        """Where a failed run's error is recorded."""
        return self.run_dir(run_id) / ERROR_RECORD

    @property
    def figures(self) -> Path:
        """The folder of the PNG figures."""
        return self.root / "figures"

    @property
    def summary(self) -> Path:
        """One row per run (and per env's random-policy reference)."""
        return self.root / "summary.parquet"

    @property
    def pareto(self) -> Path:
        """The non-dominated runs, per agent and overall."""
        return self.root / "pareto.csv"

    @property
    def indicators(self) -> Path:
        """Hypervolume, expected utility and cardinality, per agent and overall."""
        return self.root / "indicators.csv"

    @property
    def report(self) -> Path:
        """The markdown report with the figures and the indicator table."""
        return self.root / "report.md"

    def write_study(self, resolved: dict[str, Any]) -> None:
        """Write the resolved study atomically."""
        header = "# The resolved study: the file as run, with every default filled in.\n"
        atomic_write_text(self.study_file, header + yaml.safe_dump(resolved, sort_keys=False))

    def remove_debris(self) -> list[Path]:
        """Delete temporary files that a killed driver left mid-write; returns what it removed.

        Only call it while holding :meth:`lock`: then no write is in progress, and every
        ``.<name>...tmp`` file is an abandoned one. Finished files are never touched.
        """
        if not self.root.is_dir():
            return []
        debris = [
            path for path in self.root.rglob(".*") if path.is_file() and ".tmp" in path.name[1:]
        ]
        for path in debris:
            path.unlink()
        return debris

    def recorded_config(self, run_id: str) -> dict[str, Any] | None:
        """The TrainConfig dict a run folder was made for (config.json, else error.json's)."""
        directory = self.run_dir(run_id)
        for name, key in (("config.json", None), (ERROR_RECORD, "config")):
            try:
                data = json.loads((directory / name).read_text())
            except (OSError, ValueError):
                continue
            if key is not None:
                data = data.get(key) if isinstance(data, dict) else None
            if isinstance(data, dict):
                return data
        return None

    def recorded_identity(self, run_id: str) -> dict[str, Any] | None:
        """The run identity a finished run's done.json holds (None before results format 2)."""
        try:
            marker = json.loads((self.run_dir(run_id) / DONE_MARKER).read_text())
        except (OSError, ValueError):
            return None
        identity = marker.get("identity") if isinstance(marker, dict) else None
        return identity if isinstance(identity, dict) else None

    def record_success(
        self, run_id: str, result: Any, identity: dict[str, Any] | None = None
    ) -> None:
        """Write a finished run: its files through RunResult.save, then the done marker last.

        ``identity`` (what the run id hashes) goes into done.json, so that a later version of
        the study can say which resolved settings of an old run changed.
        """
        directory = self.run_dir(run_id)
        result.save(directory)
        self.error_of(run_id).unlink(missing_ok=True)
        missing = [name for name in RUN_FILES if not (directory / name).is_file()]
        if missing:
            raise RuntimeError(f"run {run_id} was saved without {', '.join(missing)}")
        digests = {
            path.name: _sha256(path)
            for path in sorted(directory.iterdir())
            if path.is_file() and not path.name.startswith(".") and path.name != DONE_MARKER
        }
        atomic_write_json(
            directory / DONE_MARKER,
            {
                "run_id": run_id,
                "finished_at": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                "wall_seconds": float(result.wall_seconds),
                "sha256": digests,
                **({} if identity is None else {"identity": identity}),
            },
        )

    def record_failure(self, run_id: str, error: str, trace: str, config: dict[str, Any]) -> None:
        """Record a failed run with its error; a later run of the study tries it again."""
        atomic_write_json(
            self.error_of(run_id),
            {
                "run_id": run_id,
                "failed_at": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                "error": error,
                "traceback": trace,
                "config": config,
            },
        )

    @contextmanager
    def lock(self) -> Iterator[None]:
        """Hold the study's lock, so that two drivers never write one study at once.

        The lock file sits beside the folder (``.<name>.lock``), so that ``--fresh`` can move
        the folder aside while holding it.
        """
        self.root.parent.mkdir(parents=True, exist_ok=True)
        handle = open(self.root.parent / f".{self.root.name}.lock", "w")  # held for the block
        try:
            try:
                fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                raise RuntimeError(
                    f"another `morl study` is writing {self.root}; wait for it to finish"
                ) from None
            handle.write(f"{os.getpid()}\n")
            handle.flush()
            yield
        finally:
            handle.close()


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def fresh_root(root: Path) -> Path | None:
    """Move an existing results folder aside (``<name>.<UTC time>``) so a study starts over.

    Returns where the old results went, or None when there were none. Nothing is deleted.
    """
    if not root.exists():
        return None
    stamp = time.strftime("%Y%m%dT%H%M%SZ", time.gmtime())
    target = root.with_name(f"{root.name}.{stamp}")
    suffix = 1
    while target.exists():
        suffix += 1
        target = root.with_name(f"{root.name}.{stamp}-{suffix}")
    root.rename(target)
    return target
