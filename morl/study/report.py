"""A study's figures and ``report.md`` (``morl plot RESULTS``, and ``morl study`` after its
analysis): :func:`plot_results` draws every figure of :mod:`morl.plots` from the analysis's
tables and the runs' logs, and writes the report beside them."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from morl.fronts import RANDOM_AGENT, env_column, mean_column
from morl.io import atomic_write_text
from morl.plots import (
    CURVE_BINS,
    plot_attainment,
    plot_final_returns,
    plot_front_of_means,
    plot_learning_curves,
    plot_objective_pairs,
    plot_pareto_front,
)
from morl.policy_front import POLICY
from morl.study.analysis import Analysis, analyse
from morl.study.layout import ResultsLayout

if TYPE_CHECKING:
    import pandas as pd


def learning_curve_frame(
    root: str | Path, summary: pd.DataFrame, metrics: Sequence[str]
) -> pd.DataFrame:
    """Long-form learning curves of a study's finished runs, for :func:`plot_learning_curves`.

    Uses the greedy evaluations; a run evaluated only at its end falls back to its training
    episodes, averaged in :data:`CURVE_BINS` bins of steps. ``metrics`` are ``utility`` and
    objective names.
    """
    import pandas as pd

    layout = ResultsLayout(root)
    parts = []
    for _, run in summary[summary["status"] == "done"].iterrows():
        directory = layout.run_dir(run["run_id"])
        log = pd.read_csv(directory / "evaluations.csv")
        if log["step"].nunique() < 2:
            log = pd.read_csv(directory / "episodes.csv")
            edges = np.linspace(0, max(float(run["steps"]), 1.0), CURVE_BINS + 1)
            log["step"] = edges[
                np.clip(np.searchsorted(edges, log["step"], side="left"), 1, CURVE_BINS)
            ]
        columns = {m: ("utility" if m == "utility" else f"return_{m}") for m in metrics}
        present = {m: c for m, c in columns.items() if c in log.columns}
        per_step = log.groupby("step", as_index=False)[list(present.values())].mean()
        long = per_step.melt(id_vars="step", var_name="column", value_name="value")
        long["metric"] = long["column"].map({c: m for m, c in present.items()})
        long["agent"], long["scalarizer"], long["seed"] = (
            run["agent"],
            run["scalarizer"],
            run["seed"],
        )
        long[env_column(summary)] = run[env_column(summary)]
        parts.append(long.drop(columns="column"))
    if not parts:
        return pd.DataFrame(columns=["step", "value", "metric", "agent", "scalarizer", "seed"])
    return pd.concat(parts, ignore_index=True)


def markdown_table(frame: pd.DataFrame, digits: int = 4) -> str:
    """A pipe table of ``frame`` with numbers to ``digits`` significant digits."""

    def cell(value: Any) -> str:
        if isinstance(value, float | np.floating):
            return "" if math.isnan(value) else f"{value:.{digits}g}"
        return str(value).replace("|", "\\|")

    header = "| " + " | ".join(map(str, frame.columns)) + " |"
    rule = "|" + "|".join(" --- " for _ in frame.columns) + "|"
    body = ["| " + " | ".join(cell(v) for v in row) + " |" for row in frame.itertuples(index=False)]
    return "\n".join([header, rule, *body])


def plot_results(root: str | Path, analysis: Analysis | None = None) -> list[Path]:
    """Draw every figure of a study's results into ``figures/`` and write ``report.md``."""
    analysis = analysis or analyse(root)
    root = Path(root)
    figures = root / "figures"
    summary, objectives = analysis.summary, analysis.objectives
    # Fronts are drawn over the analysis's points (a multi-policy run gives one per weight).
    points = analysis.points if analysis.points is not None else summary
    written = []
    done = summary[summary["status"] == "done"]
    if len(done):
        curves = learning_curve_frame(root, summary, ["utility", *analysis.all_objectives])
        written.append(plot_learning_curves(curves, figures / "learning_curves.png"))
        if len(objectives) >= 2:
            written.append(
                plot_pareto_front(
                    points,
                    analysis.front,
                    objectives[0],
                    objectives[1],
                    figures / "pareto_front.png",
                    analysis.reference[:2],
                )
            )
            if analysis.means is not None and len(analysis.means):
                written.append(
                    plot_front_of_means(
                        analysis.means,
                        objectives[0],
                        objectives[1],
                        figures / "front_of_means.png",
                        analysis.reference[:2],
                    )
                )
            written.append(
                plot_attainment(
                    points,
                    objectives[0],
                    objectives[1],
                    figures / "attainment.png",
                    analysis.reference[:2],
                )
            )
        written.append(
            plot_objective_pairs(summary, analysis.all_objectives, figures / "objective_pairs.png")
        )
        written.append(
            plot_final_returns(summary, analysis.all_objectives, figures / "final_returns.png")
        )
    atomic_write_text(root / "report.md", _report(analysis, written))
    return written


_TITLES = {
    "learning_curves": "Learning curves",
    "pareto_front": "Pareto front",
    "front_of_means": "Front of configuration means",
    "attainment": "Attainment surfaces over seeds",
    "objective_pairs": "All objectives, pairwise",
    "final_returns": "Final returns per scalarizer",
}


def _report(analysis: Analysis, figures: list[Path]) -> str:
    summary = analysis.summary
    name = analysis.root.name
    runs = summary[summary["agent"] != RANDOM_AGENT]
    counts = runs["status"].value_counts().to_dict()
    lines = [
        f"# Study `{name}`",
        "",
        f"{len(runs)} runs: " + ", ".join(f"{n} {s}" for s, n in sorted(counts.items())) + ".",
        f"Pareto objectives: {', '.join(analysis.objectives)} (maximised); hypervolume "
        f"reference point {list(analysis.reference)}.",
        *_discount_note(summary),
        *_policy_note(analysis),
        *_normalisation_note(analysis),
        "",
        *_seed_sections(analysis),
        "## Indicators of all runs pooled",
        "",
        "Every seed's run in one set: a lucky seed can carry a configuration, and the "
        "hypervolume grows with the number of seeds. The seed-aware tables above do not.",
        "",
        markdown_table(analysis.indicators) if len(analysis.indicators) else "No finished runs.",
        "",
        *_reference_warning(analysis),
        *_policy_fronts_section(analysis),
        "## Pareto front",
        "",
        markdown_table(analysis.front) if len(analysis.front) else "No finished runs.",
        "",
    ]
    for path in figures:
        lines += [
            f"## {_TITLES[path.stem]}",
            "",
            f"![{_TITLES[path.stem]}](figures/{path.name})",
            "",
        ]
    columns = [
        "run_id",
        "status",
        env_column(summary),
        "agent",
        "scalarizer",
        "seed",
        *[mean_column(o) for o in analysis.all_objectives if mean_column(o) in summary],
        "utility_mean",
        *(
            ["gymnasium_score_mean"]
            if "gymnasium_score_mean" in summary and summary["gymnasium_score_mean"].notna().any()
            else []
        ),
        "solved_step",
        "wall_seconds",
    ]
    lines += _evaluation_cost_section(analysis)
    lines += ["## Runs", "", markdown_table(summary[columns]), ""]
    failed = summary[summary["status"] == "failed"]
    if len(failed):
        lines += ["## Failed runs", "", markdown_table(failed[["run_id", "error"]]), ""]
    return "\n".join(lines)


def _evaluation_cost_section(analysis: Analysis) -> list[str]:
    """What the study's greedy evaluations cost, from the finished runs' evaluations.csv: their
    episodes and env steps against the runs' training steps."""
    import pandas as pd

    summary = analysis.summary
    runs = summary[(summary["status"] == "done") & (summary["agent"] != RANDOM_AGENT)]
    if not len(runs):
        return []
    layout = ResultsLayout(analysis.root)
    episodes = greedy_steps = training_steps = 0
    unmeasured = 0
    for _, run in runs.iterrows():
        path = layout.run_dir(run["run_id"]) / "evaluations.csv"
        log = pd.read_csv(path) if path.exists() else None
        if log is None or "length" not in log.columns or log["length"].isna().any():
            unmeasured += 1  # written before evaluations recorded their episodes' lengths
            continue
        episodes += len(log)
        greedy_steps += int(log["length"].sum())
        training_steps += int(run["steps"])
    if not training_steps:
        return []
    schedules = sorted(
        {(int(r["eval_every"]), int(r["eval_episodes"])) for _, r in runs.iterrows()}
    )
    settings = "; ".join(
        f"{n} episodes every {every:,} steps and at the end"
        if every
        else f"{n} episodes at the end"
        for every, n in schedules
    )
    lines = [
        "## What the evaluations cost",
        "",
        f"The greedy evaluations ({settings}) played {episodes:,} episodes, {greedy_steps:,} "
        f"env steps in all, against the runs' {training_steps:,} training steps: "
        f"{greedy_steps / training_steps:.2f} env steps of evaluation per training step.",
    ]
    if unmeasured:
        lines.append(
            f"{unmeasured} run(s) recorded no episode lengths (written by an earlier version) "
            "and are not counted."
        )
    return [*lines, ""]


def _normalisation_note(analysis: Analysis) -> list[str]:
    # Which bounds the indicators were computed on, as normalisation.json stores them.
    if not analysis.normalisation:
        return []
    lines = []
    for env, scale in analysis.normalisation.items():
        bounds = ", ".join(
            f"{name} [{low:g}, {high:g}]"
            for name, low, high in zip(
                scale["objectives"], scale["low"], scale["high"], strict=True
            )
        )
        reference = ", ".join(f"{value:.4g}" for value in scale["reference_normalised"])
        lines.append(
            f"Indicators of {env} are normalised: each objective's return is scaled to [0, 1] "
            f"by {scale['source']} ({bounds}); the reference point becomes [{reference}] "
            "(normalisation.json). Figures and fronts keep the raw returns."
        )
    return lines


def _policy_note(analysis: Analysis) -> list[str]:
    # How a multi-policy run's points came about, where there are any.
    points = analysis.points
    if points is None or POLICY not in points:
        return []
    multi = points[points[POLICY].fillna("") != ""]
    if not len(multi):
        return []
    agents = ", ".join(f"`{a}`" for a in sorted(multi["agent"].unique()))
    weights = multi.groupby("run_id")[POLICY].nunique().max()
    episodes = int(multi["episodes"].max()) if "episodes" in multi else None
    played = f", {episodes} episodes each" if episodes else ""
    return [
        f"Multi-policy runs ({agents}) were evaluated greedily under {weights} equally spaced "
        f"weights{played} (each run's `front.csv`); each weight's policy is one point of the "
        "fronts and indicators below (`points.csv`, column `policy`)."
    ]


def _discount_note(summary: pd.DataFrame) -> list[str]:
    # Tables and fronts use undiscounted returns; the discounted ones are in the run files.
    if "discount" not in summary or summary["discount"].isna().all():
        return []
    discounts = sorted(float(d) for d in summary["discount"].dropna().unique())
    shown = ", ".join(f"{d:g}" for d in discounts)
    return [
        f"Returns in tables and figures are undiscounted. Evaluations also record each "
        f"objective's return discounted by the agent's gamma ({shown}): the "
        "`discounted_return_*` columns of each run's evaluations.csv, `discounted_mean` in its "
        "final_evaluation.json and `discounted_mean_*` in summary.parquet."
    ]


def _seed_sections(analysis: Analysis) -> list[str]:
    # The front of configuration means and the per-seed indicators, where computed.
    if analysis.means is None or analysis.seed_indicators is None or not len(analysis.means):
        return []
    weights = analysis.utility_weights
    described = ""
    if weights is not None:
        described = (
            f" Expected utility averages the best linear utility over {len(weights)} equally "
            f"spaced weight vectors (the simplex grid of {analysis.utility_partitions} "
            f"divisions over {', '.join(analysis.objectives)})."
        )
    return [
        "## Indicators over seeds",
        "",
        "Each seed's own front (its runs, one per configuration): mean over the seeds, 95% "
        "percentile-bootstrap interval of the mean, and interquartile mean (IQM)." + described,
        "",
        markdown_table(analysis.seed_indicators),
        "",
        "## Front of configuration means",
        "",
        "Each configuration's final evaluation averaged over its seeds; `ci_*` is the "
        "half-width of the Student-t 95% interval; `on_front` marks the non-dominated means.",
        "",
        markdown_table(analysis.means),
        "",
    ]


def _reference_warning(analysis: Analysis) -> list[str]:
    # A reference point that no run beats makes every hypervolume 0 and says nothing.
    table = analysis.indicators
    if not len(table) or (table["hypervolume"] > 0).any():
        return []
    return [
        f"Every hypervolume is 0: no run is better than the reference point "
        f"{list(analysis.reference)} in every Pareto objective. Choose a worse reference point "
        "(pareto.reference in the study file).",
        "",
    ]


def _policy_fronts_section(analysis: Analysis) -> list[str]:
    # A multi-policy run's fronts by undiscounted and by discounted returns, side by side.
    import pandas as pd

    table = analysis.policy_fronts
    if table is None or not len(table):
        return []
    rows = []
    for run_id, run in table.groupby("run_id", sort=True):
        discounted = run["on_discounted_front"]
        known = discounted.notna().all()
        rows.append(
            {
                "run_id": run_id,
                "agent": run["agent"].iloc[0],
                "seed": run["seed"].iloc[0],
                "gamma": run["discount"].iloc[0],
                "policies": len(run),
                "on front": int(run["on_front"].astype(bool).sum()),
                "on discounted front": int(discounted.astype(bool).sum()) if known else "-",
                "on both": int((run["on_front"] & discounted).astype(bool).sum()) if known else "-",
            }
        )
    return [
        "## Multi-policy fronts, undiscounted and discounted",
        "",
        "Each multi-policy run's policies (one per weight) are on its front by their "
        "undiscounted returns, which the tables and figures here use, or by their returns "
        "discounted by the agent's gamma, which it optimises and which morl-baselines reports. "
        "The two fronts need not agree; every policy's returns of both kinds are in "
        "`policy_fronts.csv`.",
        "",
        markdown_table(pd.DataFrame(rows)),
        "",
    ]
