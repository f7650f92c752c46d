"""The front of a multi-policy run: its greedy policy under each of a set of equally spaced
weights, evaluated on the same episodes.

A multi-policy agent (Envelope: ``multi_policy`` on its class, ``envelope`` in its config)
holds one policy per linear weight vector. ``morl pareto`` evaluates each finished such run
under ``pareto.policy_weights`` weights, ``pareto.policy_episodes`` episodes each, caches the
result in the run's folder (``front.csv``), and lets every weight's policy be one point of the
study's analysis beside the single-policy runs (``policy_points``).
"""

from __future__ import annotations

import functools
import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    import pandas as pd

FRONT_FILE = "front.csv"
POLICY = "policy"  # the column that names a point's weights; empty for a single-policy run
# Summary columns of a multi-policy run's own evaluation (under its default weights) that no
# weight's point shares: cleared on the points.
DEFAULT_WEIGHT_ONLY = ("utility_std", "gymnasium_score", "solved_", "episodes_to_solve")
# The seed of the energy method's layout of the weights, morl-baselines' own. The layout also
# depends on pymoo's release: from 0.6.1.6 on it differs from the 0.6.1.5 that morl-baselines'
# venv needs (up to 0.002 apart in 2-D, 0.05 in 3-D, 0.11 in 4-D, measured with
# benchmarks/indicator_agreement.py's recorded weights), so the benchmarks against it evaluate
# both sides under its weights.
WEIGHT_LAYOUT_SEED = 42


def equally_spaced_weights(num_objectives: int, count: int) -> np.ndarray:
    """``count`` weight vectors spread evenly over the ``num_objectives``-simplex (pymoo's
    Riesz s-energy reference directions, seeded), float64 ``[count, d]``, each summing to 1."""
    if num_objectives < 1 or count < 1:
        raise ValueError(
            f"equally_spaced_weights({num_objectives}, {count}): expected num_objectives >= 1 "
            "and count >= 1"
        )
    if num_objectives == 1:
        return np.ones((count, 1))
    if count == 1:
        return np.full((1, num_objectives), 1.0 / num_objectives)
    return _energy_directions(num_objectives, count).copy()


@functools.lru_cache(maxsize=32)
def _energy_directions(num_objectives: int, count: int) -> np.ndarray:
    # The energy method optimises the layout (seconds for a few dozen points in 4-D): once.
    from pymoo.util.ref_dirs import get_reference_directions

    weights = get_reference_directions("energy", num_objectives, count, seed=WEIGHT_LAYOUT_SEED)
    weights = np.clip(np.asarray(weights, dtype=np.float64), 0.0, None)
    return weights / weights.sum(axis=1, keepdims=True)


def evaluate_front(
    agent: Any,
    env_id: str,
    env_kwargs: dict[str, Any] | None,
    objectives: tuple[str, ...],
    weights: np.ndarray,
    episodes: int,
    seed: int,
) -> pd.DataFrame:
    """The mean vector return (and discounted return, by the agent's gamma) of ``agent``'s
    greedy policy under each row of ``weights``; every weight plays the same ``episodes``
    episodes (the evaluation episodes of ``seed``), all weights stepped together.

    Returns one row per weight: ``policy`` (its label), ``weight_<objective>``,
    ``mean_<objective>``, ``std_<objective>``, ``discounted_mean_<objective>``, ``utility_mean``
    (the weight's own w . mean) and ``episodes``.
    """
    import pandas as pd

    from morl.evaluate import evaluate_episodes_together

    weights = np.asarray(weights, dtype=np.float32)
    discount = float(agent.config.gamma)

    def greedy(obs: np.ndarray) -> np.ndarray:
        return agent.greedy_actions(obs, weights)

    results = evaluate_episodes_together(
        env_id, env_kwargs, greedy, episodes, [seed] * len(weights), discount=discount
    )
    rows = []
    for w, result in zip(weights.astype(np.float64), results, strict=True):
        mean = result.returns.mean(axis=0)
        row: dict[str, Any] = {POLICY: policy_label(w), "episodes": episodes}
        for index, name in enumerate(objectives):
            row[f"weight_{name}"] = float(w[index])
            row[f"mean_{name}"] = float(mean[index])
            row[f"std_{name}"] = float(result.returns[:, index].std())
            row[f"discounted_mean_{name}"] = float(result.discounted_returns[:, index].mean())
        row["utility_mean"] = float(mean @ w)
        row["discount"] = discount
        rows.append(row)
    return pd.DataFrame(rows)


def policy_label(weights: np.ndarray) -> str:
    """A point's label: its weights, e.g. ``w=(0.25,0.25,0.50)``."""
    return "w=(" + ",".join(f"{float(w):.3f}" for w in weights) + ")"


def run_front(
    directory: Path,
    env_id: str,
    env_kwargs: dict[str, Any] | None,
    objectives: tuple[str, ...],
    count: int,
    episodes: int,
    seed: int,
) -> pd.DataFrame:
    """The front of the finished multi-policy run in ``directory``: read from its
    ``front.csv`` when that was taken with these settings, else evaluated from its checkpoint
    and written there (atomically)."""
    import pandas as pd

    from morl.agents.checkpoint import load_agent
    from morl.io import atomic_write_text

    path = directory / FRONT_FILE
    settings = {"weights": count, "episodes": episodes, "seed": seed}
    settings_path = directory / "front.json"
    if path.is_file() and settings_path.is_file():
        if json.loads(settings_path.read_text()) == settings:
            return pd.read_csv(path)
    agent, _ = load_agent(directory / "checkpoint.pt")
    weights = equally_spaced_weights(len(objectives), count)
    front = evaluate_front(agent, env_id, env_kwargs, objectives, weights, episodes, seed)
    atomic_write_text(path, front.to_csv(index=False))
    atomic_write_text(settings_path, json.dumps(settings) + "\n")
    return front


def is_multi_policy(preset: str, overrides: dict[str, Any]) -> bool:
    """Whether runs of ``preset`` with ``overrides`` hold a policy per weight (Envelope,
    GPI-LS)."""
    from morl.agents import make_config

    return bool(getattr(make_config(preset, overrides), "weight_conditioned", False))


def policy_points(summary: pd.DataFrame, fronts: dict[str, pd.DataFrame]) -> pd.DataFrame:
    """The points of the Pareto analysis: every summary row, except that a multi-policy run's
    row gives way to one row per weight of its front (``fronts``, by run id), each labelled
    in the ``policy`` column (empty for single-policy runs)."""
    import pandas as pd

    points = summary.copy()
    points[POLICY] = ""
    if not fronts:
        return points
    parts = []
    for _, row in points.iterrows():
        front = fronts.get(row["run_id"])
        if front is None:
            parts.append(row.to_frame().T)
            continue
        expanded = pd.DataFrame([row] * len(front)).reset_index(drop=True)
        # What the run's own (default-weight) evaluation measured is not the weights' points.
        for column in expanded.columns:
            if column.startswith(DEFAULT_WEIGHT_ONLY):
                expanded[column] = float("nan")
        for column in front.columns:
            expanded[column] = front[column].to_numpy()
        parts.append(expanded)
    return pd.concat(parts, ignore_index=True).infer_objects()
