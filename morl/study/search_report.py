"""The analysis of a hyperparameter search: its trials, the best settings ready to use, the
parameters' importance (Optuna's fANOVA), and the figures and report.md.

Written into the study's results folder::

    trials.csv                 one row per trial: state, value, parameters, overrides, runs
    best.yaml, best_set.txt    the best trial as a study file and as a morl train command
    importance.csv             fANOVA importance of each parameter (sums to 1)
    figures/search_history.png, search_importance.png, search_parallel.png
    report.md
"""

from __future__ import annotations

import json
import math
from typing import TYPE_CHECKING, Any

import numpy as np
import yaml

from morl import plots
from morl.extras import MissingExtraError
from morl.io import atomic_write_text
from morl.study import search as searching
from morl.study.expand import format_weights
from morl.study.report import markdown_table
from morl.study.search_space import encoded_choice

if TYPE_CHECKING:
    import pandas as pd

    from morl.study.layout import ResultsLayout
    from morl.study.validate import LoadedStudy

IMPORTANCE_SEED = 0  # fANOVA fits a random forest; a fixed seed keeps the table reproducible


def describe_search(loaded: LoadedStudy, layout: ResultsLayout) -> str:
    """What a search will run, and how far its storage has got (for --dry-run)."""
    study = loaded.study
    search = study.search
    assert search is not None
    lines = [
        f"search {study.name}: {search.trials} trials of {study.agents[0].preset} on "
        f"{study.envs[0].id}, each trained on seeds {study.seeds} for {study.steps} steps",
        f"  objective: {search.objective.resolved_direction} {search.objective.metric}",
        f"  sampler: {search.sampler} (seed {search.sampler_seed}); pruner: "
        f"{search.pruner.kind if search.pruner else 'none'}",
    ]
    for name, parameter in search.parameters.items():
        if parameter.type == "categorical":
            lines.append(f"  {name}: one of {parameter.choices}")
        else:
            scale = ", log scale" if parameter.log else ""
            lines.append(
                f"  {name}: {parameter.type} {parameter.low:g} .. {parameter.high:g}{scale}"
            )
    try:
        searching.check_search_extra()
    except MissingExtraError as error:
        lines.append(f"  a run would stop here: {error}")
        return "\n".join(lines)
    storage = layout.root / searching.STORAGE_FILE
    if storage.is_file():
        try:
            study_, _ = searching.open_search(loaded, layout)
        except searching.SearchChangedError as error:
            lines.append(f"  a run would stop here: {error}")
            return "\n".join(lines)
        states = searching.trials_frame(study_)
        counts = states["state"].value_counts().to_dict() if len(states) else {}
        lines.append(f"  {storage}: {len(states)} trials begun ({counts or 'none'})")
    return "\n".join(lines)


def analyse_search(loaded: LoadedStudy, layout: ResultsLayout) -> list[str]:
    """Write the search's tables, figures and report; returns lines saying what was written."""
    study, _ = searching.open_search(loaded, layout)
    trials = searching.trials_frame(study)
    root = layout.root
    atomic_write_text(root / "trials.csv", trials.to_csv(index=False))
    written = [str(root / "trials.csv")]
    complete = trials[trials["state"] == "complete"] if len(trials) else trials
    best = None
    if len(complete):
        best = study.best_trial
        overrides = best.user_attrs.get("overrides", {})
        atomic_write_text(
            root / "best.yaml", best_study_yaml(loaded, layout, best.number, overrides, complete)
        )
        atomic_write_text(root / "best_set.txt", train_command(loaded, overrides) + "\n")
        written += [str(root / "best.yaml"), str(root / "best_set.txt")]
    importance, importance_note = parameter_importance(study)
    if importance is not None:
        atomic_write_text(root / "importance.csv", importance.to_csv(index=False))
        written.append(str(root / "importance.csv"))
    figures = []
    if len(complete):
        figures.append(plot_history(trials, loaded, root / "figures" / "search_history.png"))
        figures.append(
            plot_parallel(complete, loaded, best.number, root / "figures" / "search_parallel.png")
        )
    if importance is not None:
        figures.append(plot_importance(importance, root / "figures" / "search_importance.png"))
    report = search_report(loaded, trials, best, importance, importance_note, figures)
    atomic_write_text(root / "report.md", report)
    written += [*map(str, figures), str(root / "report.md")]
    return [f"analysis: {', '.join(written)}"]


def train_command(loaded: LoadedStudy, overrides: dict[str, Any]) -> str:
    """``morl train`` with the study's env, agent, scalarizer and budget and ``overrides``."""
    study = loaded.study
    agent, env, scalarizer = study.agents[0], study.envs[0], study.scalarizers[0]
    params = dict(loaded.params[0])
    spec = scalarizer.name
    if "weights" in params and len(params) == 1:
        spec = f"{scalarizer.name}:{format_weights(params['weights'])}"
    elif params:
        spec = f"{scalarizer.name}:" + ";".join(
            f"{key}={json.dumps(value, separators=(',', ':'))}" for key, value in params.items()
        )
    words = [
        "morl train",
        f"--env {env.id}",
        f"--agent {agent.preset}",
        f"--scalarizer '{spec}'",
        f"--steps {study.steps}",
        f"--eval-every {study.evaluation.every}",
        f"--eval-episodes {study.evaluation.episodes}",
    ]
    words += [f"--env-set {key}={json.dumps(value)}" for key, value in env.kwargs.items()]
    return " ".join(words + [searching.set_line({**agent.overrides, **overrides})])


def best_study_yaml(
    loaded: LoadedStudy,
    layout: ResultsLayout,
    number: int,
    overrides: dict[str, Any],
    complete: pd.DataFrame,
) -> str:
    """The study file of the best trial alone: the search block gone, its settings as
    overrides, ready for ``morl study`` (to rerun it on more seeds, say)."""
    data = loaded.resolved()
    data.pop("search", None)
    data["name"] = f"{loaded.study.name}-best"
    agent = data["agents"][0]
    agent["overrides"] = {**agent.get("overrides", {}), **overrides}
    agent.pop("label", None)
    if "pareto" not in data:
        objectives = list(loaded.envs[0].objectives)
        data["pareto"] = {
            "objectives": objectives,
            "reference": _reference(loaded, layout, complete),
        }
    header = (
        f"# The best trial of search {loaded.study.name!r} (trial {number}), "
        "as a study of its own.\n"
    )
    return header + yaml.safe_dump(data, sort_keys=False)


def _reference(loaded: LoadedStudy, layout: ResultsLayout, complete: pd.DataFrame) -> list[float]:
    # A search study need not name a hypervolume reference; one below every completed trial's
    # final means is dominated by every run of the best settings that does as well again.
    lows = []
    for index in range(len(loaded.envs[0].objectives)):
        values = []
        for run_ids in complete["run_ids"]:
            for run_id in str(run_ids).split():
                path = layout.run_dir(run_id) / "final_evaluation.json"
                if path.is_file():
                    values.append(json.loads(path.read_text())["mean"][index])
        lows.append(float(math.floor(min(values)) - 1) if values else 0.0)
    return lows


def parameter_importance(study: Any) -> tuple[pd.DataFrame | None, str]:
    """fANOVA importance of each searched parameter over the completed trials, and a note
    saying why there is none when it cannot be computed."""
    optuna = searching.optuna_module()
    import pandas as pd

    complete = searching.completed_trials(study)
    if len(complete) < 2:
        return None, f"importance needs at least 2 completed trials; {len(complete)} finished"
    varied = [
        name for name in complete[0].params if len({repr(t.params[name]) for t in complete}) > 1
    ]
    if not varied:
        return None, "no parameter took more than one value among the completed trials"
    evaluator = optuna.importance.FanovaImportanceEvaluator(seed=IMPORTANCE_SEED)
    try:
        importances = optuna.importance.get_param_importances(study, evaluator=evaluator)
    except (ValueError, RuntimeError) as error:
        return None, f"fANOVA could not be computed: {error}"
    frame = pd.DataFrame(
        {"parameter": list(importances), "importance": [float(v) for v in importances.values()]}
    )
    return frame, "fANOVA (Optuna's FanovaImportanceEvaluator, seed 0) over the completed trials"


def _metric_label(loaded: LoadedStudy) -> str:
    search = loaded.study.search
    assert search is not None
    return f"{search.objective.metric} ({search.objective.resolved_direction})"


def plot_history(trials: pd.DataFrame, loaded: LoadedStudy, path: Any) -> Any:
    """Each trial's value in order, the best so far as a step line, pruned trials marked."""
    plt, sns, _ = plots._plotting()
    search = loaded.study.search
    assert search is not None
    sns.set_theme(style="whitegrid")
    figure, axis = plt.subplots()
    complete = trials[trials["state"] == "complete"]
    axis.scatter(complete["trial"], complete["value"], color="C0", label="completed trial", s=30)
    values = complete["value"].to_numpy(dtype=float)
    best = (
        np.minimum.accumulate(values)
        if search.objective.resolved_direction == "minimize"
        else np.maximum.accumulate(values)
    )
    axis.step(complete["trial"], best, where="post", color="C3", label="best so far")
    pruned = trials[trials["state"] == "pruned"]
    if len(pruned):
        # A pruned trial has no final value: mark its place along the bottom edge, where it
        # cannot be read as a value (drawn at the best value, it looked like a best trial).
        axis.scatter(
            pruned["trial"],
            [0.03] * len(pruned),
            transform=axis.get_xaxis_transform(),
            marker="x",
            color="0.5",
            label="pruned trial (no final value)",
            clip_on=False,
        )
    from matplotlib.ticker import MaxNLocator

    axis.xaxis.set_major_locator(MaxNLocator(integer=True))
    axis.set_xlabel("trial")
    axis.set_ylabel(_metric_label(loaded))
    axis.set_title(f"Search {loaded.study.name}: optimisation history")
    axis.legend(loc="best")
    return plots._save(figure, "search_history", path)


def plot_importance(importance: pd.DataFrame, path: Any) -> Any:
    """fANOVA importance of each parameter, as horizontal bars."""
    plt, sns, _ = plots._plotting()
    sns.set_theme(style="whitegrid")
    figure, axis = plt.subplots()
    ordered = importance.sort_values("importance")
    axis.barh(ordered["parameter"], ordered["importance"], color="C0")
    for y, value in enumerate(ordered["importance"]):
        axis.text(value, y, f" {value:.2f}", va="center")
    axis.set_xlabel("fANOVA importance (share of the objective's variance)")
    axis.set_xlim(0, max(1.0, float(ordered["importance"].max()) * 1.15))
    axis.set_title("Hyperparameter importance")
    return plots._save(figure, "search_importance", path)


def plot_parallel(complete: pd.DataFrame, loaded: LoadedStudy, best: int, path: Any) -> Any:
    """Parallel coordinates: one line per completed trial across the parameters' axes (each
    scaled to its range, log scales as logs), coloured by the trial's value; the best trial
    drawn thick."""
    from matplotlib import cm, colors

    plt, sns, _ = plots._plotting()
    search = loaded.study.search
    assert search is not None
    sns.set_theme(style="white")
    names = list(search.parameters)
    scaled = np.column_stack(
        [_scaled(complete[f"param_{name}"], search.parameters[name]) for name in names]
        + [_scaled(complete["value"], None)]
    )
    figure, axis = plt.subplots()
    values = complete["value"].to_numpy(dtype=float)
    norm = colors.Normalize(vmin=float(values.min()), vmax=float(values.max()) + 1e-12)
    palette = cm.viridis_r if search.objective.resolved_direction == "minimize" else cm.viridis
    xs = np.arange(len(names) + 1)
    for row, (trial, value) in enumerate(zip(complete["trial"], values, strict=True)):
        is_best = int(trial) == best
        axis.plot(
            xs,
            scaled[row],
            color="C3" if is_best else palette(norm(value)),
            linewidth=3.0 if is_best else 1.0,
            alpha=1.0 if is_best else 0.7,
            zorder=3 if is_best else 2,
            label=f"best trial ({trial})" if is_best else None,
        )
    for x, name in enumerate([*names, "value"]):
        axis.axvline(x, color="0.3", linewidth=0.8)
        column = complete["value"] if name == "value" else complete[f"param_{name}"]
        low, high = _range_text(column, search.parameters.get(name))
        axis.text(x, -0.06, low, ha="center", va="top", fontsize=8)
        axis.text(x, 1.04, high, ha="center", va="bottom", fontsize=8)
    axis.set_xticks(xs, [*names, _metric_label(loaded)], rotation=20, ha="right")
    axis.set_yticks([])
    axis.set_ylim(-0.15, 1.12)
    axis.legend(loc="upper center", bbox_to_anchor=(0.5, -0.2), frameon=False)
    figure.colorbar(cm.ScalarMappable(norm=norm, cmap=palette), ax=axis, label="trial value")
    axis.set_title(f"Search {loaded.study.name}: parameters of the completed trials")
    return plots._save(figure, "search_parallel", path)


def _scaled(column: pd.Series, parameter: Any) -> np.ndarray:
    # Each axis from 0 (its range's low end, or first choice) to 1; the value axis spans the
    # values seen.
    if parameter is not None and parameter.type == "categorical":
        choices = [encoded_choice(choice) for choice in parameter.choices]
        positions = np.array([choices.index(value) for value in column], dtype=float)
        return positions / max(len(choices) - 1, 1)
    values = column.to_numpy(dtype=float)
    if parameter is None:
        low, high = float(values.min()), float(values.max())
    else:
        low, high = float(parameter.low), float(parameter.high)
    if parameter is not None and parameter.log:
        values, low, high = np.log(values), math.log(low), math.log(high)
    if high <= low:
        return np.full(len(values), 0.5)
    return (values - low) / (high - low)


def _range_text(column: pd.Series, parameter: Any) -> tuple[str, str]:
    if parameter is None:
        return f"{column.min():.4g}", f"{column.max():.4g}"
    if parameter.type == "categorical":
        return str(parameter.choices[0]), str(parameter.choices[-1])
    return f"{parameter.low:g}", f"{parameter.high:g}"


def search_report(
    loaded: LoadedStudy,
    trials: pd.DataFrame,
    best: Any,
    importance: pd.DataFrame | None,
    importance_note: str,
    figures: list[Any],
) -> str:
    """report.md of a search."""
    study = loaded.study
    search = study.search
    assert search is not None
    counts = trials["state"].value_counts().to_dict() if len(trials) else {}
    lines = [
        f"# Search {study.name}",
        "",
        f"{len(trials)} of {search.trials} trials of `{study.agents[0].preset}` on "
        f"`{study.envs[0].id}` ({', '.join(f'{n} {s}' for s, n in counts.items()) or 'none'}); "
        f"each trial trains seeds {study.seeds} for {study.steps} steps. Sampler "
        f"{search.sampler} (seed {search.sampler_seed}), pruner "
        f"{search.pruner.kind if search.pruner else 'none'}. Objective: "
        f"{_metric_label(loaded)}{_metric_words(loaded)}.",
        "",
    ]
    if best is not None:
        lines += [
            "## Best trial",
            "",
            f"Trial {best.number}: {search.objective.metric} = {best.value:.4g} "
            f"(per seed: {', '.join(f'{v:.4g}' for v in best.user_attrs.get('per_seed', []))}).",
            "",
            "As a command (`best_set.txt`):",
            "",
            "```",
            train_command(loaded, best.user_attrs.get("overrides", {})),
            "```",
            "",
            "As a study file: `best.yaml`.",
            "",
        ]
    else:
        lines += ["No trial completed, so there is no best trial yet.", ""]
    lines += ["## Parameter importance", ""]
    if importance is not None:
        lines += [markdown_table(importance), "", f"Method: {importance_note}.", ""]
    else:
        lines += [f"Not computed: {importance_note}.", ""]
    if len(trials):
        shown = trials.drop(columns=["run_ids", "overrides"], errors="ignore")
        lines += ["## Trials", "", markdown_table(shown), ""]
    if figures:
        lines += ["## Figures", ""]
        lines += [f"![{figure.stem}](figures/{figure.name})" for figure in figures]
        lines.append("")
    return "\n".join(lines)


def _metric_words(loaded: LoadedStudy) -> str:
    search = loaded.study.search
    assert search is not None
    objective = search.objective
    if objective.metric == "episodes_to_solve":
        threshold = searching.solve_threshold(objective, loaded.envs[0])
        return (
            f": the first training episode at which the mean score of the last "
            f"{objective.window} episodes reaches {threshold:g}, minus {objective.window}, on "
            "the seeds' episode scores averaged episode by episode (a masked mean); a trial "
            "that never gets there scores its number of episodes"
        )
    if objective.metric == "utility":
        return ": the final evaluation's mean utility, averaged over the seeds"
    return f": the final evaluation's mean {objective.metric} return, averaged over the seeds"
