"""paper_figs/REPORT.md recomputed from the run files kept in git (paper_figs/out/kept/): every
number each script wrote for the published budgets, and the report's whole text, come out the
same from those files alone. Only each script's own wall clock (its last call's) is taken from
its numbers file, since no run file records it."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

PAPER_FIGS = Path(__file__).resolve().parents[1] / "paper_figs"
sys.path.insert(0, str(PAPER_FIGS))

import cleanrl  # noqa: E402  (paper_figs is a folder of scripts, not a package)
import cleanrl_ddpg  # noqa: E402
import common  # noqa: E402
import course_report  # noqa: E402
import report  # noqa: E402
import settings  # noqa: E402
import thesis  # noqa: E402
import tutorial  # noqa: E402

SCRIPTS = {
    "thesis": thesis,
    "tutorial": tutorial,
    "course_report": course_report,
    "cleanrl": cleanrl,
    "cleanrl_ddpg": cleanrl_ddpg,
}


def plain(value):
    """``value`` as the numbers files hold it (JSON, floats for numpy scalars)."""
    return json.loads(json.dumps(value, default=float))


@pytest.fixture(scope="module")
def recomputed() -> dict[str, dict]:
    written = report.load_numbers()
    numbers = {}
    for name, script in SCRIPTS.items():
        values = plain(script.report_numbers(common.kept))
        values["wall_seconds"] = written[name]["wall_seconds"]  # the script call's own clock
        numbers[name] = values
    return numbers


@pytest.mark.parametrize("name", SCRIPTS)
def test_each_scripts_numbers_come_from_the_kept_run_files(name, recomputed):
    written = report.load_numbers()[name]
    assert recomputed[name] == written


def test_the_whole_report_is_recomputed_from_the_kept_run_files(recomputed):
    text = report.render(recomputed, report.load_context())
    assert text == (PAPER_FIGS / "REPORT.md").read_text()


def test_kept_runs_are_the_published_budgets_and_hold_no_checkpoints():
    for study in common.KEPT.iterdir():
        assert not study.name.endswith("-quick"), study
        for run in (study / "runs").iterdir():
            names = {path.name for path in run.iterdir()}
            assert names <= set(common.KEPT_FILES), (run, names - set(common.KEPT_FILES))
            assert {"run.json", "episodes.csv", "final_evaluation.json"} <= names


# The course report's rows are course_report.SETTINGS, held to the seed by
# tests/test_course_report_settings.py.
ROWS = [*settings.THESIS, *settings.TUTORIAL, *settings.CLEANRL]


@pytest.mark.parametrize("row", ROWS, ids=lambda row: row.name)
def test_a_setting_without_a_noted_difference_is_the_seed_documents(row):
    if not row.differs:
        assert row.matches(), f"{row.name}: ours {row.ours()!r}, published {row.published!r}"
    else:
        assert row.differs.strip()  # a difference says how and why
