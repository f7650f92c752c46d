"""Lander steps per second, stepped as one ``LanderBatch`` against the same landers stepped one
by one and against Gymnasium's Box2D ``LunarLander-v3`` in a ``SyncVectorEnv`` of the same count.

Random discrete actions, ended episodes reset in the same step on every side (the batch's
``reset_landers``, ``make_env``'s landers reset in the loop, ``SyncVectorEnv`` in same-step
autoreset mode). The three alternate round by round; the table gives the medians of the rounds,
the ratios, and the floor: the time chipmunk's own step takes per lander (``cpSpaceStep``,
timed call by call in a separate pass over the same actions), which no Python around it can
remove. One process, one core. Needs Box2D (the ``bench`` extra).

    OMP_NUM_THREADS=1 flock /tmp/morl-bench.lock .venv/bin/python benchmarks/lander_batch_speed.py
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from typing import Any

os.environ.setdefault("OMP_NUM_THREADS", "1")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
from gymnasium.vector import AutoresetMode, SyncVectorEnv  # noqa: E402

import morl.envs  # noqa: E402, F401  (registers the ids)
from morl.envs import lander_batch  # noqa: E402
from morl.envs.adapters import make_env  # noqa: E402
from morl.envs.lander_batch import LanderBatch  # noqa: E402


def batch_rate(count: int, actions: np.ndarray, seed: int) -> float:
    """Lander-steps per second of one ``LanderBatch``."""
    batch = LanderBatch(count)
    batch.reset(seeds=range(seed * count, (seed + 1) * count))
    start = time.perf_counter()
    for row in actions:
        _, _, terminated, truncated = batch.step(row)
        ended = np.flatnonzero(terminated | truncated)
        if len(ended):
            batch.reset_landers(ended)
    return actions.size / (time.perf_counter() - start)


def one_by_one_rate(count: int, actions: np.ndarray, seed: int) -> float:
    """Lander-steps per second of ``count`` ``make_env`` landers stepped in a loop."""
    envs = [make_env("morl/MOLunarLander-v0") for _ in range(count)]
    for i, env in enumerate(envs):
        env.reset(seed=seed * count + i)
    rows = actions.tolist()
    start = time.perf_counter()
    for row in rows:
        for env, action in zip(envs, row, strict=True):
            _, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                env.reset()
    return actions.size / (time.perf_counter() - start)


def box2d_rate(count: int, actions: np.ndarray, seed: int) -> float:
    """Lander-steps per second of Gymnasium's Box2D lander in a same-step ``SyncVectorEnv``."""
    envs = SyncVectorEnv(
        [lambda: gym.make("LunarLander-v3", disable_env_checker=True) for _ in range(count)],
        autoreset_mode=AutoresetMode.SAME_STEP,
    )
    envs.reset(seed=seed * count)
    start = time.perf_counter()
    for row in actions:
        envs.step(row)
    rate = actions.size / (time.perf_counter() - start)
    envs.close()
    return rate


class _TimedChipmunk:
    """chipmunk's functions, with ``cpSpaceStep`` timed call by call."""

    def __init__(self, lib: Any) -> None:
        self._lib = lib
        self.seconds = 0.0
        self.calls = 0

    def __getattr__(self, name: str) -> Any:
        return getattr(self._lib, name)

    def cpSpaceStep(self, space: Any, dt: float) -> None:  # noqa: N802 (chipmunk's name)
        start = time.perf_counter()
        self._lib.cpSpaceStep(space, dt)
        self.seconds += time.perf_counter() - start
        self.calls += 1


def chipmunk_floor(count: int, actions: np.ndarray) -> float:
    """Seconds a lander-step spends inside chipmunk's step, over the batch's trajectories."""
    timed = _TimedChipmunk(lander_batch._cp)
    lander_batch._cp = timed
    try:
        batch_rate(count, actions, seed=0)
    finally:
        lander_batch._cp = timed._lib
    return timed.seconds / timed.calls


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--counts", default="1,8,64,256", help="numbers of landers")
    parser.add_argument("--lander-steps", type=int, default=64_000, help="per round and side")
    parser.add_argument("--rounds", type=int, default=5, help="alternating rounds")
    args = parser.parse_args()

    sides = {"batch": batch_rate, "one by one": one_by_one_rate, "Box2D vector": box2d_rate}
    print(
        f"random actions, same-step resets; {args.rounds} rounds x {args.lander_steps} "
        "lander-steps per side; lander-steps per second, medians of the rounds"
    )
    header = (
        f"{'landers':>7} {'batch':>9} {'one by one':>11} {'Box2D vector':>13} "
        f"{'batch/one':>10} {'batch/Box2D':>12} {'chipmunk us':>12} {'ceiling/Box2D':>14}"
    )
    print(header)
    for count in (int(value) for value in args.counts.split(",")):
        rng = np.random.default_rng(count)
        steps = max(1, args.lander_steps // count)
        rates: dict[str, list[float]] = {side: [] for side in sides}
        for round_index in range(args.rounds):
            actions = rng.integers(0, 4, size=(steps, count))
            for side, rate in sides.items():
                rates[side].append(rate(count, actions, seed=round_index))
        medians = {side: statistics.median(values) for side, values in rates.items()}
        floor = chipmunk_floor(count, rng.integers(0, 4, size=(steps, count)))
        print(
            f"{count:>7} {medians['batch']:>9,.0f} {medians['one by one']:>11,.0f} "
            f"{medians['Box2D vector']:>13,.0f} "
            f"{medians['batch'] / medians['one by one']:>9.2f}x "
            f"{medians['batch'] / medians['Box2D vector']:>11.2f}x "
            f"{floor * 1e6:>12.2f} {1.0 / floor / medians['Box2D vector']:>13.2f}x"
        )


if __name__ == "__main__":
    main()
