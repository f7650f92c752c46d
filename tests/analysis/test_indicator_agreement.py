"""morl's multi-policy indicators against morl-baselines' ``performance_indicators`` on the same
points: the peer's answers were recorded by ``benchmarks/indicator_agreement.py`` in its own
venv (``make peers``), which CI does not build."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from morl.pareto import (
    distinct_front,
    expected_utility,
    hypervolume,
    inverted_generational_distance,
    maximum_utility_loss,
    sparsity,
)

RECORDED = Path(__file__).parent / "data" / "morl_baselines_indicators.json"
CASES = json.loads(RECORDED.read_text())["cases"]


def _rows(array) -> list[tuple[float, ...]]:
    return sorted(tuple(row) for row in np.asarray(array, dtype=float))


@pytest.mark.parametrize("case", CASES, ids=lambda c: f"{len(c['reference'])}d-{len(c['points'])}")
def test_each_indicator_equals_morl_baselines_on_the_same_points(case):
    points, known = np.asarray(case["points"]), np.asarray(case["known_front"])
    weights = np.asarray(case["weights"])
    front = distinct_front(points)
    # The same front (filter_pareto_dominated drops dominated points and repeats, as ours does).
    assert _rows(front) == _rows(case["front"])
    assert len(front) == case["cardinality"]
    assert hypervolume(points, case["reference"]) == pytest.approx(case["hypervolume"], rel=1e-12)
    assert expected_utility(front, weights) == pytest.approx(case["expected_utility"], rel=1e-12)
    assert sparsity(front) == pytest.approx(case["sparsity"], rel=1e-12)
    assert inverted_generational_distance(front, known) == pytest.approx(case["igd"], rel=1e-12)
    assert maximum_utility_loss(front, known, weights) == pytest.approx(
        case["maximum_utility_loss"], rel=1e-12, abs=1e-12
    )
