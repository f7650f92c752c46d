"""A multi-policy run against a linear sweep at equal steps, seed by seed, from a study's analysis.

Reads a results folder that ``morl pareto`` has analysed (``points.csv``: one point per weight
of each multi-policy run, one per sweep run) and the study's ``pareto`` section (objectives,
reference point, utility partitions). For each seed it prints, per side, the distinct points of
its front, how many land (their mean ``--landing`` return > 0; the best mean beside it), how
many lie inside the reference box (a point outside it adds no hypervolume), the hypervolume and
the expected utility; then the ratio of the multi-policy side's hypervolume to the sweep's. The
verdicts below the table are computed from those rows. The goals: the hypervolume ratio >=
``HV_GOAL``, both as the median of the seeds' ratios and as the ratio of the mean
hypervolumes; and at least ``LAND_GOAL`` of the multi-policy run's weights landing, on the
median seed.

    .venv/bin/python benchmarks/multi_policy_vs_sweep.py results/gpi_ls_vs_sweep
"""

from __future__ import annotations

import argparse
import statistics
from pathlib import Path

import numpy as np
import pandas as pd

from morl import scalarizers
from morl.fronts import mean_column
from morl.pareto import distinct_front, expected_utility, hypervolume
from morl.study.validate import load_study

HV_GOAL = 1.0  # the multi-policy run's hypervolume against the sweep's, median over seeds
LAND_GOAL = 0.5  # the share of its weights whose policy lands


def side_row(points: np.ndarray, landing: np.ndarray, reference: np.ndarray, weights) -> dict:
    """One side's figures on one seed: ``points`` [n, d] (one per weight or run)."""
    inside = np.all(points > reference, axis=1)
    return {
        "points": len(distinct_front(points)) if len(points) else 0,
        "evaluated": len(points),
        "land": int(np.sum(landing > 0)),
        "best_landing": float(np.max(landing)) if len(landing) else float("nan"),
        "inside": int(np.sum(inside)),
        "hv": hypervolume(points, reference) if len(points) else 0.0,
        "eu": expected_utility(points, weights) if len(points) else float("nan"),
    }


def main() -> None:
    """Print the per-seed table and the computed verdicts."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("results", type=Path, help="an analysed study's results folder")
    parser.add_argument("--landing", default="landing", help="the objective a landing lifts")
    args = parser.parse_args()

    pareto = load_study(args.results / "study.yaml").study.pareto
    objectives = list(pareto.objectives)
    reference = np.asarray(pareto.reference, dtype=float)
    weights = np.asarray(scalarizers.simplex_grid(len(objectives), pareto.utility_partitions))
    frame = pd.read_csv(args.results / "points.csv", keep_default_na=False)
    frame = frame[frame["status"] == "done"]
    columns = [mean_column(o) for o in objectives]
    multi = frame[frame["policy"] != ""]
    sweep = frame[frame["policy"] == ""]
    (method,) = sorted(set(multi["agent"]))

    print(
        f"| seed | sweep: runs / front points / land (best mean {args.landing}) / inside the "
        f"reference / HV | {method}: weights / front points / land (best) / inside / HV | "
        f"{method} / sweep HV |"
    )
    print("| --- | --- | --- | --- |")
    rows = []
    for seed in sorted(set(frame["seed"])):
        sides = [
            side_row(
                part[columns].to_numpy(float),
                part[mean_column(args.landing)].to_numpy(float),
                reference,
                weights,
            )
            for part in (sweep[sweep["seed"] == seed], multi[multi["seed"] == seed])
        ]
        # A sweep with no point inside the reference box has no hypervolume: any positive
        # hypervolume is infinitely many times it.
        ratio = (
            sides[1]["hv"] / sides[0]["hv"]
            if sides[0]["hv"] > 0
            else (float("inf") if sides[1]["hv"] > 0 else float("nan"))
        )
        rows.append((seed, *sides, ratio))
        cells = [
            f"{s['evaluated']} / {s['points']} / {s['land']} ({s['best_landing']:.0f}) / "
            f"{s['inside']} / {s['hv']:.4g}"
            for s in sides
        ]
        print(f"| {seed} | {cells[0]} | {cells[1]} | {ratio:.3g} |")

    ratio = statistics.median(r[3] for r in rows if not np.isnan(r[3]))
    hv = [statistics.median(r[i]["hv"] for r in rows) for i in (1, 2)]
    mean_hv = [statistics.mean(r[i]["hv"] for r in rows) for i in (1, 2)]
    mean_ratio = mean_hv[1] / mean_hv[0] if mean_hv[0] > 0 else float("inf")
    land_share = statistics.median(r[2]["land"] / r[2]["evaluated"] for r in rows)
    eu = [statistics.median(r[i]["eu"] for r in rows) for i in (1, 2)]
    print()
    print(
        f"- HV, median over seeds: sweep {hv[0]:.4g}, {method} {hv[1]:.4g}; mean over seeds: "
        f"sweep {mean_hv[0]:.4g}, {method} {mean_hv[1]:.4g} (ratio {mean_ratio:.3g})"
    )
    print(
        f"- EU over {len(weights)} weights, median over seeds: sweep {eu[0]:.4g}, "
        f"{method} {eu[1]:.4g}"
    )
    # Met only where the median of the seeds' ratios and the ratio of the mean hypervolumes
    # agree: one seed's single point inside the reference box can sway either alone.
    verdict = "met" if min(ratio, mean_ratio) >= HV_GOAL else "not met"
    print(
        f"- HV ratio {method} / sweep: median of the seeds' ratios {ratio:.3g}, ratio of the "
        f"means {mean_ratio:.3g} (goal >= {HV_GOAL} by both: {verdict})"
    )
    verdict = "met" if land_share >= LAND_GOAL else "not met"
    print(
        f"- share of {method}'s weights that land, median over seeds: {land_share:.2f} "
        f"(goal >= {LAND_GOAL}: {verdict})"
    )


if __name__ == "__main__":
    main()
