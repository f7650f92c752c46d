"""Multi-policy methods, morl's against morl-baselines', on MO-Gymnasium's benchmark envs.

One call trains one side's method on one env for one seed, at the steps given, and evaluates it
by morl-baselines' own protocol: ``policy_evaluation_mo`` under each of its 100
``equally_spaced_weights`` (``--front-episodes`` episodes each), undiscounted and discounted by
the env's gamma. The front is the non-dominated set of those points; hypervolume (against the
env's reference point below), expected utility (its 100 equally spaced weights), cardinality
and sparsity come from morl-baselines' ``performance_indicators``, and where MO-Gymnasium ships
a true front, IGD and maximum utility loss against it too.

Run in the peers' venv (``make peers``), one call at a time, nothing else running:

    .venv-peers/bin/python benchmarks/mo_suite.py --side morl --algorithm gpi_ls \\
        --env deep-sea-treasure-v0 --steps 5000 --steps-per-weight 1000 --seed 0
    .venv-peers/bin/python benchmarks/mo_suite.py --table
    .venv-peers/bin/python benchmarks/mo_suite.py --goals

Each call writes ``benchmarks/results/suite-<env>-<algorithm>-<side>-seed<N><tag>.json``;
``--table`` prints them as one markdown table (no training), medians over seeds per side;
``--goals`` computes from them which of the goals hold (``TIME_GOAL``, ``WHOLE_FRONT_HV``).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from envelope_peer import MorlEvalAdapter, save_record, timed  # noqa: E402

RESULTS = Path(__file__).resolve().parent / "results"
# Reference points: morl-baselines' own, from its examples (ols_dst.py, lcn_fruit_tree.py,
# gpi_pd_minecart.py, morld_lunar_lander.py).
REFERENCES = {
    "deep-sea-treasure-v0": [0.0, -25.0],
    "fruit-tree-v0": [0.0] * 6,
    "minecart-v0": [0.0, 0.0, -200.0],
    "mo-lunar-lander-v3": [-101.0, -1001.0, -101.0, -101.0],
}
KNOWN_FRONT = ("deep-sea-treasure-v0", "fruit-tree-v0")  # minecart's is known not optimal
FRONT_WEIGHTS = 100
GAMMA = 0.99


def make_env(env_id: str):
    import mo_gymnasium

    return mo_gymnasium.make(env_id)


def train_morl(algorithm: str, env_id: str, seed: int, steps: int, overrides: dict):
    """Train morl's preset ``algorithm`` with ``overrides``; returns it behind the peer's
    evaluation interface, and the wall and CPU seconds of training."""
    import tempfile

    from morl.agents.checkpoint import load_agent
    from morl.train import TrainConfig, train

    dim = make_env(env_id).unwrapped.reward_space.shape[0]
    config = TrainConfig(
        env_id=env_id,
        agent=algorithm,
        scalarizer={"name": "linear", "params": {"weights": [1.0] * dim}},
        seed=seed,
        steps=steps,
        overrides=overrides,
        eval_every=0,
        eval_episodes=1,
    )
    with tempfile.TemporaryDirectory() as folder:
        result, wall, cpu = timed(lambda: train(config, out_dir=folder, progress=False))
    learner, _ = load_agent(result.checkpoint)
    return MorlEvalAdapter(learner), wall, cpu


def train_peer(algorithm: str, env_id: str, seed: int, steps: int, steps_per_weight: int):
    """Train morl-baselines' ``GPILS`` or ``Envelope`` with its defaults, logging off."""
    import torch

    torch.set_num_threads(1)
    env, eval_env = make_env(env_id), make_env(env_id)
    reference = np.array(REFERENCES[env_id])
    if algorithm == "gpi_ls":
        from morl_baselines.multi_policy.gpi_pd.gpi_pd import GPILS

        agent = GPILS(env, log=False, seed=seed, device="cpu")

        def work():
            agent.train(
                total_timesteps=steps,
                eval_env=eval_env,
                ref_point=reference,
                timesteps_per_iter=steps_per_weight,
                checkpoints=False,
            )

    else:
        from morl_baselines.multi_policy.envelope.envelope import Envelope

        agent = Envelope(env, log=False, seed=seed, device="cpu")

        def work():
            agent.train(total_timesteps=steps, eval_env=None, ref_point=reference)

    _, wall, cpu = timed(work)
    return agent, wall, cpu


def evaluate(agent, env_id: str, seed: int, episodes: int) -> dict:
    """morl-baselines' front evaluation of ``agent`` and its indicators."""
    from morl_baselines.common.evaluation import policy_evaluation_mo
    from morl_baselines.common.weights import equally_spaced_weights

    env = make_env(env_id)
    env.reset(seed=10_000 + seed)
    dim = env.unwrapped.reward_space.shape[0]
    weights = equally_spaced_weights(dim, FRONT_WEIGHTS)
    points = {"undiscounted": [], "discounted": []}
    for w in weights:
        _, _, vector, discounted = policy_evaluation_mo(agent, env, w, rep=episodes)
        points["undiscounted"].append(np.asarray(vector, dtype=float).tolist())
        points["discounted"].append(np.asarray(discounted, dtype=float).tolist())
    return {
        name: indicators(env_id, found, discounted=name == "discounted")
        for name, found in points.items()
    }


def indicators(env_id: str, found: list[list[float]], discounted: bool = False) -> dict:
    """morl-baselines' indicators of the points ``found`` (one per weight), with the points."""
    from morl_baselines.common.pareto import filter_pareto_dominated
    from morl_baselines.common.performance_indicators import (
        cardinality,
        expected_utility,
        hypervolume,
        igd,
        maximum_utility_loss,
        sparsity,
    )
    from morl_baselines.common.weights import equally_spaced_weights

    array = np.asarray(found, dtype=float)
    weights = equally_spaced_weights(array.shape[1], FRONT_WEIGHTS)
    reference = np.array(REFERENCES[env_id])
    front = filter_pareto_dominated(array)
    row = {
        "hypervolume": float(hypervolume(reference, list(front))),
        "expected_utility": float(expected_utility(front, weights_set=weights)),
        "cardinality": int(cardinality(front)),
        "sparsity": float(sparsity(front)),
        "points": array.tolist(),
    }
    if env_id in KNOWN_FRONT:
        gamma = GAMMA if discounted else 1.0
        true = np.asarray(make_env(env_id).unwrapped.pareto_front(gamma=gamma), dtype=float)
        row["igd"] = float(igd(known_front=list(true), current_estimate=list(front)))
        row["maximum_utility_loss"] = float(
            maximum_utility_loss(front, reference_set=true, weights_set=weights)
        )
        row["true_hypervolume"] = float(hypervolume(reference, list(true)))
    return row


def rescore(folder: Path = RESULTS) -> None:
    """Recompute every result file's indicators from its recorded points (after a change of
    reference point, say); nothing is trained or played."""
    for path in sorted(folder.glob("suite-*.json")):
        record = json.loads(path.read_text())
        for name in ("undiscounted", "discounted"):
            points = record[name]["points"]
            record[name] = indicators(record["env"], points, discounted=name == "discounted")
        path.write_text(json.dumps(record, indent=1) + "\n")
        print(f"rescored {path.name}")


def _median_of(records: list[dict], *path: str) -> float:
    """The median over ``records`` of the value at ``path`` (nested keys); records that lack
    it are left out, and none gives nan."""
    values = []
    for record in records:
        value = record
        for key in path:
            value = value.get(key) if isinstance(value, dict) else None
        if value is not None:
            values.append(value)
    return statistics.median(values) if values else float("nan")


def print_table(folder: Path = RESULTS) -> None:
    """The suite's result files as one markdown table: per env, algorithm and side, the
    median over seeds of training wall time and of the undiscounted indicators."""
    groups = _records(folder)
    print(
        "| env | algorithm | side | seeds | steps | train s | HV | HV / true | EUM | "
        "cardinality | IGD | MUL | HV disc. | EUM disc. |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")

    for (env, algorithm, side, tag), records in sorted(groups.items()):
        plain = ("undiscounted",)
        hv = _median_of(records, *plain, "hypervolume")
        true = _median_of(records, *plain, "true_hypervolume")
        print(
            f"| {env} | {algorithm}{tag} | {side} | {len(records)} | {records[0]['steps']} "
            f"| {_median_of(records, 'train_seconds'):.0f} | {hv:.4g} | {hv / true:.3f} "
            f"| {_median_of(records, *plain, 'expected_utility'):.3g} "
            f"| {_median_of(records, *plain, 'cardinality'):.0f} "
            f"| {_median_of(records, *plain, 'igd'):.3g} "
            f"| {_median_of(records, *plain, 'maximum_utility_loss'):.3g} "
            f"| {_median_of(records, 'discounted', 'hypervolume'):.4g} "
            f"| {_median_of(records, 'discounted', 'expected_utility'):.3g} |"
        )


def _records(folder: Path) -> dict[tuple[str, str, str, str], list[dict]]:
    groups: dict[tuple[str, str, str, str], list[dict]] = {}
    for path in sorted(folder.glob("suite-*.json")):
        record = json.loads(path.read_text())
        key = (record["env"], record["algorithm"], record["side"], record.get("tag", ""))
        groups.setdefault(key, []).append(record)
    return groups


# The goals: morl's median HV and EUM at least the peer's median, in at most this
# fraction of its training wall time; where the env has a true front, that front found whole
# on deep-sea-treasure, on every seed (HV within 1% of the true front's, IGD 0).
TIME_GOAL = 0.10
WHOLE_FRONT_HV = 0.99
WHOLE_FRONT_ENVS = ("deep-sea-treasure-v0",)


def print_goals(folder: Path = RESULTS) -> None:
    """Each env and algorithm's goals, computed from the result files: morl's medians against
    the peer's, and whether each goal holds."""
    groups = _records(folder)
    print(
        "| env | algorithm | HV, morl / peer | EUM, morl − peer | train time, morl / peer "
        "| whole front on every seed | goals met | goals not met |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for (env, algorithm, side, tag), ours in sorted(groups.items()):
        theirs = groups.get((env, algorithm, "morl-baselines", tag))
        if side != "morl" or not theirs:
            continue
        hv = (
            _median_of(ours, "undiscounted", "hypervolume"),
            _median_of(theirs, "undiscounted", "hypervolume"),
        )
        eum = (
            _median_of(ours, "undiscounted", "expected_utility"),
            _median_of(theirs, "undiscounted", "expected_utility"),
        )
        time = _median_of(ours, "train_seconds") / _median_of(theirs, "train_seconds")
        met = {
            "HV": hv[0] >= hv[1],
            "EUM": eum[0] >= eum[1],
            f"time <= {TIME_GOAL}": time <= TIME_GOAL,
        }
        whole = ""
        if env in WHOLE_FRONT_ENVS:
            found = [
                record["undiscounted"]["hypervolume"]
                >= WHOLE_FRONT_HV * record["undiscounted"]["true_hypervolume"]
                and record["undiscounted"]["igd"] == 0.0
                for record in ours
            ]
            met["whole front"] = all(found)
            whole = f"{sum(found)} of {len(found)} seeds"
        ratio = f"{hv[0]:.4g} / {hv[1]:.4g}" + (f" = {hv[0] / hv[1]:.2f}" if hv[1] else "")
        print(
            f"| {env} | {algorithm}{tag} | {ratio} | {eum[0]:.4g} − {eum[1]:.4g} = "
            f"{eum[0] - eum[1]:+.3g} | {time:.3f} | {whole} "
            f"| {', '.join(k for k, v in met.items() if v) or 'none'} "
            f"| {', '.join(k for k, v in met.items() if not v) or 'none'} |"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--side", choices=["morl", "morl-baselines"])
    parser.add_argument("--algorithm", choices=["gpi_ls", "envelope"], default="gpi_ls")
    parser.add_argument("--env", choices=sorted(REFERENCES), default="deep-sea-treasure-v0")
    parser.add_argument("--table", action="store_true", help="print the results; no training")
    parser.add_argument(
        "--goals", action="store_true", help="print the goals, met or not; no training"
    )
    parser.add_argument(
        "--rescore", action="store_true", help="recompute the results' indicators; no training"
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--steps", type=int, default=5000)
    parser.add_argument(
        "--steps-per-weight", type=int, default=1000, help="GPI-LS: steps per round, both sides"
    )
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--tag", default="", help="suffix of the result file's name")
    parser.add_argument("--front-episodes", type=int, default=5)
    args = parser.parse_args()
    if args.goals:
        print_goals()
        return
    if args.table or args.rescore:
        rescore() if args.rescore else print_table()
        return
    if args.side is None:
        parser.error("--side is required unless --table is given")
    os.environ.setdefault("WANDB_MODE", "disabled")
    overrides = dict(item.split("=", 1) for item in args.set)
    if args.side == "morl":
        if args.algorithm == "gpi_ls":
            overrides.setdefault("steps_per_weight", str(args.steps_per_weight))
        agent, wall, cpu = train_morl(args.algorithm, args.env, args.seed, args.steps, overrides)
    else:
        agent, wall, cpu = train_peer(
            args.algorithm, args.env, args.seed, args.steps, args.steps_per_weight
        )
    record = {
        "env": args.env,
        "algorithm": args.algorithm,
        "side": args.side,
        "seed": args.seed,
        "steps": args.steps,
        "steps_per_weight": args.steps_per_weight,
        "overrides": overrides,
        "tag": args.tag,
        "train_seconds": wall,
        "train_cpu_seconds": cpu,
        "front_episodes": args.front_episodes,
        **evaluate(agent, args.env, args.seed, args.front_episodes),
    }
    save_record(
        record, f"suite-{args.env}-{args.algorithm}-{args.side}-seed{args.seed}{args.tag}.json"
    )


if __name__ == "__main__":
    main()
