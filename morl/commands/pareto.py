"""``morl pareto RESULTS``: a study's summary, fronts and indicators, written and printed."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from morl.commands.arguments import CommandError, add_results_command
from morl.io import DamagedFileError

if TYPE_CHECKING:
    from morl.study.analysis import Analysis


def register(subparsers: Any) -> None:
    """Add the ``pareto`` subcommand."""
    add_results_command(
        subparsers,
        "pareto",
        "summary, Pareto front and indicators of a study's results",
        "Write summary.parquet, pareto.csv and indicators.csv into a study's results folder "
        "and print the front and the indicators.",
        _print_analysis,
    )


def finished_analysis(results: str) -> Analysis:
    """``morl.study.analysis.analyse`` for a command: a results folder without a finished run,
    or with a damaged one, is a ``CommandError`` (one line, exit 2), and nothing is written."""
    # Imported here: the analysis reads checkpoints (torch), which `morl --help` need not load.
    from morl.study.analysis import UnfinishedStudyError, analyse, require_finished_runs

    try:
        require_finished_runs(results)
        return analyse(results)
    except (UnfinishedStudyError, DamagedFileError) as error:
        raise CommandError(str(error)) from None


def _print_analysis(results: str) -> int:
    import pandas as pd

    analysis = finished_analysis(results)
    with pd.option_context("display.width", 160, "display.max_columns", 20):
        print(f"Pareto front ({', '.join(analysis.objectives)}; maximised):")
        print(analysis.front.to_string(index=False))
        print("\nFront of configuration means (mean over seeds, t 95% half-widths):")
        print(analysis.means.to_string(index=False))
        print(
            f"\nIndicators of each seed's front over the seeds (hypervolume reference "
            f"{list(analysis.reference)}; mean, bootstrap 95% interval, IQM):"
        )
        print(analysis.seed_indicators.to_string(index=False))
        print("\nIndicators of all runs pooled:")
        print(analysis.indicators.to_string(index=False))
    failed = int((analysis.summary["status"] == "failed").sum())
    if failed:
        print(f"\n{failed} run(s) failed; see their error.json")
    return 0
