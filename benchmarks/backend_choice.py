"""Which gradient-step path each algorithm's default takes, and whether the hand-written numpy
step pays for itself: end-to-end training speed on morl's lander with ``backend: numpy`` and
``backend: torch`` (autograd), at each preset's own network sizes, one after the other in one
process, one torch thread.

A hand-written step pays for itself where it is at least ``PAYS`` (1.3x) faster end to end than
the torch path; the script prints, per case, the steps per second of each path (the better of
two alternating rounds), their ratio, the path ``backend: auto`` picks for the preset on a CPU,
and whether that pick is the faster path where the numpy step pays.

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/backend_choice.py            # every case
    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/backend_choice.py dqn ppo    # some of them
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from dataclasses import dataclass, field
from typing import Any

os.environ.setdefault("OMP_NUM_THREADS", "1")

import torch  # noqa: E402

torch.set_num_threads(1)

from morl import scalarizers  # noqa: E402
from morl.agents import make_agent, make_config  # noqa: E402
from morl.envs import CONTINUOUS_ID, DISCRETE_ID  # noqa: E402
from morl.envs.adapters import make_env  # noqa: E402
from morl.train import TrainConfig, train  # noqa: E402

PAYS = 1.3  # the end-to-end speed-up a hand-written step must reach to be kept


@dataclass(frozen=True)
class Case:
    """One preset on one lander, for ``steps`` env steps (with ``overrides`` beyond the
    preset's, none of which changes a network's size or batch)."""

    preset: str
    env_id: str
    steps: int
    overrides: dict[str, Any] = field(default_factory=dict)


# The DDPG family's presets wait 10k (rl-zoo) or 1k steps before learning; 1,000 here, so
# that a short run is mostly gradient steps, as a real run is after its warm-up.
WARM = {"learning_starts": 1000}
CASES = {
    "dqn": Case("dqn", DISCRETE_ID, 20_000),
    "pdqn": Case("pdqn", DISCRETE_ID, 20_000),
    "basic_dqn": Case("basic_dqn", DISCRETE_ID, 8_000),
    "a2c": Case("a2c", DISCRETE_ID, 200_000),
    "ppo": Case("ppo", DISCRETE_ID, 200_000),
    "td3_lander": Case("td3_lander", CONTINUOUS_ID, 6_000, WARM),
    "td3": Case("td3", CONTINUOUS_ID, 6_000, WARM),
    "ddpg_zoo_lander": Case("ddpg_zoo_lander", CONTINUOUS_ID, 6_000, WARM),
}


def steps_per_second(case: Case, backend: str) -> float:
    """Train ``case`` once with ``backend``; its env steps per second, wall time (including
    one final greedy evaluation episode)."""
    config = TrainConfig(
        env_id=case.env_id,
        agent=case.preset,
        steps=case.steps,
        seed=0,
        eval_every=0,
        eval_episodes=1,
        overrides={**case.overrides, "backend": backend},
    )
    with tempfile.TemporaryDirectory() as folder:
        start = time.perf_counter()
        train(config, out_dir=folder, progress=False)
        return case.steps / (time.perf_counter() - start)


def auto_pick(case: Case) -> str:
    """The path ``backend: auto`` takes for the preset on the CPU."""
    env = make_env(case.env_id)
    reward_dim = int(env.get_wrapper_attr("reward_dim"))
    agent = make_agent(
        case.preset,
        case.overrides,
        env.observation_space,
        env.action_space,
        reward_dim,
        scalarizers.get("linear", weights=[1.0] * reward_dim),
        total_steps=case.steps,
    )
    return str(agent.backend)


def widths(case: Case) -> str:
    """The preset's hidden layers, as ``64-64-32`` (actor / critic where they differ)."""
    config = make_config(case.preset, None)
    sizes = [
        getattr(config, name)
        for name in ("hidden_sizes", "actor_hidden_sizes", "critic_hidden_sizes")
        if hasattr(config, name)
    ]
    text = ["-".join(str(h) for h in s) for s in sizes]
    return text[0] if len(set(text)) == 1 else " / ".join(text)


def verdict(numpy: float, torch_rate: float, pick: str) -> str:
    """Whether the numpy step pays for itself here, which path ``auto`` takes, and whether that
    is the slower of the two."""
    ratio = numpy / torch_rate
    pays = ratio >= PAYS
    slower = (pick == "numpy" and ratio < 1.0) or (pick == "torch" and ratio > 1.0)
    return (
        f"numpy {'pays' if pays else 'does not pay'} ({ratio:.2f}x {'>=' if pays else '<'} "
        f"{PAYS}x); auto takes {pick}{', the slower path' if slower else ''}"
    )


def main() -> None:
    """Run the cases asked for (all by default), alternating the two paths twice each."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("cases", nargs="*", help=f"some of {', '.join(CASES)} (default: all)")
    args = parser.parse_args()
    unknown = sorted(set(args.cases) - set(CASES))
    if unknown:
        parser.error(f"unknown case(s) {unknown} (allowed: {', '.join(CASES)})")
    print("| preset | widths | steps | numpy steps/s | torch steps/s | numpy / torch | verdict |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for name in args.cases or CASES:
        case = CASES[name]
        rates: dict[str, list[float]] = {"numpy": [], "torch": []}
        for _ in range(2):
            for backend in ("numpy", "torch"):
                rates[backend].append(steps_per_second(case, backend))
        numpy_rate, torch_rate = max(rates["numpy"]), max(rates["torch"])
        print(
            f"| `{case.preset}` | {widths(case)} | {case.steps:,} | {numpy_rate:,.0f} "
            f"| {torch_rate:,.0f} | {numpy_rate / torch_rate:.2f}x "
            f"| {verdict(numpy_rate, torch_rate, auto_pick(case))} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
