"""Where the repository's parts are, for the tests that read them (README, studies, the
benchmark and paper_figs scripts). A module of tests/, importable from every test folder since
tests/conftest.py puts tests/ on sys.path."""

from __future__ import annotations

from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
README = REPO / "README.md"
STUDIES = REPO / "studies"
BENCHMARKS = REPO / "benchmarks"
PAPER_FIGS = REPO / "paper_figs"
