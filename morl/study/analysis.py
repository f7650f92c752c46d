"""The analysis of a study's results folder (``morl pareto RESULTS``, and ``morl study`` once its
runs are done). :func:`analyse` writes ``summary.parquet`` (one row per run, plus a random-policy
row per env), ``pareto.csv`` (the non-dominated runs per agent and overall), ``indicators.csv``
(hypervolume, expected utility, cardinality of all runs pooled) and the seed-aware views:
``pareto_means.csv`` (each configuration's mean over its seeds, with t intervals, and the front
of those means) and ``indicators_seeds.csv`` (the indicators of each seed's own front, as mean,
bootstrap interval and IQM over the seeds). For an env with a true front (``KNOWN_FRONT_ENVS``)
both tables also hold IGD, maximum utility loss and the hypervolume as a fraction of the true
front's, and ``known_fronts.json`` the front itself. The tables come from :mod:`morl.fronts`; this module
reads the study file and the runs' folders, and evaluates what the runs do not record.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from morl import scalarizers
from morl.curves import SOLVED_WINDOW, steps_to_threshold
from morl.envs.adapters import make_env
from morl.fronts import (
    KNOWN_FRONT_ENVS,
    RANDOM_AGENT,
    env_column,
    front_of_means,
    indicators,
    mean_column,
    normalised,
    pareto_front,
    policy_fronts,
    seed_indicators,
    weight_column,
)
from morl.io import atomic_write_bytes, atomic_write_text
from morl.pareto import distinct_front
from morl.policy_front import is_multi_policy, policy_points, run_front
from morl.study.expand import env_labels, expand
from morl.study.layout import ResultsLayout
from morl.study.validate import load_study

if TYPE_CHECKING:
    import pandas as pd

    from morl.study.expand import RunSpec
    from morl.study.validate import EnvInfo, LoadedStudy

PARETO_MEANS = "pareto_means.csv"  # the front of configuration means (front_of_means)
SEED_INDICATORS_FILE = "indicators_seeds.csv"  # per-seed indicators over seeds
NORMALISATION_FILE = "normalisation.json"  # the bounds of normalised indicators
POINTS_FILE = "points.csv"  # the points of the analysis (a run, or a multi-policy run's weight)
POLICY_FRONTS_FILE = "policy_fronts.csv"  # multi-policy runs: undiscounted and discounted fronts
KNOWN_FRONTS_FILE = "known_fronts.json"  # the true fronts the indicators were compared with
KNOWN_FRONT_SOURCE = "the env's pareto_front(gamma=1.0): undiscounted, as the runs' returns are"


class UnfinishedStudyError(ValueError):
    """A study's results folder without a finished run: its fronts, indicators and figures
    would be empty tables, not an answer."""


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
    # Each multi-policy run's fronts by undiscounted and by discounted returns (policy_fronts).
    policy_fronts: pd.DataFrame | None = None


def analyse(root: str | Path, random_episodes: int | None = None) -> Analysis:
    """Summarise a study's results folder, find its fronts and indicators, and write them.

    Raises:
        DamagedRunError (a ``morl.io.DamagedFileError``): a finished run's files are not what
            was written (``ResultsLayout.check_finished``); nothing is written.
    """
    import pandas as pd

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
    true_fronts = known_fronts(loaded)
    if scaling is None:
        table = indicators(points, objectives, reference, weights, true_fronts)
        by_seed = seed_indicators(points, objectives, reference, weights, true_fronts)
    else:
        # Indicators on returns scaled to [0, 1] by each env's bounds, the reference and any
        # true front too.
        tables, seed_tables = [], []
        for env, scale in scaling.items():
            scaled = normalised(points[points[env_column(points)] == env], objectives, scale)
            scaled_reference = tuple(scale["reference_normalised"])
            low, high = np.asarray(scale["low"]), np.asarray(scale["high"])
            scaled_front = (
                {env: (true_fronts[env] - low) / (high - low)} if env in true_fronts else None
            )
            tables.append(indicators(scaled, objectives, scaled_reference, weights, scaled_front))
            seed_tables.append(
                seed_indicators(scaled, objectives, scaled_reference, weights, scaled_front)
            )
        table, by_seed = (
            pd.concat(tables, ignore_index=True),
            pd.concat(seed_tables, ignore_index=True),
        )
        atomic_write_text(
            layout.root / NORMALISATION_FILE, json.dumps(scaling, indent=2, sort_keys=True) + "\n"
        )
    if true_fronts:
        known = {
            env: {"objectives": list(objectives), "source": KNOWN_FRONT_SOURCE, "points": front}
            for env, front in true_fronts.items()
        }
        atomic_write_text(
            layout.root / KNOWN_FRONTS_FILE,
            json.dumps(known, indent=2, sort_keys=True, default=np.ndarray.tolist) + "\n",
        )
    for frame in (table, by_seed):
        frame.insert(2, "normalised", scaling is not None)
    atomic_write_bytes(layout.summary, summary.to_parquet(index=False))
    atomic_write_text(layout.root / POINTS_FILE, points.to_csv(index=False))
    by_policy = policy_fronts(points, objectives)
    if len(by_policy):
        atomic_write_text(layout.root / POLICY_FRONTS_FILE, by_policy.to_csv(index=False))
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
        policy_fronts=by_policy,
    )


def multi_policy_fronts(
    layout: ResultsLayout, loaded: LoadedStudy, runs: list[RunSpec]
) -> dict[str, pd.DataFrame]:
    """The weight-grid fronts (``morl.policy_front.run_front``) of the study's finished
    multi-policy runs, by run id; evaluated once, then read from each run's folder."""
    import warnings

    from morl.agents.checkpoint import CheckpointError  # lazy: torch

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


def known_fronts(loaded: LoadedStudy) -> dict[str, np.ndarray]:
    """Per env label, the env's true front over the study's Pareto objectives (undiscounted,
    each distinct point once), for the envs of ``KNOWN_FRONT_ENVS``; the others have none."""
    objectives = tuple(loaded.pareto_objectives)
    fronts = {}
    for label, env in zip(env_labels(loaded.study), loaded.envs, strict=True):
        if env.env_id not in KNOWN_FRONT_ENVS or not set(objectives) <= set(env.objectives):
            continue
        instance = make_env(env.env_id, **env.kwargs)
        try:
            points = np.asarray(instance.unwrapped.pareto_front(gamma=1.0), dtype=np.float64)
        finally:
            instance.close()
        # A policy on the front of these objectives is on the front of all of them, so the
        # projection's front is the true front of the objectives analysed.
        columns = [env.objectives.index(name) for name in objectives]
        fronts[label] = distinct_front(points[:, columns])
    return fronts


def normalisation(loaded: LoadedStudy) -> dict[str, dict[str, Any]] | None:
    """Per env label, the bounds that scale each Pareto objective's return to [0, 1] for the
    indicators, with their source and the reference point raw and scaled; None unless the
    study asks for ``pareto.normalise``. Written to ``normalisation.json``."""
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


def _utility_weights(num_objectives: int, partitions: int) -> np.ndarray:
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
    if config is None:
        return None
    return scalarizers.from_config(config).weights


def _float(value: Any) -> float:
    return math.nan if value is None else float(value)


def _random_row(env: EnvInfo, label: str, episodes: int) -> dict[str, Any]:
    from morl.evaluate import evaluate_policy  # lazy: it builds envs (gymnasium)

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


def require_finished_runs(results: str | Path) -> None:
    """Raise ``UnfinishedStudyError`` (one line) when a study's results folder has no finished run:
    its fronts, indicators and figures would be empty tables, not an answer. Writes nothing."""
    layout = ResultsLayout(results)
    if not layout.study_file.is_file():
        raise FileNotFoundError(f"{layout.root} is not a study's results folder (no study.yaml)")
    runs = expand(load_study(layout.study_file))
    if any(layout.is_done(run.run_id) for run in runs):
        return
    failed = sum(layout.error_of(run.run_id).is_file() for run in runs)
    raise UnfinishedStudyError(
        f"{layout.root} has no finished run yet ({len(runs)} planned: {failed} failed, "
        f"{len(runs) - failed} not run); allowed: a results folder with at least one finished "
        "run (run the study with morl study FILE first)"
    )
