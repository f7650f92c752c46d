"""Aggregate training speed of a population of K members against K solo runs in sequence.

The members are the thesis study's DQN runs (preset ``dqn``, the 64-64-32 net, an update of
batch 64 every 4 steps) on morl's discrete lander, each with its own weights from
``studies/weights.yaml``'s sweep and its own seed. One process, one thread:

- ``solo``: ``morl.train.train`` of single runs, one after the other (the median steps/s of
  ``--solo-runs`` of them);
- ``population K``: ``morl.train_population.train_population`` of K such runs at once.

The speed-up at K is the population's aggregate steps/s (K x steps / wall time) over the solo
steps/s. Timed: the whole call, set-up and the one-episode final evaluation included (no
evaluations during training).

    flock /tmp/morl-bench.lock .venv/bin/python benchmarks/population_speed.py
    flock /tmp/morl-bench.lock .venv/bin/python benchmarks/population_speed.py --profile 8

``--profile K``: where a population of K spends its time, per member-step, by part.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from collections import defaultdict

os.environ.setdefault("OMP_NUM_THREADS", "1")

import torch  # noqa: E402

from morl.train import TrainConfig, train  # noqa: E402
from morl.train_population import train_population  # noqa: E402

# The thesis study's weightings (studies/weights.yaml): Gymnasium's, the thesis's, the sweep.
WEIGHTS = (
    [1, 0, 1, 1],
    [5, 50, 1, 1],
    [10, 0, 1, 1],
    [7.5, 25, 1, 1],
    [2.5, 75, 1, 1],
    [0, 100, 1, 1],
)


def member(index: int, steps: int) -> TrainConfig:
    """Member ``index``: the sweep's weights in turn, seed ``index``."""
    weights = WEIGHTS[index % len(WEIGHTS)]
    return TrainConfig(
        env_id="morl/MOLunarLander-v0",
        agent="dqn",
        scalarizer={"name": "linear", "params": {"weights": weights}},
        seed=index,
        steps=steps,
        eval_every=0,
        eval_episodes=1,
    )


def solo_speed(steps: int, runs: int) -> float:
    """The median steps/s of ``runs`` solo runs."""
    speeds = []
    for index in range(runs):
        start = time.perf_counter()
        train(member(index, steps), progress=False)
        speeds.append(steps / (time.perf_counter() - start))
    return statistics.median(speeds)


def population_speed(size: int, steps: int) -> float:
    """The aggregate steps/s of one population of ``size``."""
    start = time.perf_counter()
    results = train_population([member(index, steps) for index in range(size)])
    elapsed = time.perf_counter() - start
    failed = [r for r in results if isinstance(r, Exception)]
    if failed:
        raise RuntimeError(f"{len(failed)} members failed: {failed[0]}")
    return size * steps / elapsed


def profile(size: int, steps: int) -> None:
    """Print where a population of ``size`` spends its time, per member-step."""
    from morl.agents import population as population_module
    from morl.agents import population_math
    from morl.env_batch import EnvBatch
    from morl.train import Run

    spent: dict[str, float] = defaultdict(float)
    parts = [
        (population_module.PopulationLearner, "act", "acting (stacked forward, exploration)"),
        (population_module.PopulationLearner, "observe", "observe: storing + learning"),
        (population_module.PopulationLearner, "train_step", "  gradient steps"),
        (population_math.StackedQNetworkMath, "forward", "    forward passes (all)"),
        (population_math.StackedQNetworkMath, "backward", "    backward passes"),
        (population_math.StackedAdam, "step", "    Adam"),
        (population_module.PopulationLearner, "_targets", "    TD targets"),
        (EnvBatch, "step", "env steps (lander + wrappers)"),
        (Run, "notify", "callbacks (logs, schedules)"),
    ]
    for owner, name, label in parts:
        original = getattr(owner, name)

        def timed(*args, _original=original, _label=label, **kwargs):
            start = time.perf_counter()
            try:
                return _original(*args, **kwargs)
            finally:
                spent[_label] += time.perf_counter() - start

        setattr(owner, name, timed)
    start = time.perf_counter()
    train_population([member(index, steps) for index in range(size)])
    total = time.perf_counter() - start
    member_steps = size * steps
    print(f"population of {size}, {steps} steps: {total / member_steps * 1e6:.1f} us/member-step")
    for _, _, label in parts:
        share = spent[label] / total
        print(f"  {label:42s} {spent[label] / member_steps * 1e6:7.1f} us  {share:6.1%}")


def main() -> None:
    """Run the benchmark and print a markdown table."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=20_000, help="steps per member")
    parser.add_argument("--sizes", default="1,2,4,8,16,32", help="population sizes K")
    parser.add_argument("--solo-runs", type=int, default=3, help="solo runs to time")
    parser.add_argument("--profile", type=int, default=None, metavar="K", help="profile K")
    args = parser.parse_args()
    torch.set_num_threads(1)
    train(member(0, 500), progress=False)  # imports and first-call costs, untimed
    if args.profile is not None:
        profile(args.profile, args.steps)
        return
    solo = solo_speed(args.steps, args.solo_runs)
    print(f"solo: {solo:.0f} steps/s ({1e6 / solo:.0f} us/step)", flush=True)
    print("| K | aggregate steps/s | us per member-step | vs K solo runs in sequence |")
    print("|---|---|---|---|")
    for size in (int(s) for s in args.sizes.split(",")):
        speed = population_speed(size, args.steps)
        print(f"| {size} | {speed:.0f} | {1e6 / speed:.0f} | {speed / solo:.2f}x |", flush=True)


if __name__ == "__main__":
    main()
