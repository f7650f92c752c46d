"""Record morl-baselines' multi-policy indicators on fixed sets of points, for
``tests/analysis/test_indicator_agreement.py`` to hold morl's indicators to.

morl-baselines lives in its own venv (``make peers``), which CI does not build, so its answers
are recorded once here, with the points they were computed on:

    .venv-peers/bin/python benchmarks/indicator_agreement.py

writes ``tests/analysis/data/morl_baselines_indicators.json``: for each case, the points (a
front found), a known front, a reference point and weights (morl-baselines' own
``equally_spaced_weights``), and its ``filter_pareto_dominated`` front with its
``hypervolume``, ``expected_utility``, ``cardinality``, ``sparsity``, ``igd`` and
``maximum_utility_loss`` of that front.
"""

from __future__ import annotations

import json
from importlib.metadata import version
from pathlib import Path

import numpy as np

OUT = Path(__file__).resolve().parent.parent / "tests/analysis/data/morl_baselines_indicators.json"


def cases() -> list[dict]:
    """Fronts in 2 to 4 objectives: random points (with duplicates and dominated ones), and
    deep-sea-treasure's true front with some of its points left out."""
    rng = np.random.default_rng(2026)
    out = []
    for dim, count in ((2, 12), (3, 20), (4, 25)):
        # Half on a sphere's positive orthant (many mutually non-dominated points), half inside.
        directions = np.abs(rng.standard_normal((count, dim)))
        sphere = 10.0 * directions / np.linalg.norm(directions, axis=1, keepdims=True)
        inside = sphere * rng.uniform(0.3, 1.0, size=(count, 1))
        points = np.round(np.where((np.arange(count) % 2 == 0)[:, None], sphere, inside), 3)
        points = np.vstack([points, points[:3]])  # duplicates, as a multi-policy run's weights give
        known = np.round(rng.uniform(5.0, 12.0, size=(8, dim)), 3)
        out.append({"points": points, "known": known, "reference": np.full(dim, -6.0)})
    treasure = np.array(
        [[0.7, -1], [8.2, -3], [11.5, -5], [14, -7], [15.1, -8], [16.1, -9], [19.6, -13],
         [20.3, -14], [22.4, -17], [23.7, -19]]
    )  # fmt: skip
    found = np.vstack([treasure[[0, 1, 3, 6]], [[0.0, -100.0], [5.0, -9.0]]])
    out.append({"points": found, "known": treasure, "reference": np.array([0.0, -25.0])})
    return out


def main() -> None:
    from morl_baselines.common.pareto import filter_pareto_dominated
    from morl_baselines.common.performance_indicators import (
        cardinality,
        expected_utility,
        hypervolume,
        igd,
        maximum_utility_loss,
        sparsity,
    )
    from morl_baselines.common.weights import equally_spaced_weights

    records = []
    for case in cases():
        dim = case["points"].shape[1]
        weights = np.asarray(equally_spaced_weights(dim, 100))
        front = filter_pareto_dominated(case["points"])
        records.append(
            {
                "points": case["points"].tolist(),
                "known_front": case["known"].tolist(),
                "reference": case["reference"].tolist(),
                "weights": weights.tolist(),
                "front": np.asarray(front).tolist(),
                "hypervolume": float(hypervolume(case["reference"], list(front))),
                "expected_utility": float(expected_utility(front, weights_set=weights)),
                "cardinality": int(cardinality(front)),
                "sparsity": float(sparsity(front)),
                "igd": float(igd(known_front=list(case["known"]), current_estimate=list(front))),
                "maximum_utility_loss": float(
                    maximum_utility_loss(front, reference_set=case["known"], weights_set=weights)
                ),
            }
        )
    OUT.parent.mkdir(parents=True, exist_ok=True)
    payload = {
        "source": "benchmarks/indicator_agreement.py, morl-baselines " + version("morl-baselines"),
        "cases": records,
    }
    OUT.write_text(json.dumps(payload, indent=1) + "\n")
    print(f"wrote {len(records)} cases to {OUT}")


if __name__ == "__main__":
    main()
