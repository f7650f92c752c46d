"""The front of a multi-policy run: its greedy policy under each of a set of equally spaced
weights, evaluated on the same episodes.

A multi-policy agent (Envelope: ``multi_policy`` on its class, ``envelope`` in its config)
holds one policy per linear weight vector. ``morl pareto`` evaluates each finished such run
under ``pareto.policy_weights`` weights, ``pareto.policy_episodes`` episodes each, caches the
result in the run's folder (``front.csv``), and lets every weight's policy be one point of the
study's analysis beside the single-policy runs (``policy_points``).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from morl.weight_layout import equally_spaced_weights

if TYPE_CHECKING:
    import pandas as pd

FRONT_FILE = "front.csv"
POLICY = "policy"  # the column that names a point's weights; empty for a single-policy run
# Summary columns of a multi-policy run's own evaluation (under its default weights) that no
# weight's point shares: cleared on the points.
DEFAULT_WEIGHT_ONLY = ("utility_std", "gymnasium_score", "solved_", "episodes_to_solve")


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
