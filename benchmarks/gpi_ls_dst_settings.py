"""GPI-LS settings on deep-sea-treasure, tried on held-out seeds: how many of the true convex
front's 10 treasures one run's GPI policy reaches, and under how many weights it loops.

One run of morl's ``gpi_ls`` preset with the given overrides (a JSON object; ``"agent"`` picks
another preset, e.g. ``envelope``), evaluated under 100 equally spaced weights, one episode
each (the env is deterministic). Prints one JSON line: the training wall time, the true
front's points found, whether the two extreme treasures (0.7 at -1 and 23.7 at -19) are among
them, and how many weights' episodes ran to the 100-step time limit.

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/gpi_ls_dst_settings.py TAG SEED STEPS '{"target_update_every": 200}'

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


def main() -> None:
    """Train, evaluate, print the JSON line."""
    tag, seed, steps = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    overrides = json.loads(sys.argv[4]) if len(sys.argv) > 4 else {}
    agent = overrides.pop("agent", "gpi_ls")
    config = TrainConfig(
        env_id=ENV,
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
    front = evaluate_front(learner, ENV, None, ("treasure", "time"), weights, 1, 0)
    points = [tuple(p) for p in front[["mean_treasure", "mean_time"]].round(1).to_numpy()]
    true = {tuple(p) for p in np.round(make_env(ENV).unwrapped.pareto_front(gamma=1.0), 1)}
    found = sorted(set(points) & true)
    record = {
        "tag": tag,
        "seed": seed,
        "steps": steps,
        "overrides": overrides,
        "wall": round(wall, 1),
        "found": len(found),
        "extremes": [(0.7, -1.0) in found, (23.7, -19.0) in found],
        "loops": sum(1 for p in points if p[1] <= -TIME_LIMIT),
        "points": found,
    }
    print(json.dumps(record))


if __name__ == "__main__":
    main()
