"""Pareto analysis of objective vectors and of study results. Every objective is maximised.

On plain arrays, for any project::

    from morl.pareto import non_dominated, hypervolume, expected_utility
    points = [[1, 3], [2, 2], [3, 1], [1, 1]]
    non_dominated(points)                      # -> array([0, 1, 2])
    hypervolume(points, ref=[0, 0])            # -> 6.0
    expected_utility(points, [[1, 0], [0, 1]]) # -> 3.0

On a study's results folder (``morl pareto RESULTS``): :func:`analyse` writes ``summary.parquet``
(one row per run, plus a random-policy row per env), ``pareto.csv`` (the non-dominated runs per
agent and overall), ``indicators.csv`` (hypervolume, expected utility, cardinality of all runs
pooled) and the seed-aware views: ``pareto_means.csv`` (each configuration's mean over its
seeds, with t intervals, and the front of those means) and ``indicators_seeds.csv`` (the
indicators of each seed's own front, as mean, bootstrap interval and IQM over the seeds).
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

# pandas, the study definition (pydantic, gymnasium), the agents and the evaluation are imported
# in the functions that use them, on purpose: the indicators import without any of them.
from morl.cli_args import CommandError, add_results_command
from morl.io import DamagedFileError
from morl.policy_front import POLICY, is_multi_policy, policy_points

if TYPE_CHECKING:
    import pandas as pd

    from morl.study.expand import RunSpec
    from morl.study.layout import ResultsLayout
    from morl.study.validate import EnvInfo, LoadedStudy

RANDOM_AGENT = "random"
ENV = "env"  # the summary column of env labels
OVERALL = "overall"
SOLVED_WINDOW = 100
PARETO_MEANS = "pareto_means.csv"  # the front of configuration means (front_of_means)
SEED_INDICATORS_FILE = "indicators_seeds.csv"  # per-seed indicators over seeds
NORMALISATION_FILE = "normalisation.json"  # the bounds of normalised indicators
POINTS_FILE = "points.csv"  # the points of the analysis (a run, or a multi-policy run's weight)


def _as_points(points: ArrayLike, name: str = "points") -> np.ndarray:
    array = np.asarray(points, dtype=np.float64)
    if array.ndim == 1 and array.size == 0:
        array = array.reshape(0, 0)
    if array.ndim != 2:
        raise ValueError(f"{name} must be a 2-D array [n, d], got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite; found NaN or inf")
    return array


def non_dominated(points: ArrayLike) -> np.ndarray:
    """Indices (ascending) of the points no other point dominates, under maximisation.

    ``a`` dominates ``b`` when ``a >= b`` in every objective and ``a > b`` in one. Equal points
    do not dominate each other, so duplicates on the front are all kept. Uses pymoo's
    non-dominated sorting.
    """
    array = _as_points(points)
    if len(array) == 0:
        return np.zeros(0, dtype=np.int64)
    from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting

    front = NonDominatedSorting().do(-array, only_non_dominated_front=True)
    return np.sort(np.asarray(front, dtype=np.int64))


def hypervolume(points: ArrayLike, ref: ArrayLike) -> float:
    """The volume dominated by ``points`` and dominating the reference point ``ref`` (maximised).

    ``HV = Lebesgue measure of the union over p of [ref, p]``. Points not strictly better than
    ``ref`` in every objective add nothing. Uses pymoo's HV indicator.
    """
    array = _as_points(points)
    reference = np.asarray(ref, dtype=np.float64)
    if reference.ndim != 1 or not np.all(np.isfinite(reference)):
        raise ValueError(f"ref must be a finite 1-D vector, got {ref!r}")
    if len(array) and array.shape[1] != len(reference):
        raise ValueError(
            f"ref has {len(reference)} values but the points have {array.shape[1]} objectives"
        )
    inside = array[np.all(array > reference, axis=1)]
    if len(inside) == 0:
        return 0.0
    from pymoo.indicators.hv import HV

    return float(HV(ref_point=-reference)(-inside))


def expected_utility(points: ArrayLike, weights: ArrayLike) -> float:
    """Mean over the weight vectors of the best linear utility a point offers.

    ``EU = mean_w max_p w . p`` (Zintgraf et al., 2015): how well the set serves a user whose
    weights are drawn from ``weights``, e.g. an even simplex grid.
    """
    array = _as_points(points)
    w = _as_points(weights, "weights")
    if len(array) == 0:
        raise ValueError("expected utility needs at least one point")
    if w.shape[1] != array.shape[1]:
        raise ValueError(
            f"weights have {w.shape[1]} objectives but the points have {array.shape[1]}"
        )
    return float(np.mean(np.max(w @ array.T, axis=1)))


# ---- study results ----------------------------------------------------------------------------


@dataclass
class Analysis:
    """The tables of one study's analysis, and the settings they came from."""

    root: Path
    summary: pd.DataFrame
    front: pd.DataFrame
    indicators: pd.DataFrame
    objectives: tuple[str, ...]  # the Pareto objectives
    reference: tuple[float, ...]
    all_objectives: tuple[str, ...]
    # The seed-aware views: configuration means with intervals, and per-seed indicators.
    means: pd.DataFrame | None = None
    seed_indicators: pd.DataFrame | None = None
    utility_weights: np.ndarray | None = None  # the weights expected utility averages over
    utility_partitions: int | None = None
    # Per env label: the bounds the indicators were normalised by (see ``normalisation``).
    normalisation: dict[str, dict[str, Any]] | None = None
    # The points the fronts and indicators are taken over: the summary's rows, with a
    # multi-policy run's row replaced by a row per weight of its front (``policy`` column).
    points: pd.DataFrame | None = None


def mean_column(objective: str) -> str:
    """The summary column of an objective's final mean return."""
    return f"mean_{objective}"


def weight_column(objective: str) -> str:
    """The summary column of a linear scalarizer's weight on an objective (NaN if not linear)."""
    return f"weight_{objective}"


def analyse(root: str | Path, random_episodes: int | None = None) -> Analysis:
    """Summarise a study's results folder, find its fronts and indicators, and write them.

    Raises:
        DamagedRunError (a ``morl.io.DamagedFileError``): a finished run's files are not what
            was written (``ResultsLayout.check_finished``); nothing is written.
    """
    import pandas as pd

    from morl.io import atomic_write_bytes, atomic_write_text
    from morl.study.expand import expand
    from morl.study.layout import ResultsLayout
    from morl.study.validate import load_study

    layout = ResultsLayout(root)
    if not layout.study_file.is_file():
        raise FileNotFoundError(f"{layout.root} is not a study's results folder (no study.yaml)")
    loaded = load_study(layout.study_file)
    runs = expand(loaded)
    # A checkpoint, the one large file, is checked only where the analysis opens it (a
    # multi-policy run's front): a damaged one is then this error, not a warning.
    layout.check_finished(
        [run.run_id for run in runs],
        checkpoints={
            run.run_id
            for run in runs
            if is_multi_policy(run.config["agent"], run.config["overrides"])
        },
    )
    summary = summarize(layout, loaded, runs, random_episodes)
    # The points of the analysis: a run each, or a point per weight of a multi-policy run.
    points = policy_points(summary, multi_policy_fronts(layout, loaded, runs))
    objectives = tuple(loaded.pareto_objectives)
    reference = tuple(loaded.study.pareto.reference)
    front = pareto_front(points, objectives)
    weights = _utility_weights(len(objectives), loaded.study.pareto.utility_partitions)
    means = front_of_means(points, objectives)
    scaling = normalisation(loaded)
    if scaling is None:
        table = indicators(points, objectives, reference, weights)
        by_seed = seed_indicators(points, objectives, reference, weights)
    else:
        # Indicators on returns scaled to [0, 1] by each env's bounds, the reference too.
        tables, seed_tables = [], []
        for env, scale in scaling.items():
            scaled = normalised(points[points[env_column(points)] == env], objectives, scale)
            scaled_reference = tuple(scale["reference_normalised"])
            tables.append(indicators(scaled, objectives, scaled_reference, weights))
            seed_tables.append(seed_indicators(scaled, objectives, scaled_reference, weights))
        table, by_seed = (
            pd.concat(tables, ignore_index=True),
            pd.concat(seed_tables, ignore_index=True),
        )
        atomic_write_text(
            layout.root / NORMALISATION_FILE, json.dumps(scaling, indent=2, sort_keys=True) + "\n"
        )
    for frame in (table, by_seed):
        frame.insert(2, "normalised", scaling is not None)
    atomic_write_bytes(layout.summary, summary.to_parquet(index=False))
    atomic_write_text(layout.root / POINTS_FILE, points.to_csv(index=False))
    atomic_write_text(layout.pareto, front.to_csv(index=False))
    atomic_write_text(layout.indicators, table.to_csv(index=False))
    atomic_write_text(layout.root / PARETO_MEANS, means.to_csv(index=False))
    atomic_write_text(layout.root / SEED_INDICATORS_FILE, by_seed.to_csv(index=False))
    all_objectives = tuple(dict.fromkeys(o for env in loaded.envs for o in env.objectives))
    return Analysis(
        layout.root,
        summary,
        front,
        table,
        objectives,
        reference,
        all_objectives,
        means=means,
        seed_indicators=by_seed,
        utility_weights=weights,
        utility_partitions=loaded.study.pareto.utility_partitions,
        normalisation=scaling,
        points=points,
    )


def multi_policy_fronts(
    layout: ResultsLayout, loaded: LoadedStudy, runs: list[RunSpec]
) -> dict[str, pd.DataFrame]:
    """The weight-grid fronts (``morl.policy_front.run_front``) of the study's finished
    multi-policy runs, by run id; evaluated once, then read from each run's folder."""
    import warnings

    from morl.agents.checkpoint import CheckpointError
    from morl.policy_front import is_multi_policy, run_front
    from morl.study.expand import env_labels

    pareto = loaded.study.pareto
    envs = dict(zip(env_labels(loaded.study), loaded.envs, strict=True))
    fronts = {}
    for run in runs:
        config = run.config
        if not layout.is_done(run.run_id) or not is_multi_policy(
            config["agent"], config["overrides"]
        ):
            continue
        env = envs[run.env_label]
        try:
            fronts[run.run_id] = run_front(
                layout.run_dir(run.run_id),
                config["env_id"],
                config["env_kwargs"],
                tuple(env.objectives),
                pareto.policy_weights,
                pareto.policy_episodes,
                run.seed,
            )
        except CheckpointError as error:
            # One unreadable checkpoint keeps its run's own row; the rest is analysed.
            warnings.warn(
                f"run {run.run_id}: its front was not evaluated ({error}); the analysis uses "
                "its final evaluation as one point",
                stacklevel=2,
            )
    return fronts


def normalisation(loaded: LoadedStudy) -> dict[str, dict[str, Any]] | None:
    """Per env label, the bounds that scale each Pareto objective's return to [0, 1] for the
    indicators, with their source and the reference point raw and scaled; None unless the
    study asks for ``pareto.normalise``. Written to ``normalisation.json``."""
    from morl.study.expand import env_labels

    pareto = loaded.study.pareto
    if pareto is None or not pareto.normalise:
        return None
    objectives = tuple(loaded.pareto_objectives)
    scaling = {}
    for label, env in zip(env_labels(loaded.study), loaded.envs, strict=True):
        if pareto.bounds is not None:
            low = [float(pair[0]) for pair in pareto.bounds]
            high = [float(pair[1]) for pair in pareto.bounds]
            source = "the study file's pareto.bounds"
        else:
            assert env.return_bounds is not None  # validation saw to it
            index = [env.objectives.index(name) for name in objectives]
            low = [env.return_bounds[0][i] for i in index]
            high = [env.return_bounds[1][i] for i in index]
            source = f"{env.env_id}'s documented episode_return_bounds"
        reference = [float(r) for r in pareto.reference]
        scaled = [(r - lo) / (hi - lo) for r, lo, hi in zip(reference, low, high, strict=True)]
        scaling[label] = {
            "objectives": list(objectives),
            "low": low,
            "high": high,
            "source": source,
            "reference": reference,
            "reference_normalised": scaled,
        }
    return scaling


def normalised(
    summary: pd.DataFrame, objectives: tuple[str, ...], scale: dict[str, Any]
) -> pd.DataFrame:
    """``summary`` with each objective's mean return scaled by ``scale``'s bounds:
    (value - low) / (high - low), so that the bounds map to 0 and 1."""
    scaled = summary.copy()
    for name, low, high in zip(objectives, scale["low"], scale["high"], strict=True):
        scaled[mean_column(name)] = (scaled[mean_column(name)] - low) / (high - low)
    return scaled


def _utility_weights(num_objectives: int, partitions: int) -> np.ndarray:
    from morl import scalarizers

    return np.asarray(scalarizers.simplex_grid(num_objectives, partitions), dtype=np.float64)


def summarize(
    layout: ResultsLayout,
    loaded: LoadedStudy,
    runs: list[RunSpec],
    random_episodes: int | None = None,
) -> pd.DataFrame:
    """One row per run of the study (done, failed or not run) and a random row per env.

    The random-policy row is ``evaluate_policy(..., policy=None)`` over the study's evaluation
    episode count (or ``random_episodes``), seeded 0, so it is the same on every call.
    """
    import pandas as pd

    from morl.study.expand import env_labels

    envs = dict(zip(env_labels(loaded.study), loaded.envs, strict=True))
    rows = [_run_row(layout, envs[run.env_label], run) for run in runs]
    episodes = random_episodes or loaded.study.evaluation.episodes
    for label, env in envs.items():
        rows.append(_random_row(env, label, episodes))
    frame = pd.DataFrame(rows)
    return frame


def _run_row(layout: ResultsLayout, env: EnvInfo, run: RunSpec) -> dict[str, Any]:
    import pandas as pd

    row = _row(
        env,
        run_id=run.run_id,
        status="not run",
        env=run.env_label,
        agent=run.agent,
        preset=run.config["agent"],
        scalarizer=run.scalarizer_label,
        scalarizer_config=json.dumps(run.config["scalarizer"], sort_keys=True),
        seed=run.seed,
        steps=run.config["steps"],
        num_envs=run.config["num_envs"],
        overrides=json.dumps(run.config["overrides"], sort_keys=True),
        eval_every=run.config["eval_every"],
        eval_episodes=run.config["eval_episodes"],
    )
    weights = _linear_weights(run.config["scalarizer"])
    if weights is not None and len(weights) == len(env.objectives):
        for objective, weight in zip(env.objectives, weights, strict=True):
            row[weight_column(objective)] = float(weight)
    directory = layout.run_dir(run.run_id)
    if layout.is_done(run.run_id):
        row["status"] = "done"
        final = json.loads((directory / "final_evaluation.json").read_text())
        for objective, mean, std in zip(
            final["objectives"], final["mean"], final["std"], strict=True
        ):
            row[mean_column(objective)] = float(mean)
            row[f"std_{objective}"] = float(std)
        row["utility_mean"] = _float(final.get("utility_mean"))
        row["utility_std"] = _float(final.get("utility_std"))
        # The discounted returns the agent optimises (runs written before they were recorded
        # have none).
        row["discount"] = _float(final.get("discount"))
        for objective, mean in zip(
            final["objectives"],
            final.get("discounted_mean") or [None] * len(env.objectives),
            strict=True,
        ):
            row[f"discounted_mean_{objective}"] = _float(mean)
        # Gymnasium's own score of the lander, comparable with published LunarLander figures.
        row["gymnasium_score_mean"] = _float(final.get("gymnasium_score_mean"))
        row["gymnasium_score_std"] = _float(final.get("gymnasium_score_std"))
        done = json.loads((directory / "done.json").read_text())
        row["wall_seconds"] = float(done.get("wall_seconds", math.nan))
        if env.reward_threshold is not None:
            episodes = pd.read_csv(directory / "episodes.csv")
            step, episode = steps_to_threshold(episodes, env.objectives, env.reward_threshold)
            row["solved_step"], row["solved_episode"] = step, episode
            row["episodes_to_solve"] = episode - SOLVED_WINDOW  # NaN when never solved
    elif layout.error_of(run.run_id).is_file():
        row["status"] = "failed"
        row["error"] = json.loads(layout.error_of(run.run_id).read_text()).get("error")
    return row


def _row(info: EnvInfo, /, *, run_id: str, status: str, **config: Any) -> dict[str, Any]:
    # Every summary row has the same columns; results start as NaN until a run fills them in.
    row: dict[str, Any] = {
        "run_id": run_id,
        "status": status,
        **config,
        "env_id": info.env_id,
        "env_kwargs": json.dumps(info.kwargs, sort_keys=True),
        "utility_mean": math.nan,
        "utility_std": math.nan,
        "discount": math.nan,
        "gymnasium_score_mean": math.nan,
        "gymnasium_score_std": math.nan,
        "wall_seconds": math.nan,
        "reward_threshold": math.nan if info.reward_threshold is None else info.reward_threshold,
        "solved_step": math.nan,
        "solved_episode": math.nan,
        "episodes_to_solve": math.nan,
        "error": None,
    }
    for objective in info.objectives:
        row[mean_column(objective)] = math.nan
        row[f"std_{objective}"] = math.nan
        row[f"discounted_mean_{objective}"] = math.nan
        row[weight_column(objective)] = math.nan
    return row


def _linear_weights(config: dict[str, Any] | None) -> np.ndarray | None:
    # A linear scalarizer's weights (presets included), so that runs can be plotted against
    # them; None for the others.
    from morl import scalarizers

    if config is None:
        return None
    return scalarizers.from_config(config).weights


def _float(value: Any) -> float:
    return math.nan if value is None else float(value)


def threshold_score(episodes: pd.DataFrame, objectives: tuple[str, ...]) -> pd.Series | None:
    """Each episode's return on the scale of the env's solved threshold, or None if unknown.

    A one-objective env's return is its own scale; the lander's threshold (200) is on
    Gymnasium's scalar reward, the ``gymnasium`` weighting of its objectives.
    """
    import pandas as pd

    if len(objectives) == 1:
        return episodes[f"return_{objectives[0]}"].astype(float)
    from morl import scalarizers

    preset = scalarizers.get("gymnasium")
    if preset.objectives is None or tuple(preset.objectives) != tuple(objectives):
        return None
    returns = episodes[[f"return_{name}" for name in objectives]].to_numpy(dtype=np.float64)
    return pd.Series(preset.utility(returns), index=episodes.index)


def steps_to_threshold(
    episodes: pd.DataFrame,
    objectives: tuple[str, ...],
    threshold: float,
    window: int = SOLVED_WINDOW,
) -> tuple[float, float]:
    """Steps and episodes until the mean of the last ``window`` episodes reaches ``threshold``.

    The mean needs ``window`` full episodes (as the thesis measures "solved"). NaN when the run
    never got there.
    """
    score = threshold_score(episodes, objectives)
    if score is None or len(score) < window:
        return math.nan, math.nan
    moving = score.rolling(window, min_periods=window).mean()
    reached = np.flatnonzero(moving.to_numpy() >= threshold)
    if len(reached) == 0:
        return math.nan, math.nan
    first = int(reached[0])
    return float(episodes["step"].iloc[first]), float(first + 1)


def episodes_to_solve(
    scores: Sequence[ArrayLike], threshold: float, window: int = SOLVED_WINDOW
) -> tuple[float, bool]:
    """The course report's "episodes to solve" of one configuration over its runs (seeds).

    ``scores``: each run's per-episode scores, in order (runs may have different numbers of
    episodes). The runs' curves are averaged episode by episode over the runs that have that
    episode (a masked mean, so a short run does not pull the mean down where it has ended);
    the result is the first episode at which the mean of the last ``window`` episodes of that
    curve reaches ``threshold``, minus ``window``. Returns ``(value, solved)``; a curve that
    never gets there gives its number of episodes, a bound below the true value, with
    ``solved`` False.
    """
    curves = [np.asarray(run, dtype=np.float64).reshape(-1) for run in scores]
    if not curves:
        raise ValueError("episodes_to_solve needs the scores of at least one run")
    length = max(len(curve) for curve in curves)
    stacked = np.full((len(curves), length), np.nan)
    for row, curve in enumerate(curves):
        stacked[row, : len(curve)] = curve
    counts = np.isfinite(stacked).sum(axis=0)
    mean = np.where(counts > 0, np.nansum(stacked, axis=0) / np.maximum(counts, 1), np.nan)
    if length >= window:
        # moving[j]: the mean of episodes j+1 .. j+window (1-based), so solving at the end of
        # that window is episode j+window, and j episodes to solve.
        moving = np.convolve(mean, np.ones(window) / window, mode="valid")
        reached = np.flatnonzero(moving >= threshold)
        if reached.size:
            return float(reached[0]), True
    return float(length), False


def _random_row(env: EnvInfo, label: str, episodes: int) -> dict[str, Any]:
    from morl.evaluate import evaluate_policy

    returns = np.asarray(evaluate_policy(env.env_id, env.kwargs, None, episodes, 0))
    row = _row(
        env,
        run_id=f"random:{label}",
        status="reference",
        env=label,
        agent=RANDOM_AGENT,
        preset=RANDOM_AGENT,
        scalarizer="-",
        scalarizer_config="null",
        seed=0,
        steps=0,
        num_envs=1,
        overrides="{}",
        eval_every=0,
        eval_episodes=episodes,
    )
    for index, objective in enumerate(env.objectives):
        row[mean_column(objective)] = float(returns[:, index].mean())
        row[f"std_{objective}"] = float(returns[:, index].std())
    return row


def _finished(summary: pd.DataFrame, objectives: tuple[str, ...]) -> pd.DataFrame:
    done = summary[summary["status"] == "done"]
    columns = [mean_column(o) for o in objectives]
    return done.dropna(subset=columns)


def env_column(frame: pd.DataFrame) -> str:
    """The column that tells a frame's envs apart: ``env`` (the study's env labels, which
    differ where two entries share an id with different kwargs), else ``env_id``."""
    return ENV if ENV in frame.columns else "env_id"


def _scopes(frame: pd.DataFrame) -> list[tuple[str, str, pd.DataFrame]]:
    scopes = []
    for env, env_rows in frame.groupby(env_column(frame), sort=True):
        scopes.append((str(env), OVERALL, env_rows))
        for agent, agent_rows in env_rows.groupby("agent", sort=True):
            scopes.append((str(env), str(agent), agent_rows))
    return scopes


def pareto_front(summary: pd.DataFrame, objectives: tuple[str, ...]) -> pd.DataFrame:
    """The non-dominated finished runs of each env: over all agents (``overall``) and per agent."""
    import pandas as pd

    columns = [mean_column(o) for o in objectives]
    keep = ["run_id", "agent", "scalarizer", "seed", *columns]
    if POLICY in summary.columns:
        keep.insert(3, POLICY)  # which weight of a multi-policy run a point is
    parts = []
    for env, scope, rows in _scopes(_finished(summary, objectives)):
        front = rows.iloc[non_dominated(rows[columns].to_numpy())]
        part = front[keep].copy()
        part.insert(0, "scope", scope)
        part.insert(0, ENV, env)
        parts.append(part)
    if not parts:
        return pd.DataFrame(columns=[ENV, "scope", *keep])
    return pd.concat(parts, ignore_index=True)


def indicators(
    summary: pd.DataFrame,
    objectives: tuple[str, ...],
    reference: tuple[float, ...],
    weights: np.ndarray,
) -> pd.DataFrame:
    """Hypervolume, expected utility and cardinality of each env's runs, overall and per agent."""
    import pandas as pd

    columns = [mean_column(o) for o in objectives]
    rows = []
    for env, scope, frame in _scopes(_finished(summary, objectives)):
        points = frame[columns].to_numpy()
        row = {ENV: env, "scope": scope, "runs": len(points)}
        rows.append({**row, **_set_indicators(points, reference, weights)})
    return pd.DataFrame(
        rows, columns=[ENV, "scope", "runs", "cardinality", "hypervolume", "expected_utility"]
    )


def _set_indicators(
    points: np.ndarray, reference: tuple[float, ...], weights: np.ndarray
) -> dict[str, float]:
    # The indicators of one set of points: its front's size, hypervolume, expected utility.
    return {
        "cardinality": len(non_dominated(points)),
        "hypervolume": hypervolume(points, reference),
        "expected_utility": expected_utility(points, weights),
    }


def _configurations(frame: pd.DataFrame) -> list[tuple[str, str, pd.DataFrame]]:
    # A configuration is a study entry bar its seed: its env, agent and scalarizer labels,
    # and the weights of a multi-policy run's point.
    policy = frame[POLICY].fillna("") if POLICY in frame.columns else ""
    frame = frame.assign(**{POLICY: policy})
    return list(frame.groupby([env_column(frame), "agent", "scalarizer", POLICY], sort=True))


def front_of_means(summary: pd.DataFrame, objectives: tuple[str, ...]) -> pd.DataFrame:
    """Each configuration (env, agent, scalarizer) with its final evaluation averaged over its
    seeds, a Student-t 95% interval per objective (``ci_{objective}``, the half-width), and
    whether the mean is on the front of its env's configuration means (``on_front``)."""
    import pandas as pd

    from morl.seed_analysis import mean_interval

    columns = [mean_column(o) for o in objectives]
    finished = _finished(summary, objectives)
    rows = []
    for (env, agent, scalarizer, policy), runs in _configurations(finished):
        points = runs[columns].to_numpy(dtype=np.float64)
        row = {
            ENV: env,
            "agent": agent,
            "scalarizer": scalarizer,
            POLICY: policy,
            "seeds": len(points),
        }
        for objective, mean, half in zip(
            objectives, points.mean(axis=0), mean_interval(points), strict=True
        ):
            row[mean_column(objective)] = float(mean)
            row[f"ci_{objective}"] = float(half)
        rows.append(row)
    names = [ENV, "agent", "scalarizer", POLICY, "seeds"]
    for objective in objectives:
        names += [mean_column(objective), f"ci_{objective}"]
    table = pd.DataFrame(rows, columns=names)
    table["on_front"] = False
    for _, rows_of_env in table.groupby(ENV, sort=True):
        front = rows_of_env.index[non_dominated(rows_of_env[columns].to_numpy())]
        table.loc[front, "on_front"] = True
    return table


SEED_INDICATORS = ("hypervolume", "expected_utility", "cardinality")


def seed_indicators(
    summary: pd.DataFrame,
    objectives: tuple[str, ...],
    reference: tuple[float, ...],
    weights: np.ndarray,
) -> pd.DataFrame:
    """Hypervolume, expected utility and cardinality of each seed's own front (the runs of one
    seed, one per configuration), overall and per agent, summarised over the seeds: mean,
    bootstrap 95% interval of the mean and interquartile mean (``morl.seed_analysis``)."""
    import pandas as pd

    from morl.seed_analysis import over_seeds

    columns = [mean_column(o) for o in objectives]
    rows = []
    for env, scope, frame in _scopes(_finished(summary, objectives)):
        per_seed: dict[str, list[float]] = {name: [] for name in SEED_INDICATORS}
        for _, runs in frame.groupby("seed", sort=True):
            values = _set_indicators(runs[columns].to_numpy(), reference, weights)
            for name in SEED_INDICATORS:
                per_seed[name].append(float(values[name]))
        row: dict[str, Any] = {ENV: env, "scope": scope, "seeds": len(per_seed["cardinality"])}
        for name, values in per_seed.items():
            row.update(over_seeds(values).as_row(name))
        rows.append(row)
    names = [ENV, "scope", "seeds"]
    for name in SEED_INDICATORS:
        names += [f"{name}_{part}" for part in ("mean", "ci_low", "ci_high", "iqm")]
    return pd.DataFrame(rows, columns=names)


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


def require_finished_runs(results: str | Path) -> None:
    """Raise ``CommandError`` (one line) when a study's results folder has no finished run:
    its fronts, indicators and figures would be empty tables, not an answer. Writes nothing."""
    from morl.study.expand import expand
    from morl.study.layout import ResultsLayout
    from morl.study.validate import load_study

    layout = ResultsLayout(results)
    if not layout.study_file.is_file():
        raise FileNotFoundError(f"{layout.root} is not a study's results folder (no study.yaml)")
    runs = expand(load_study(layout.study_file))
    if any(layout.is_done(run.run_id) for run in runs):
        return
    failed = sum(layout.error_of(run.run_id).is_file() for run in runs)
    raise CommandError(
        f"{layout.root} has no finished run yet ({len(runs)} planned: {failed} failed, "
        f"{len(runs) - failed} not run); allowed: a results folder with at least one finished "
        "run (run the study with morl study FILE first)"
    )


def analyse_or_refuse(results: str | Path) -> Analysis:
    """``analyse`` for a command: a damaged run is a ``CommandError`` (one line, exit 2)."""
    try:
        return analyse(results)
    except DamagedFileError as error:
        raise CommandError(str(error)) from None


def _print_analysis(results: str) -> int:
    import pandas as pd

    require_finished_runs(results)
    analysis = analyse_or_refuse(results)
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
