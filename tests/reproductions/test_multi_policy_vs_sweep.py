"""benchmarks/multi_policy_vs_sweep.py's figures of one side on one seed, on hand-made points."""

import sys

import numpy as np
from repo_paths import BENCHMARKS

sys.path.insert(0, str(BENCHMARKS))

from multi_policy_vs_sweep import side_row  # noqa: E402


def test_a_side_counts_its_landings_the_points_inside_the_box_and_their_volume():
    reference = np.array([-101.0, -101.0])
    # (landing, fuel): one lands frugally, one crashes frugally, one lands burning past the
    # reference (no volume), and a duplicate of the first.
    points = np.array([[40.0, -50.0], [-100.0, -10.0], [100.0, -300.0], [40.0, -50.0]])
    row = side_row(points, points[:, 0], reference, np.array([[0.5, 0.5]]))
    assert row["evaluated"] == 4
    assert row["land"] == 3 and row["best_landing"] == 100.0
    assert row["inside"] == 3
    # (40, -50) boxes 141 x 51; (-100, -10) adds the strip 1 x (91 - 51) above it.
    assert row["hv"] == 141 * 51 + 1 * 40
    assert row["eu"] == max(0.5 * 40 - 0.5 * 50, 0.5 * -100 - 0.5 * 10, 0.5 * 100 - 0.5 * 300)
    # The front: the three distinct points are mutually non-dominated.
    assert row["points"] == 3
