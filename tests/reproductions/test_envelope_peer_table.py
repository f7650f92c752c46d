"""The Envelope benchmark's table: the share of a run's hypervolume held by its best point."""

import json
import sys
from pathlib import Path

import pytest
from repo_paths import BENCHMARKS

sys.path.insert(0, str(BENCHMARKS))

from envelope_peer import REFERENCE, largest_point_share, print_table  # noqa: E402

from morl.pareto import hypervolume  # noqa: E402


def _offset(*gains: float) -> list[float]:
    # A point this far above the reference point on each objective.
    return [r + g for r, g in zip(REFERENCE, gains, strict=True)]


def test_share_of_one_point_and_of_two_overlapping_boxes() -> None:
    alone = [_offset(2, 3, 1, 1)]  # a box of 6
    assert largest_point_share(alone, hypervolume(alone, REFERENCE)) == pytest.approx(1.0)
    # Two boxes of 6 and 4 that share a box of 2 (2 x 1 x 1 x 1): the union is 8.
    pair = [_offset(2, 3, 1, 1), _offset(4, 1, 1, 1)]
    total = hypervolume(pair, REFERENCE)
    assert total == pytest.approx(8.0)
    assert largest_point_share(pair, total) == pytest.approx(6.0 / 8.0)
    # A point below the reference on one objective spans no box.
    below = [_offset(2, 3, 1, 1), _offset(50, 50, 50, -1)]
    assert largest_point_share(below, 6.0) == pytest.approx(1.0)
    assert largest_point_share([_offset(-1, 1, 1, 1)], 0.0) == 0.0


def test_table_has_one_row_per_result_file(tmp_path: Path, capsys) -> None:
    record = {
        "train_cpu_seconds": 12.3,
        "undiscounted": {
            "hypervolume": 8.0,
            "expected_utility": 1.5,
            "points": [_offset(2, 3, 1, 1), _offset(4, 1, 1, 1)],
        },
        "discounted": {"hypervolume": 9.0, "expected_utility": 0.5, "points": []},
    }
    for name in ("envelope-morl-seed0", "envelope-morl-baselines-seed0"):
        (tmp_path / f"{name}.json").write_text(json.dumps(record))
    print_table(tmp_path)
    rows = capsys.readouterr().out.strip().splitlines()
    assert len(rows) == 4  # header, rule, two runs
    assert rows[2].startswith("| envelope-morl-baselines-seed0 | 12 | 8 | 1.50 | 0.75 |")
