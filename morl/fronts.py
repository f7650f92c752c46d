"""Fronts and indicators of a results table: one row per run (or per policy of a multi-policy
run), its final mean return per objective in ``mean_<objective>`` columns, as a study's
``summary.parquet`` holds them. Each function takes data frames and returns one, by env and by
agent; they know nothing of study files or results folders (:mod:`morl.study.analysis` reads
those and calls them)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from morl.pareto import (
    distinct_front,
    expected_utility,
    hypervolume,
    inverted_generational_distance,
    maximum_utility_loss,
    non_dominated,
    sparsity,
)
from morl.policy_front import POLICY
from morl.seed_analysis import mean_interval, over_seeds

if TYPE_CHECKING:
    import pandas as pd

SET_INDICATORS = ("cardinality", "hypervolume", "expected_utility", "sparsity")  # indicators()
# Against an env's true front, where the analysis has one: IGD, maximum utility loss, and the
# hypervolume as a fraction of the true front's.
KNOWN_FRONT_INDICATORS = ("igd", "maximum_utility_loss", "hypervolume_fraction")
# MO-Gymnasium envs whose pareto_front(gamma) is the true optimal front. Minecart's shipped
# front is known not to be optimal (MO-Gymnasium issue 78), so it is not used as one.
KNOWN_FRONT_ENVS = (
    "deep-sea-treasure-v0",
    "deep-sea-treasure-concave-v0",
    "fruit-tree-v0",
    "resource-gathering-v0",
)
RANDOM_AGENT = "random"  # the agent label of each env's random-policy row
ENV = "env"  # the summary column of env labels
OVERALL = "overall"  # the scope of every agent's runs pooled


def mean_column(objective: str) -> str:
    """The summary column of an objective's final mean return."""
    return f"mean_{objective}"


def weight_column(objective: str) -> str:
    """The summary column of a linear scalarizer's weight on an objective (NaN if not linear)."""
    return f"weight_{objective}"


def env_column(frame: pd.DataFrame) -> str:
    """The column that tells a frame's envs apart: ``env`` (the study's env labels, which
    differ where two entries share an id with different kwargs), else ``env_id``."""
    return ENV if ENV in frame.columns else "env_id"


def finished_runs(summary: pd.DataFrame, objectives: tuple[str, ...]) -> pd.DataFrame:
    """The finished runs of ``summary`` that have every objective's mean."""
    done = summary[summary["status"] == "done"]
    columns = [mean_column(o) for o in objectives]
    return done.dropna(subset=columns)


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
    for env, scope, rows in _scopes(finished_runs(summary, objectives)):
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
    known_fronts: dict[str, np.ndarray] | None = None,
) -> pd.DataFrame:
    """Hypervolume, expected utility, cardinality and sparsity of each env's runs, overall and
    per agent; with ``known_fronts`` (an env's true front, by env label), also the indicators
    against it (``KNOWN_FRONT_INDICATORS``; NaN for an env without one)."""
    import pandas as pd

    columns = [mean_column(o) for o in objectives]
    rows = []
    for env, scope, frame in _scopes(finished_runs(summary, objectives)):
        points = frame[columns].to_numpy()
        row = {ENV: env, "scope": scope, "runs": len(points)}
        values = _set_indicators(points, reference, weights, _front_of(known_fronts, env))
        rows.append({**row, **values})
    names = _indicator_names(SET_INDICATORS, known_fronts)
    return pd.DataFrame(rows, columns=[ENV, "scope", "runs", *names])


def _set_indicators(
    points: np.ndarray,
    reference: tuple[float, ...],
    weights: np.ndarray,
    known_front: np.ndarray | None = None,
) -> dict[str, float]:
    # The indicators of one set of points: its front's size (distinct points, as
    # morl-baselines counts them), hypervolume, expected utility and the front's sparsity;
    # against the env's true front where it has one, as morl-baselines compares the front found.
    front = distinct_front(points)
    values = {
        "cardinality": len(front),
        "hypervolume": hypervolume(points, reference),
        "expected_utility": expected_utility(points, weights),
        "sparsity": sparsity(front),
    }
    if known_front is not None:
        best = hypervolume(known_front, reference)
        values["igd"] = inverted_generational_distance(front, known_front)
        values["maximum_utility_loss"] = maximum_utility_loss(front, known_front, weights)
        values["hypervolume_fraction"] = values["hypervolume"] / best if best > 0 else math.nan
    return values


def _front_of(known_fronts: dict[str, np.ndarray] | None, env: str) -> np.ndarray | None:
    return None if known_fronts is None else known_fronts.get(env)


def _indicator_names(names: tuple[str, ...], known_fronts: dict | None) -> tuple[str, ...]:
    # The columns against a true front exist where the analysis has one for some env.
    return (*names, *KNOWN_FRONT_INDICATORS) if known_fronts else names


def _configurations(frame: pd.DataFrame) -> list[tuple[tuple[str, str, str, str], pd.DataFrame]]:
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

    columns = [mean_column(o) for o in objectives]
    finished = finished_runs(summary, objectives)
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


SEED_INDICATORS = ("hypervolume", "expected_utility", "cardinality", "sparsity")


def seed_indicators(
    summary: pd.DataFrame,
    objectives: tuple[str, ...],
    reference: tuple[float, ...],
    weights: np.ndarray,
    known_fronts: dict[str, np.ndarray] | None = None,
) -> pd.DataFrame:
    """Hypervolume, expected utility, cardinality and sparsity of each seed's own front (the
    runs of one seed, one per configuration), overall and per agent, summarised over the seeds:
    mean, bootstrap 95% interval of the mean and interquartile mean (``morl.seed_analysis``).
    With ``known_fronts`` (an env's true front, by env label), also the indicators against it
    (``KNOWN_FRONT_INDICATORS``; NaN for an env without one)."""
    import pandas as pd

    columns = [mean_column(o) for o in objectives]
    rows = []
    indicator_names = _indicator_names(SEED_INDICATORS, known_fronts)
    for env, scope, frame in _scopes(finished_runs(summary, objectives)):
        per_seed: dict[str, list[float]] = {name: [] for name in indicator_names}
        known_front = _front_of(known_fronts, env)
        for _, runs in frame.groupby("seed", sort=True):
            values = _set_indicators(runs[columns].to_numpy(), reference, weights, known_front)
            for name in indicator_names:
                per_seed[name].append(float(values.get(name, math.nan)))
        row: dict[str, Any] = {ENV: env, "scope": scope, "seeds": len(per_seed["cardinality"])}
        for name, seed_values in per_seed.items():
            row.update(over_seeds(seed_values).as_row(name))
        rows.append(row)
    names = [ENV, "scope", "seeds"]
    for name in indicator_names:
        names += [f"{name}_{part}" for part in ("mean", "ci_low", "ci_high", "iqm")]
    return pd.DataFrame(rows, columns=names)


def normalised(
    summary: pd.DataFrame, objectives: tuple[str, ...], scale: dict[str, Any]
) -> pd.DataFrame:
    """``summary`` with each objective's mean return scaled by ``scale``'s bounds:
    (value - low) / (high - low), so that the bounds map to 0 and 1."""
    scaled = summary.copy()
    for name, low, high in zip(objectives, scale["low"], scale["high"], strict=True):
        scaled[mean_column(name)] = (scaled[mean_column(name)] - low) / (high - low)
    return scaled


def policy_fronts(points: pd.DataFrame, objectives: tuple[str, ...]) -> pd.DataFrame:
    """Each multi-policy run's policies (a row per weight of its front) with their undiscounted
    and discounted mean returns side by side, and whether each policy is on its run's front by
    either: ``on_front`` (the undiscounted returns, which the other tables and the figures use)
    and ``on_discounted_front`` (the returns discounted by the agent's gamma, which it
    optimises and which morl-baselines reports). Empty where there is no multi-policy run; a
    run evaluated before discounted returns were recorded gets NaN for the second."""
    import pandas as pd

    plain = [mean_column(o) for o in objectives]
    discounted = [f"discounted_{column}" for column in plain]
    keep = [ENV, "run_id", "agent", "seed", POLICY, "discount", *plain, *discounted]
    empty = pd.DataFrame(columns=[*keep, "on_front", "on_discounted_front"])
    if POLICY not in points.columns:
        return empty
    done = finished_runs(points, objectives)
    multi = done[done[POLICY].fillna("") != ""]
    parts = []
    for _, run in multi.groupby("run_id", sort=True):
        part = run.reindex(columns=keep).copy()
        part["on_front"] = False
        part.iloc[non_dominated(run[plain].to_numpy()), part.columns.get_loc("on_front")] = True
        values = run[discounted].to_numpy(dtype=np.float64)
        if np.isfinite(values).all():
            on_discounted = np.zeros(len(run), dtype=bool)
            on_discounted[non_dominated(values)] = True
            part["on_discounted_front"] = on_discounted
        else:
            part["on_discounted_front"] = math.nan
        parts.append(part)
    if not parts:
        return empty
    return pd.concat(parts, ignore_index=True)
