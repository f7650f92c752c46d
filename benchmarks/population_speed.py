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
``--agent pdqn``: the runs train the thesis's prioritized DQN instead (any preset works).

``--ceiling K``: the most any population of K could gain on this machine. Its learning
arithmetic (each batched update's forward, backward and Adam, and acting's forward, timed as
bare kernels on fixed arrays, with no replay, bookkeeping or Python loop around them) plus its
env steps (timed inside a real population run) is a floor on a member-step; the solo step over
that floor is the speed-up of a population with zero overhead. The same with the arithmetic at
the core's large-matmul rate (a 1024-cube float32 matmul) bounds any kernel.

    flock /tmp/morl-bench.lock .venv/bin/python benchmarks/population_speed.py --ceiling 8
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import statistics
import time
from collections import defaultdict

os.environ.setdefault("OMP_NUM_THREADS", "1")

import torch  # noqa: E402

from morl.agents import algorithm_of  # noqa: E402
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


AGENT = "dqn"  # --agent: the preset every run trains
ENV_ID = "morl/MOLunarLander-v0"  # the continuous lander for a DDPG-family --agent
NUM_ENVS: int | None = None  # --zoo: rl-baselines3-zoo's env count for the preset
OVERRIDES: dict = {}  # --zoo: rl-baselines3-zoo's lander settings for the preset


def member(index: int, steps: int) -> TrainConfig:
    """Member ``index``: the sweep's weights in turn, seed ``index``."""
    weights = WEIGHTS[index % len(WEIGHTS)]
    return TrainConfig(
        env_id=ENV_ID,
        agent=AGENT,
        scalarizer={"name": "linear", "params": {"weights": weights}},
        seed=index,
        steps=steps,
        num_envs=NUM_ENVS,
        overrides=OVERRIDES,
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


def profile(size: int, steps: int, quiet: bool = False) -> dict[str, float]:
    """Where a population of ``size`` spends its time, per member-step (us by part); printed
    unless ``quiet``."""
    from morl.agents import stacked
    from morl.agents.dqn import population as population_module
    from morl.agents.dqn import q_network_math
    from morl.agents.dqn.prioritized import StackedPrioritizedReplay
    from morl.env_batch import EnvBatch
    from morl.train import Run

    spent: dict[str, float] = defaultdict(float)
    parts = [
        (population_module.PopulationLearner, "act", "acting (stacked forward, exploration)"),
        (population_module.PopulationLearner, "observe", "observe: storing + learning"),
        (population_module.PopulationLearner, "train_step", "  gradient steps"),
        (q_network_math.QNetworkMath, "forward", "    forward passes (all)"),
        (q_network_math.QNetworkMath, "backward", "    backward passes"),
        (stacked.StackedAdam, "step", "    Adam"),
        (population_module.PopulationLearner, "_targets", "    TD targets"),
        (StackedPrioritizedReplay, "sample", "    prioritized replay: sampling (stacked)"),
        (StackedPrioritizedReplay, "update_priorities", "    prioritized replay: priorities"),
        (EnvBatch, "step", "env steps (lander + wrappers)"),
        (Run, "notify", "callbacks (logs, schedules)"),
    ]
    for owner, name, label in parts:
        original = getattr(owner, name)

        @functools.wraps(original)
        def timed(*args, _original=original, _label=label, **kwargs):
            start = time.perf_counter()
            try:
                return _original(*args, **kwargs)
            finally:
                spent[_label] += time.perf_counter() - start

        setattr(owner, name, timed)
    try:
        start = time.perf_counter()
        train_population([member(index, steps) for index in range(size)])
        total = time.perf_counter() - start
    finally:
        for owner, name, _ in parts:
            setattr(owner, name, getattr(owner, name).__wrapped__)
    member_steps = size * steps
    per_step = {label: spent[label] / member_steps * 1e6 for _, _, label in parts}
    if not quiet:
        print(
            f"population of {size}, {steps} steps: {total / member_steps * 1e6:.1f} us/member-step"
        )
        for _, _, label in parts:
            share = spent[label] / total
            print(f"  {label:42s} {per_step[label]:7.1f} us  {share:6.1%}")
    return per_step


def _best_time(call, repeats: int) -> float:
    """The fastest of ``repeats`` timings of ``call()``, in seconds (after one untimed call)."""
    call()
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        call()
        best = min(best, time.perf_counter() - start)
    return best


def learning_arithmetic(size: int) -> tuple[float, float]:
    """The bare learning kernels of a population of ``size`` members of ``member``'s config:
    (us per member-step, float operations per member-step)."""
    import numpy as np

    from morl.agents.dqn.networks import QNetwork
    from morl.agents.dqn.q_network_math import QNetworkMath
    from morl.agents.registry import make_config
    from morl.agents.stacked import StackedAdam, StackedParameters

    config = make_config("dqn")
    obs_dim, actions, batch = 8, 4, config.batch_size

    def network() -> QNetwork:
        return QNetwork(obs_dim, actions, None, config.hidden_sizes, config.leaky_relu_slope)

    online = StackedParameters([network() for _ in range(size)])
    target = StackedParameters([network() for _ in range(size)])
    online_math = QNetworkMath(network(), online)
    target_math = QNetworkMath(network(), target)
    adam = StackedAdam(online, config.learning_rate)
    rng = np.random.default_rng(0)
    obs = rng.standard_normal((size, batch, obs_dim), dtype=np.float32)
    next_obs = rng.standard_normal((size, batch, obs_dim), dtype=np.float32)
    act_obs = rng.standard_normal((size, 1, obs_dim), dtype=np.float32)
    grad_q = rng.standard_normal((size, batch, actions), dtype=np.float32)

    def update() -> None:  # a DQN update: the target's forward, the online forward and
        target_math.forward(next_obs)  # backward (no double Q in the preset), Adam
        cache: list = []
        online_math.forward(obs, cache)
        online_math.backward(cache, grad_q)
        adam.step()

    update_s = _best_time(update, 300)
    act_s = _best_time(lambda: online_math.forward(act_obs), 1000)
    us = (update_s / config.train_every + act_s) * 1e6 / size
    # multiply-adds of one forward per sample, and of a backward (weight and input gradients,
    # none for the input layer's input)
    widths = (obs_dim, *config.hidden_sizes, actions)
    macs = sum(a * b for a, b in zip(widths[:-1], widths[1:], strict=True))
    backward = 2 * macs - widths[0] * widths[1]
    flops = 2 * (batch * (2 * macs + backward) / config.train_every + macs)
    return us, flops


def matmul_rate() -> float:
    """The core's float32 rate on a large matmul (1024 cubed), in FLOP/s."""
    import numpy as np

    a = np.ones((1024, 1024), dtype=np.float32)
    return 2 * 1024**3 / _best_time(lambda: a @ a, 10)


def ceiling(size: int, steps: int, solo_runs: int) -> None:
    """Print the speed-up bound of a population of ``size`` on this machine (see --ceiling)."""
    solo_us = 1e6 / solo_speed(steps, solo_runs)
    parts = profile(size, steps, quiet=True)
    env_us = parts["env steps (lander + wrappers)"]
    arithmetic_us, flops = learning_arithmetic(size)
    rate = matmul_rate()
    peak_us = flops / rate * 1e6
    print(f"solo step: {solo_us:.1f} us")
    print(f"population of {size}, per member-step:")
    print(f"  env steps (inside a population run)      {env_us:6.1f} us")
    print(
        f"  learning arithmetic, bare kernels        {arithmetic_us:6.1f} us "
        f"({flops / 1e6:.2f} MFLOP, {flops / arithmetic_us / 1e3:.1f} GFLOP/s)"
    )
    print(
        f"  the same FLOPs at the 1024-cube rate     {peak_us:6.1f} us ({rate / 1e9:.1f} GFLOP/s)"
    )
    print(f"zero-overhead ceiling: {solo_us / (env_us + arithmetic_us):.2f}x")
    print(f"ceiling at the large-matmul rate: {solo_us / (env_us + peak_us):.2f}x")


def main() -> None:
    """Run the benchmark and print a markdown table."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=20_000, help="steps per member")
    parser.add_argument("--sizes", default="1,2,4,8,16,32", help="population sizes K")
    parser.add_argument("--solo-runs", type=int, default=3, help="solo runs to time")
    parser.add_argument("--agent", default="dqn", help="the preset of every run (dqn, pdqn, ...)")
    parser.add_argument(
        "--zoo",
        action="store_true",
        help="rl-baselines3-zoo's lander settings for --agent ppo (16 envs) or a2c (8 envs)",
    )
    parser.add_argument(
        "--overrides",
        type=json.loads,
        default={},
        help="hyperparameters of every run, as JSON (e.g. '{\"batch_size\": 64}')",
    )
    parser.add_argument("--profile", type=int, default=None, metavar="K", help="profile K")
    parser.add_argument(
        "--ceiling", type=int, default=None, metavar="K", help="the speed-up bound at K"
    )
    args = parser.parse_args()
    global AGENT, ENV_ID, NUM_ENVS, OVERRIDES
    AGENT = args.agent
    if algorithm_of(AGENT).name == "ddpg_family":
        ENV_ID = "morl/MOLunarLanderContinuous-v0"
    if args.zoo:
        # The learning benchmark's rl-zoo settings (benchmarks/learning.py).
        from learning import ZOO_A2C_LANDER, ZOO_PPO_LANDER

        zoo = {"ppo": (16, ZOO_PPO_LANDER), "a2c": (8, ZOO_A2C_LANDER)}
        if AGENT not in zoo:
            parser.error(f"--zoo has settings for --agent {' or '.join(zoo)}, not {AGENT!r}")
        NUM_ENVS, OVERRIDES = zoo[AGENT]
    OVERRIDES = {**OVERRIDES, **args.overrides}
    torch.set_num_threads(1)
    train(member(0, 500), progress=False)  # imports and first-call costs, untimed
    if args.profile is not None:
        profile(args.profile, args.steps)
        return
    if args.ceiling is not None:
        ceiling(args.ceiling, args.steps, args.solo_runs)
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
