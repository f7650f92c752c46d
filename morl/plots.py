"""Figures of multi-objective results: learning curves, the Pareto front, the front of means,
attainment surfaces, objective pairs, returns per scalarizer.

Each ``plot_*`` function takes plain data frames (so other projects can call it on their own
results) and writes one PNG of a fixed size (:data:`FIGURE_SIZES` inches at :data:`DPI`); none
knows of studies. :func:`morl.study.report.plot_results` draws all of them for a study's results
folder and writes its ``report.md``.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from morl.fronts import OVERALL, RANDOM_AGENT, env_column, mean_column
from morl.seed_analysis import attainment_surface

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.figure import Figure

DPI = 100
FIGURE_SIZES: dict[str, tuple[float, float]] = {
    "learning_curves": (12.0, 12.0),
    "pareto_front": (9.0, 7.0),
    "front_of_means": (9.0, 7.0),
    "attainment": (12.0, 5.5),
    "objective_pairs": (10.0, 10.0),
    "final_returns": (12.0, 8.0),
    "search_history": (9.0, 6.0),
    "search_importance": (8.0, 5.0),
    "search_parallel": (12.0, 7.0),
}

RANDOM_LABEL = "random policy"

BOOTSTRAP_SEED = 0

BOOTSTRAP_SAMPLES = 1000

CURVE_BINS = 20


def _plotting() -> tuple[Any, Any, Any]:
    """pyplot, seaborn and pandas, imported on first use: ``morl --help`` must stay quick.

    The backend is the caller's (a notebook keeps its own); the ``morl`` command line picks a
    file-only one (``morl.cli.main``)."""
    import matplotlib.pyplot as plt
    import pandas as pd
    import seaborn as sns

    return plt, sns, pd


def _save(
    figure: Figure, name: str, path: Path, legend_width: float = 0.0, title_height: float = 0.0
) -> Path:
    figure.set_size_inches(*FIGURE_SIZES[name])
    # A grid's legend sits outside the axes on the right: the layout keeps that strip free, and
    # spaces the panels within the rest (squeezing them afterwards let their labels touch).
    figure.tight_layout(rect=(0.0, 0.0, 1.0 - legend_width, 1.0))
    if title_height:
        # A figure title above the panels: tight_layout does not leave room for it.
        figure.subplots_adjust(top=1.0 - title_height / FIGURE_SIZES[name][1])
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp.png")
    figure.savefig(tmp, dpi=DPI)
    plt, _, _ = _plotting()
    plt.close(figure)
    tmp.replace(path)  # atomic, like every other results file
    return path


def plot_learning_curves(curves: pd.DataFrame, path: str | Path) -> Path:
    """Curves of ``value`` over ``step`` per scalarizer, a panel per metric and agent.

    ``curves`` is long-form: columns agent, scalarizer, seed, step, metric, value (one value per
    run and step). The bands are 95% confidence intervals over seeds from a seeded bootstrap.
    """
    _, sns, _ = _plotting()
    sns.set_theme(style="whitegrid")
    curves = _readable(_agent_per_env(curves))
    grid = sns.relplot(
        data=curves,
        x="step",
        y="value",
        hue="scalarizer",
        row="metric",
        col="agent",
        kind="line",
        errorbar=("ci", 95),
        n_boot=BOOTSTRAP_SAMPLES,
        seed=BOOTSTRAP_SEED,
        facet_kws={"sharey": "row", "margin_titles": True},
    )
    grid.set_axis_labels("env steps", "")
    grid.set_titles(row_template="{row_name}", col_template="agent {col_name}")
    for metric, axes_row in zip(grid.row_names, grid.axes, strict=True):
        axes_row[0].set_ylabel(_metric_label(metric).replace(" (", "\n("))
    grid.figure.suptitle("Learning curves (mean over seeds, 95% CI)", y=0.995)
    # The row titles sit right of the panels, in the legend's strip: room for both.
    margin = 0.05
    return _save(
        grid.figure,
        "learning_curves",
        Path(path),
        _legend_width(curves["scalarizer"], "learning_curves") + margin,
        title_height=0.7,
    )


def _metric_label(metric: str) -> str:
    # The utility is the run's own scalarizer's; every other metric is an objective's return.
    return "utility (own scalarizer)" if metric == "utility" else f"{metric} return"


def plot_pareto_front(
    summary: pd.DataFrame,
    front: pd.DataFrame,
    x: str,
    y: str,
    path: str | Path,
    reference: Sequence[float] | None = None,
) -> Path:
    """Final mean returns of objectives ``x`` and ``y``, one point per run, front drawn.

    Points are coloured by agent and shaped by scalarizer; the overall front is a staircase
    with each of its points labelled ``agent / scalarizer``. A random policy is a grey cross,
    the hypervolume reference a black star (hollow, on the axes' edge, where it lies far off).
    """
    plt, sns, pd = _plotting()
    sns.set_theme(style="whitegrid")
    by, front_by = env_column(summary), env_column(front)
    envs = sorted(summary[by].unique())
    figure, axes = plt.subplots(1, len(envs), squeeze=False)
    columns = [mean_column(x), mean_column(y)]
    for axis, env in zip(axes[0], envs, strict=True):
        rows = summary[(summary[by] == env)].dropna(subset=columns)
        runs = rows[rows["status"] == "done"]
        runs = _readable(runs)
        if len(runs):
            sns.scatterplot(
                data=runs,
                x=columns[0],
                y=columns[1],
                hue="agent",
                style="scalarizer",
                s=70,
                ax=axis,
            )
        randoms = rows[rows["agent"] == RANDOM_AGENT]
        if len(randoms):
            axis.scatter(
                randoms[columns[0]],
                randoms[columns[1]],
                marker="X",
                s=90,
                color="grey",
                label=RANDOM_LABEL,
                zorder=3,
            )
        _draw_reference(axis, reference)
        env_front = front[(front[front_by] == env) & (front["scope"] == OVERALL)]
        if len(env_front):
            _draw_front(
                axis,
                env_front[columns].to_numpy(),
                front_labels(env_front, columns),
                "Pareto front",
            )
        axis.set_title(wrap_label(env, 36), fontsize=11 if len(envs) == 1 else 9)
        axis.set_xlabel(f"{x} (final mean return)")
        axis.set_ylabel(f"{y} (final mean return)")
    return _save(figure, "pareto_front", Path(path), _panel_legend(figure, axes[0], "pareto_front"))


def _draw_front(axis: Any, points: np.ndarray, labels: list, label: str) -> None:
    # A front of a maximisation, sorted by x descending, joined by steps; its points labelled
    # (none where ``labels`` is empty).
    order = np.argsort(-points[:, 0], kind="stable")
    stairs_x, stairs_y = _staircase(points[order])
    axis.plot(stairs_x, stairs_y, color="black", linewidth=1.2, label=label)
    _label_points(axis, labels)


def _panel_legend(figure: Any, axes: Any, name: str) -> float:
    """One legend for all panels, outside them on the right, each entry once; returns the
    share of the figure's width it needs."""
    _, _, pd = _plotting()
    entries: dict[str, Any] = {}
    for axis in axes:
        for handle, label in zip(*axis.get_legend_handles_labels(), strict=True):
            entries.setdefault(label, handle)
        if axis.get_legend() is not None:
            axis.get_legend().remove()
    figure.legend(list(entries.values()), list(entries), loc="center right", fontsize=9)
    return _legend_width(pd.Series(list(entries)), name, per_character=0.07)


# Marker of each scalarizer in the front of means, in the order of their sorted labels.
SCALARIZER_MARKERS = ("o", "s", "^", "D", "v", "P", "X", "<", ">", "p")


def plot_front_of_means(
    means: pd.DataFrame,
    x: str,
    y: str,
    path: str | Path,
    reference: Sequence[float] | None = None,
) -> Path:
    """Each configuration's final mean returns of ``x`` and ``y`` over its seeds, with 95%
    interval bars (``morl.fronts.front_of_means``): coloured by agent and shaped by
    scalarizer, both named in the legend, the front of means as a staircase through its
    points, dominated ones faded, the hypervolume reference a black star (hollow, on the
    axes' edge, where it lies far off).
    """
    plt, sns, pd = _plotting()
    sns.set_theme(style="whitegrid")
    by = env_column(means)
    envs = sorted(means[by].unique())
    figure, axes = plt.subplots(1, len(envs), squeeze=False)
    columns = [mean_column(x), mean_column(y)]
    agents = sorted(means["agent"].astype(str).unique())
    palette = dict(zip(agents, sns.color_palette(n_colors=max(len(agents), 1)), strict=True))
    scalarizers = sorted(means["scalarizer"].astype(str).unique())
    markers = {
        name: SCALARIZER_MARKERS[i % len(SCALARIZER_MARKERS)] for i, name in enumerate(scalarizers)
    }
    for axis, env in zip(axes[0], envs, strict=True):
        rows = means[means[by] == env].dropna(subset=columns)
        for on_front, alpha, size in ((False, 0.3, 40), (True, 1.0, 80)):
            part = rows[rows["on_front"] == on_front]
            for (agent, scalarizer), points in part.groupby(["agent", "scalarizer"], sort=True):
                axis.errorbar(
                    points[columns[0]],
                    points[columns[1]],
                    xerr=points[f"ci_{x}"].fillna(0.0),
                    yerr=points[f"ci_{y}"].fillna(0.0),
                    fmt=markers[str(scalarizer)],
                    markersize=size**0.5,
                    color=palette[str(agent)],
                    alpha=alpha,
                    elinewidth=1.0,
                    capsize=2,
                )
        # Legend entries drawn apart from the points: the agents' colours (an agent dominated
        # everywhere is named too, and marked so), then the scalarizers' markers where there
        # are several. Labels on the points would overlap where configurations end up close.
        agents_on_front = set(rows.loc[rows["on_front"], "agent"].astype(str))
        for agent in sorted(rows["agent"].astype(str).unique()):
            name = agent if agent in agents_on_front else f"{agent} (all dominated)"
            axis.plot([], [], "o", color=palette[agent], label=name)
        if len(scalarizers) > 1:
            for scalarizer in sorted(rows["scalarizer"].astype(str).unique()):
                axis.plot([], [], markers[scalarizer], color="0.35", label=scalarizer)
        front = rows[rows["on_front"]]
        if len(front):
            _draw_front(axis, front[columns].to_numpy(), [], "front of means")
        _draw_reference(axis, reference)
        axis.set_title(wrap_label(env, 36), fontsize=11 if len(envs) == 1 else 9)
        axis.set_xlabel(f"{x} (final return, mean over seeds, 95% interval)")
        axis.set_ylabel(f"{y} (final return, mean over seeds, 95% interval)")
    width = _panel_legend(figure, axes[0], "front_of_means")
    return _save(figure, "front_of_means", Path(path), width)


ATTAINMENT_LEVELS = (
    ("best seed", "C2", "-"),
    ("median seed", "C0", "--"),
    ("worst seed", "C3", ":"),
)


def plot_attainment(
    summary: pd.DataFrame,
    x: str,
    y: str,
    path: str | Path,
    reference: Sequence[float] | None = None,
) -> Path:
    """Empirical attainment surfaces over seeds, a panel per env and agent: each seed's runs
    (one per scalarizer) are one set of final mean returns of ``x`` and ``y``; the surfaces
    bound what the best seed, the median seed and every seed reached
    (``morl.seed_analysis.attainment_surface``), each drawn down and left to the reference
    point. The hypervolume reference is a black star."""
    plt, sns, _ = _plotting()
    sns.set_theme(style="whitegrid")
    columns = [mean_column(x), mean_column(y)]
    finished = summary[summary["status"] == "done"].dropna(subset=columns)
    by = env_column(summary)
    scopes = list(finished.groupby([by, "agent"], sort=True)) or [(("no finished run", ""), None)]
    figure, axes = plt.subplots(1, len(scopes), squeeze=False)
    for axis, ((env, agent), runs) in zip(axes[0], scopes, strict=True):
        if runs is not None:
            sets = [group[columns].to_numpy() for _, group in runs.groupby("seed", sort=True)]
            n = len(sets)
            levels = {1: ATTAINMENT_LEVELS[0], (n + 1) // 2: ATTAINMENT_LEVELS[1]}
            levels.setdefault(n, ATTAINMENT_LEVELS[2])
            surfaces = {level: attainment_surface(sets, level) for level in levels}
            every = np.concatenate(sets)
            # A surface runs down from its first corner and left from its last one, so that
            # the region it bounds shows: to the lowest run without a reference; with one, to
            # the reference where it is near the data, else a little past the data (the
            # reference is then marked on the axes' edge).
            low = every.min(axis=0)
            if reference is not None:
                low = low - 0.1 * np.maximum(every.max(axis=0) - low, 1e-9)
                box = [(low[i], every[:, i].max()) for i in range(2)]
                low = np.asarray(reference_placement(reference, *box)[0])
            for level, (name, color, style) in levels.items():
                corners = surfaces[level]
                if not len(corners):
                    continue
                stairs_x, stairs_y = _staircase(corners)
                stairs_x = [stairs_x[0], *stairs_x, float(low[0])]
                stairs_y = [float(low[1]), *stairs_y, stairs_y[-1]]
                axis.plot(
                    stairs_x, stairs_y, color=color, linestyle=style, label=f"{name} ({level}/{n})"
                )
            for points in sets:
                axis.scatter(points[:, 0], points[:, 1], color="0.4", s=12, alpha=0.6)
            axis.scatter([], [], color="0.4", s=12, label="a run (final means)")
        _draw_reference(axis, reference)
        axis.set_title(wrap_label(f"{agent} on {env}" if agent else env, 36), fontsize=9)
        axis.set_xlabel(f"{x} (final return)")
        axis.set_ylabel(f"{y} (final return)")
    width = _panel_legend(figure, axes[0], "attainment")
    return _save(figure, "attainment", Path(path), width)


def reference_placement(
    reference: Sequence[float], xlim: Sequence[float], ylim: Sequence[float]
) -> tuple[tuple[float, float], bool]:
    """Where to draw the hypervolume reference on axes that show ``xlim`` x ``ylim``, and
    whether it was moved: a coordinate more than the axes' span beyond them (it would shrink
    the data to a corner) is moved onto their edge; the other stays."""
    placed = []
    for value, limits in zip(reference[:2], (xlim, ylim), strict=True):
        low, high = sorted(map(float, limits))
        far = not (low - (high - low) <= float(value) <= high + (high - low))
        placed.append(min(max(float(value), low), high) if far else float(value))
    point = (placed[0], placed[1])
    return point, point != (float(reference[0]), float(reference[1]))


def _draw_reference(axis: Any, reference: Sequence[float] | None) -> None:
    # The hypervolume reference point, a marker no scalarizer's points use. Called after the
    # data is drawn: a reference far beyond the data is marked, hollow, on the axes' edge
    # with its coordinates, so that the points keep the plot.
    if reference is None:
        return
    xlim, ylim = axis.get_xlim(), axis.get_ylim()
    (x, y), moved = reference_placement(reference, xlim, ylim)
    style = (
        {
            "facecolors": "none",
            "edgecolors": "black",
            "label": f"HV reference ({reference[0]:.4g}, {reference[1]:.4g}), off the axes",
            "clip_on": False,
        }
        if moved
        else {"color": "black", "label": "HV reference"}
    )
    axis.scatter([x], [y], marker="*", s=160, zorder=4, **style)
    if moved:
        # On the edge, the star must not widen the axes it marks.
        axis.set_xlim(xlim)
        axis.set_ylim(ylim)


# Characters per line of a point's label (agent / scalarizer): about half the width of a
# one-panel figure's axes at the labels' font size.
LABEL_LINE_WIDTH = 24


def _label_points(axis: Any, labels: list[tuple[tuple[float, float], str]]) -> None:
    # Room around the points (every other artist is drawn by now) for labels that lean towards
    # the middle of the axes, so that they stay inside them.
    axis.margins(x=0.15, y=0.12)
    middle = float(np.mean(axis.get_xlim()))
    for (px, py), text in labels:
        right = px <= middle
        # Lines short enough for half the axes: a label leans from its point towards the
        # middle, so half the axes' width is all the room it is sure to have.
        text = "\n".join(wrap_label(line, LABEL_LINE_WIDTH) for line in text.split("\n"))
        axis.annotate(
            text,
            (px, py),
            fontsize=9,
            xytext=(6 if right else -6, -6),
            textcoords="offset points",
            ha="left" if right else "right",
            va="top",
            bbox={"boxstyle": "round,pad=0.2", "facecolor": "white", "alpha": 0.8},
        )


def front_labels(
    front: pd.DataFrame, columns: Sequence[str]
) -> list[tuple[tuple[float, float], str]]:
    """One label per distinct point of ``front``: ``agent / scalarizer (seed s)``, one per line.

    Runs that reach the same point (often several seeds) share one label instead of printing
    over each other.
    """
    labels: dict[tuple[float, float], list[str]] = {}
    for _, row in front.iterrows():
        point = (float(row[columns[0]]), float(row[columns[1]]))
        labels.setdefault(point, []).append(
            wrap_label(f"{row['agent']} / {row['scalarizer']} (seed {row['seed']})", 40)
        )
    return [(point, "\n".join(texts)) for point, texts in labels.items()]


def wrap_label(label: Any, width: int = 28) -> str:
    """``label`` in lines of at most ``width`` characters, broken after ``;``, ``,`` or spaces.

    Generated scalarizer labels such as ``lexicographic{order=[landing,leg_first,...]}`` are
    long; unbroken, they squeeze the axes of a figure into a corner. A longer run without a
    break stays whole.
    """
    text = str(label)
    if len(text) <= width:
        return text
    lines = [""]
    for piece in re.split(r"(?<=[;, ])", text):  # each piece ends at a break chance
        if lines[-1] and len(lines[-1]) + len(piece.rstrip()) > width:
            lines.append("")
        lines[-1] += piece
    return "\n".join(line.strip() for line in lines)


def _agent_per_env(frame: pd.DataFrame) -> pd.DataFrame:
    # Figures that group by agent would pool the envs of a study with several: name both.
    column = env_column(frame) if len(frame) else "env_id"
    if column not in frame.columns or frame[column].nunique() < 2:
        return frame
    named = frame["agent"] + " @ " + frame[column].astype(str)
    return frame.assign(agent=named.where(frame["agent"] != RANDOM_AGENT, frame["agent"]))


def _readable(frame: pd.DataFrame) -> pd.DataFrame:
    # Long agent and scalarizer labels, broken into lines for legends, titles and ticks.
    columns = [column for column in ("agent", "scalarizer") if column in frame.columns]
    return frame.assign(**{column: frame[column].map(wrap_label) for column in columns})


def _legend_width(labels: pd.Series, name: str, per_character: float = 0.09) -> float:
    # The share of figure ``name``'s width that a legend of ``labels`` needs: about 0.84 in plus
    # ``per_character`` in per character of the longest line (0.09 at seaborn's legend font).
    longest = max(
        (len(line) for label in labels.unique() for line in str(label).splitlines()), default=0
    )
    return min(0.45, (0.84 + per_character * longest) / FIGURE_SIZES[name][0])


def _staircase(points: np.ndarray) -> tuple[list[float], list[float]]:
    # Sorted by x descending, the front of a maximisation rises in y; join it by steps.
    xs, ys = [float(points[0, 0])], [float(points[0, 1])]
    for px, py in points[1:]:
        xs += [float(px), float(px)]
        ys += [ys[-1], float(py)]
    return xs, ys


def plot_objective_pairs(
    summary: pd.DataFrame, objectives: Sequence[str], path: str | Path
) -> Path:
    """Every pair of objectives' final mean returns, one point per run (and random policy)."""
    _, sns, _ = _plotting()
    sns.set_theme(style="whitegrid")
    columns = [mean_column(o) for o in objectives]
    rows = _agent_per_env(summary[summary["status"].isin(["done", "reference"])]).dropna(
        subset=columns
    )
    # With one agent, colour by scalarizer: that is then what varies between the runs.
    agents = rows.loc[rows["agent"] != RANDOM_AGENT, "agent"].nunique()
    hue = "agent" if agents > 1 else "scalarizer"
    renamed = rows[[*columns, hue]].rename(columns=dict(zip(columns, objectives, strict=True)))
    # The random policy is a reference, not a competitor: a cross, as in the Pareto scatter.
    renamed[hue] = renamed[hue].where(rows["agent"] != RANDOM_AGENT, RANDOM_LABEL).map(wrap_label)
    levels = list(dict.fromkeys(renamed[hue]))
    markers = ["X" if level == RANDOM_LABEL else "o" for level in levels]
    colours = iter(sns.color_palette(n_colors=max(1, len(levels))))
    palette = {level: "grey" if level == RANDOM_LABEL else next(colours) for level in levels}
    if len(objectives) == 1:
        # One objective has no pairs: show every run's final return by group instead.
        plt, _, _ = _plotting()
        figure, axis = plt.subplots()
        sns.stripplot(
            data=renamed,
            x=hue,
            y=objectives[0],
            hue=hue,
            order=levels,
            palette=palette,
            s=8,
            ax=axis,
        )
        axis.set_ylabel(f"{objectives[0]} (final mean return)")
        figure.suptitle("Final mean returns, one point per run")
        return _save(figure, "objective_pairs", Path(path))
    grid = sns.pairplot(
        renamed,
        vars=list(objectives),
        hue=hue,
        hue_order=levels,
        palette=palette,
        markers=markers,
        plot_kws={"s": 45},
        corner=False,
        diag_kind="hist" if len(renamed) < 3 else "auto",  # a density needs a few points
    )
    grid.figure.suptitle("Final mean returns, all objectives", y=1.0)
    return _save(
        grid.figure, "objective_pairs", Path(path), _legend_width(renamed[hue], "objective_pairs")
    )


def plot_final_returns(summary: pd.DataFrame, objectives: Sequence[str], path: str | Path) -> Path:
    """Final mean return of each objective per scalarizer and agent (bars: mean, 95% CI)."""
    _, sns, _ = _plotting()
    sns.set_theme(style="whitegrid")
    done = _agent_per_env(summary[summary["status"] == "done"])
    long = done.melt(
        id_vars=["agent", "scalarizer", "seed"],
        value_vars=[mean_column(o) for o in objectives],
        var_name="objective",
        value_name="final mean return",
    )
    long["objective"] = long["objective"].str.removeprefix("mean_")
    long = _readable(long)
    grid = sns.catplot(
        data=long,
        x="scalarizer",
        y="final mean return",
        hue="agent",
        col="objective",
        col_wrap=min(2, len(objectives)),
        kind="bar",
        sharey=False,
        errorbar=("ci", 95),
        n_boot=BOOTSTRAP_SAMPLES,
        seed=BOOTSTRAP_SEED,
    )
    grid.set_titles("{col_name}")
    grid.set_axis_labels("scalarizer", "final mean return")
    randoms = summary[summary["agent"] == RANDOM_AGENT]
    for objective, axis in grid.axes_dict.items():
        for value in randoms[mean_column(objective)].dropna():
            axis.axhline(value, color="grey", linestyle="--", linewidth=1.2, label=RANDOM_LABEL)
        axis.tick_params(axis="x", labelrotation=30, labelsize=9)
    if len(randoms):
        grid.figure.text(
            0.01, 0.01, f"dashed: {RANDOM_LABEL}", fontsize=9, color="grey", ha="left", va="bottom"
        )
    grid.figure.suptitle("Final returns per scalarizer (mean over seeds, 95% CI)", y=1.0)
    return _save(
        grid.figure, "final_returns", Path(path), _legend_width(long["agent"], "final_returns")
    )


__all__ = [
    "DPI",
    "FIGURE_SIZES",
    "plot_attainment",
    "plot_final_returns",
    "plot_front_of_means",
    "plot_learning_curves",
    "plot_objective_pairs",
    "plot_pareto_front",
]
