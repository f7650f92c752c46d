"""GPI-LS settings on deep-sea-treasure, tried on held-out seeds: how many of the true convex
front's 10 treasures one run's GPI policy reaches, and under how many weights it loops.

One run of morl's ``gpi_ls`` preset with the given overrides (a JSON object; ``"agent"`` picks
another preset, e.g. ``envelope``; ``"env_kwargs"`` the env's, e.g. ``{"float_state": true}`` or
``{"one_hot_observation": true}``), evaluated under 100 equally spaced weights, one episode
each (the env is deterministic). Prints one JSON line: the training wall time, the true
front's points found, whether the two extreme treasures (0.7 at -1 and 23.7 at -19) are among
them, and how many weights' episodes ran to the 100-step time limit.

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/gpi_ls_dst_settings.py TAG SEED STEPS '{"target_update_every": 200}'
    .venv/bin/python benchmarks/gpi_ls_dst_settings.py --table LOG   # a log of those lines

Held-out seeds (100, 101) only: the settings are not chosen on the seeds any result reports.
"""

from __future__ import annotations

import json
import sys
import tempfile
import time

import numpy as np

from morl.agents.checkpoint import load_agent
from morl.envs.adapters import make_env
from morl.policy_front import evaluate_front
from morl.train import TrainConfig, train
from morl.weight_layout import equally_spaced_weights

ENV = "deep-sea-treasure-v0"
TIME_LIMIT = 100


def table(log: str) -> None:
    """Print the records of a JSON-lines log (this script's output, one line a run) as one
    markdown row per tag: its settings, steps, and per seed the true front's points found,
    whether both extremes are among them, and the weights that loop; then how many seeds found
    both extremes, and the training wall times."""
    groups: dict[str, list[dict]] = {}
    for line in open(log, encoding="utf-8"):
        if line.strip():
            record = json.loads(line)
            groups.setdefault(record["tag"], []).append(record)
    print(
        "| tag | settings (beyond the preset) | steps | per seed: points / both extremes / loops "
        "| seeds with both | train s |"
    )
    print("| --- | --- | --- | --- | --- | --- |")
    for tag, records in groups.items():
        first = records[0]
        settings = {
            **first["overrides"],
            **({"env_kwargs": first["env_kwargs"]} if first.get("env_kwargs") else {}),
        }
        seeds = ", ".join(
            f"{r['seed']}: {r['found']} / {'yes' if all(r['extremes']) else 'no'} / {r['loops']}"
            for r in records
        )
        both = sum(all(r["extremes"]) for r in records)
        walls = [r["wall"] for r in records]
        print(
            f"| {tag} | `{json.dumps(settings, sort_keys=True)}` | {first['steps']} | {seeds} "
            f"| {both} of {len(records)} | {min(walls):.0f} to {max(walls):.0f} |"
        )


def main() -> None:
    """Train, evaluate, print the JSON line (or, with ``--table LOG``, tabulate a log)."""
    if sys.argv[1] == "--table":
        table(sys.argv[2])
        return
    tag, seed, steps = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    overrides = json.loads(sys.argv[4]) if len(sys.argv) > 4 else {}
    agent = overrides.pop("agent", "gpi_ls")
    env_kwargs = overrides.pop("env_kwargs", {})
    config = TrainConfig(
        env_id=ENV,
        env_kwargs=env_kwargs,
        agent=agent,
        scalarizer={"name": "linear", "params": {"weights": [1.0, 1.0]}},
        seed=seed,
        steps=steps,
        overrides=overrides,
        eval_every=0,
        eval_episodes=1,
    )
    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as folder:
        result = train(config, out_dir=folder, progress=False)
        learner, _ = load_agent(result.checkpoint)
    wall = time.perf_counter() - start
    weights = equally_spaced_weights(2, 100)
    front = evaluate_front(learner, ENV, env_kwargs or None, ("treasure", "time"), weights, 1, 0)
    points = [tuple(p) for p in front[["mean_treasure", "mean_time"]].round(1).to_numpy()]
    true = {tuple(p) for p in np.round(make_env(ENV).unwrapped.pareto_front(gamma=1.0), 1)}
    found = sorted(set(points) & true)
    record = {
        "tag": tag,
        "seed": seed,
        "steps": steps,
        "overrides": overrides,
        "env_kwargs": env_kwargs,
        "wall": round(wall, 1),
        "found": len(found),
        "extremes": [(0.7, -1.0) in found, (23.7, -19.0) in found],
        "loops": sum(1 for p in points if p[1] <= -TIME_LIMIT),
        "points": found,
    }
    print(json.dumps(record))


if __name__ == "__main__":
    main()
