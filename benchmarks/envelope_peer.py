"""Envelope Q-learning: morl's against morl-baselines' on MO-Gymnasium's mo-lunar-lander-v3.

Both sides train for the same steps and are evaluated by the same protocol, morl-baselines'
own front evaluation: its ``policy_evaluation_mo`` under each of its 100 ``equally_spaced_weights``
(5 episodes each), with the undiscounted and the discounted (gamma 0.99) vector returns. The
front is the non-dominated set of those 100 points; hypervolume (reference point
[-101, -1001, -101, -101], the one morl-baselines uses for this env) and expected utility (over
its 50 equally spaced weights) come from morl-baselines' ``performance_indicators``.

morl-baselines needs its own environment (it pins pygame next to MO-Gymnasium's pygame-ce, and
imports wandb): ``make peers`` builds ``.venv-peers`` with it and morl. Run there, one side and
one seed per call, one at a time (each side is timed):

    .venv-peers/bin/python benchmarks/envelope_peer.py --side morl --seed 0
    .venv-peers/bin/python benchmarks/envelope_peer.py --side morl-baselines --seed 0

Each call writes ``benchmarks/results/envelope-<side>-seed<N><tag>.json`` (wall time of training
and of evaluation, CPU time of training, HV and EUM, discounted and undiscounted, the front) and
prints it. ``--table`` prints every result file there as one markdown table instead (no
training), with the share of each run's undiscounted hypervolume that its best single point
holds.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

ENV_ID = "mo-lunar-lander-v3"
REFERENCE = [-101.0, -1001.0, -101.0, -101.0]
FRONT_WEIGHTS = 100
FRONT_EPISODES = 5
UTILITY_WEIGHTS = 50
GAMMA = 0.99
RESULTS = Path(__file__).resolve().parent / "results"


class MorlEvalAdapter:
    """morl's Envelope learner behind the two things ``policy_evaluation_mo`` asks of an
    agent: ``eval(obs, w)`` and ``gamma``."""

    def __init__(self, learner) -> None:
        self.learner = learner
        self.gamma = float(learner.config.gamma)

    def eval(self, obs, w):  # noqa: A003 - the peer's name for it
        return int(self.learner.greedy_actions(np.asarray(obs, np.float32)[None], w)[0])


def timed(work: Callable[[], Any]) -> tuple[Any, float, float]:
    """Run ``work()``; returns its result and the wall and CPU seconds it took (CPU time is the
    measure that holds when the machine is shared)."""
    start, cpu_start = time.perf_counter(), time.process_time()
    result = work()
    return result, time.perf_counter() - start, time.process_time() - cpu_start


def train_morl(seed: int, steps: int, overrides: dict) -> tuple[object, float, float]:
    """Train morl's ``envelope`` preset on the env; returns the agent and the wall and CPU
    seconds."""
    import tempfile

    from morl.agents.checkpoint import load_agent
    from morl.train import TrainConfig, train

    config = TrainConfig(
        env_id=ENV_ID,
        agent="envelope",
        scalarizer={"name": "linear", "params": {"weights": [1.0, 1.0, 1.0, 1.0]}},
        seed=seed,
        steps=steps,
        overrides=overrides,
        eval_every=0,
        eval_episodes=1,
    )
    with tempfile.TemporaryDirectory() as folder:
        result, wall, cpu = timed(lambda: train(config, out_dir=folder, progress=False))
    learner, _ = load_agent(result.checkpoint)  # the checkpoint's bytes, held in the result
    return MorlEvalAdapter(learner), wall, cpu


def train_peer(seed: int, steps: int) -> tuple[object, float, float]:
    """Train morl-baselines' Envelope with its defaults, logging off; returns it and the wall
    and CPU seconds."""
    import mo_gymnasium
    import torch
    from morl_baselines.multi_policy.envelope.envelope import Envelope

    torch.set_num_threads(1)
    env = mo_gymnasium.make(ENV_ID)
    agent = Envelope(env, log=False, seed=seed, device="cpu")
    _, wall, cpu = timed(
        lambda: agent.train(total_timesteps=steps, eval_env=None, ref_point=np.array(REFERENCE))
    )
    return agent, wall, cpu


def evaluate(agent, seed: int, count: int = FRONT_WEIGHTS, episodes: int = FRONT_EPISODES) -> dict:
    """morl-baselines' front evaluation of ``agent`` and its indicators."""
    import mo_gymnasium
    from morl_baselines.common.evaluation import policy_evaluation_mo
    from morl_baselines.common.pareto import filter_pareto_dominated
    from morl_baselines.common.performance_indicators import expected_utility, hypervolume
    from morl_baselines.common.weights import equally_spaced_weights

    env = mo_gymnasium.make(ENV_ID)
    env.reset(seed=10_000 + seed)
    weights = equally_spaced_weights(4, count)
    utility_weights = equally_spaced_weights(4, UTILITY_WEIGHTS)
    start = time.perf_counter()
    undiscounted, discounted = [], []
    for w in weights:
        _, _, vector, discounted_vector = policy_evaluation_mo(agent, env, w, rep=episodes)
        undiscounted.append(np.asarray(vector, dtype=float))
        discounted.append(np.asarray(discounted_vector, dtype=float))
    seconds = time.perf_counter() - start
    out: dict = {"evaluation_seconds": seconds}
    reference = np.array(REFERENCE)
    for name, points in (("undiscounted", undiscounted), ("discounted", discounted)):
        front = filter_pareto_dominated(points)
        out[name] = {
            "hypervolume": float(hypervolume(reference, front)),
            "expected_utility": float(expected_utility(front, weights_set=utility_weights)),
            "cardinality": len(front),
            "points": [p.tolist() for p in points],
        }
    return out


def largest_point_share(points: list[list[float]], hypervolume: float) -> float:
    """The hypervolume of the best single point (the box it spans against the reference) over
    the hypervolume of all of them: near 1 when one evaluation point makes the indicator."""
    reference = np.array(REFERENCE)
    boxes = np.prod(np.clip(np.asarray(points, dtype=float) - reference, 0.0, None), axis=1)
    return float(boxes.max() / hypervolume) if hypervolume > 0 and len(boxes) else 0.0


def print_table(folder: Path = RESULTS) -> None:
    """Every ``envelope-*.json`` in ``folder`` as one markdown row: side, seed and tag, train
    CPU seconds, the indicators, and the best single point's share of the hypervolume."""
    print(
        "| file | train CPU s | HV undisc. | EUM undisc. | best point's share of HV "
        "| HV disc. | EUM disc. |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for path in sorted(folder.glob("envelope-*.json")):
        record = json.loads(path.read_text())
        plain, discounted = record["undiscounted"], record["discounted"]
        share = largest_point_share(plain["points"], plain["hypervolume"])
        print(
            f"| {path.stem} | {record['train_cpu_seconds']:.0f} | {plain['hypervolume']:.3g} "
            f"| {plain['expected_utility']:.2f} | {share:.2f} | {discounted['hypervolume']:.3g} "
            f"| {discounted['expected_utility']:.2f} |"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--side", choices=["morl", "morl-baselines"])
    parser.add_argument(
        "--table", action="store_true", help="print the result files as one table; no training"
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--steps", type=int, default=50_000)
    parser.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="morl override"
    )
    parser.add_argument("--tag", default="", help="suffix of the result file's name")
    parser.add_argument("--front-weights", type=int, default=FRONT_WEIGHTS, help="smoke tests")
    parser.add_argument("--front-episodes", type=int, default=FRONT_EPISODES, help="smoke tests")
    args = parser.parse_args()
    if args.table:
        print_table()
        return
    if args.side is None:
        parser.error("--side is required unless --table is given")
    os.environ.setdefault("WANDB_MODE", "disabled")
    overrides = dict(item.split("=", 1) for item in args.set)
    if args.side == "morl":
        agent, wall, cpu = train_morl(args.seed, args.steps, overrides)
    else:
        agent, wall, cpu = train_peer(args.seed, args.steps)
    record = {
        "side": args.side,
        "seed": args.seed,
        "steps": args.steps,
        "overrides": overrides,
        "train_seconds": wall,
        "train_cpu_seconds": cpu,
        "steps_per_second": args.steps / wall,
        "front_weights": args.front_weights,
        "front_episodes": args.front_episodes,
        **evaluate(agent, args.seed, args.front_weights, args.front_episodes),
    }
    save_record(record, f"envelope-{args.side}-seed{args.seed}{args.tag}.json")


def save_record(record: dict, name: str) -> None:
    """Write ``record`` as ``RESULTS/name`` and print it without its points."""
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / name).write_text(json.dumps(record, indent=1) + "\n")
    summary = {k: v for k, v in record.items() if k not in ("undiscounted", "discounted")}
    for key in ("undiscounted", "discounted"):
        summary[key] = {k: v for k, v in record[key].items() if k != "points"}
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    main()
