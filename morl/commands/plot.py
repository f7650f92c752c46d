"""``morl plot RESULTS``: a study's figures, report.md and explorer.html."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from morl.commands.arguments import add_results_command
from morl.commands.pareto import finished_analysis


def register(subparsers: Any) -> None:
    """Add the ``plot`` subcommand."""
    add_results_command(
        subparsers,
        "plot",
        "figures, report.md and explorer.html of a study's results",
        "Draw learning curves, the Pareto front, objective pairs and final returns into "
        "RESULTS/figures/, and write RESULTS/report.md and the interactive RESULTS/explorer.html "
        "(morl explore RESULTS opens it).",
        _print_plots,
    )


def _print_plots(results: str) -> int:
    # Imported here: matplotlib, torch and gymnasium, which `morl --help` need not load.
    from morl.explorer import write_explorer
    from morl.study.report import plot_results

    analysis = finished_analysis(results)
    written = plot_results(results, analysis)
    # The explorer page too (each run's animation is recorded once, kept in its folder); the
    # lines printed stay the figures and report.md, which scripts read.
    write_explorer(results, analysis)
    for path in written:
        print(path)
    print(Path(results) / "report.md")
    return 0
