"""Steps per second of the lander with random actions, resets included, against its peers.

Compares ``morl/MOLunarLander-v0`` with Gymnasium's ``LunarLander-v3`` (Box2D) and MO-Gymnasium's
``mo-lunar-lander-v3``, alternating between them round by round, and reports the median of the
rounds and the ratios. Needs the ``bench`` extra (``gymnasium[box2d]``, ``mo-gymnasium``).

    OMP_NUM_THREADS=1 flock /tmp/morl-bench.lock .venv/bin/python benchmarks/env_speed.py
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

import morl.envs  # noqa: E402, F401  (registers the ids)

PEERS = {
    "morl/MOLunarLander-v0": "morl (pymunk)",
    "LunarLander-v3": "gymnasium (Box2D)",
    "mo-lunar-lander-v3": "mo-gymnasium (Box2D)",
}


def make(env_id: str) -> gym.Env:
    if env_id.startswith("mo-"):
        import mo_gymnasium  # noqa: F401  (registers its ids)
    # The same wrappers for every peer: TimeLimit and OrderEnforcing, no passive checker.
    return gym.make(env_id, disable_env_checker=True)


def steps_per_second(env: gym.Env, actions: list[int], seed: int) -> float:
    """Time ``len(actions)`` steps of ``env``, resetting whenever an episode ends."""
    env.reset(seed=seed)
    start = time.perf_counter()
    for action in actions:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
    return len(actions) / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=50_000, help="steps per round and env")
    parser.add_argument("--rounds", type=int, default=5, help="alternating rounds")
    args = parser.parse_args()

    rng = np.random.default_rng(0)
    envs = {env_id: make(env_id) for env_id in PEERS}
    rates: dict[str, list[float]] = {env_id: [] for env_id in PEERS}
    for round_index in range(args.rounds):
        actions = rng.integers(0, 4, size=args.steps).tolist()
        for env_id, env in envs.items():
            rates[env_id].append(steps_per_second(env, actions, seed=round_index))
    medians = {env_id: statistics.median(values) for env_id, values in rates.items()}
    reference = medians["LunarLander-v3"]
    print(f"random actions, resets included; {args.rounds} rounds x {args.steps} steps")
    print(f"{'env':<24} {'median steps/s':>15} {'min':>10} {'max':>10} {'vs gymnasium':>13}")
    for env_id, label in PEERS.items():
        values = rates[env_id]
        print(
            f"{label:<24} {medians[env_id]:>15,.0f} {min(values):>10,.0f} {max(values):>10,.0f}"
            f" {medians[env_id] / reference:>12.2f}x"
        )
    ours = medians["morl/MOLunarLander-v0"]
    print(f"ratio morl / gymnasium:    {ours / reference:.2f}")
    print(f"ratio morl / mo-gymnasium: {ours / medians['mo-lunar-lander-v3']:.2f}")
    # The peers of one round ran back to back, under the same load from other jobs; the ratio
    # within a round is less sensitive to load that changes between rounds.
    paired = [
        ours_rate / gym_rate
        for ours_rate, gym_rate in zip(
            rates["morl/MOLunarLander-v0"], rates["LunarLander-v3"], strict=True
        )
    ]
    print(
        f"morl / gymnasium within each round: {', '.join(f'{r:.2f}' for r in paired)}"
        f" (median {statistics.median(paired):.2f})"
    )


if __name__ == "__main__":
    main()
