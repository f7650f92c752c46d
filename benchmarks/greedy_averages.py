"""Which network should a run's greedy policy use: the online one, the target one, or a slower
exponential average of the online weights? For DDPG-family (actors) and DQN-family (Q-networks)
cases of ``benchmarks/learning.py``.

One training run per seed (acting, learning and its own evaluations with the online network;
a DDPG run with ``greedy_actor=online``); at each of its evaluations the same episodes (same
evaluation seeds) are played again by the target network and by two exponential moving averages
of the online weights, updated after every actor step (DDPG) or gradient step (DQN). Only the
evaluation differs between the columns, so they compare final policies of one training run.

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/greedy_averages.py ddpg_nstep_lander --seeds 0 1 2
    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/greedy_averages.py cartpole --rates 0.01 0.001

Prints each seed's final score per network and the medians; ``--out`` keeps every evaluation.
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import statistics
from collections.abc import Callable
from typing import Any

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import torch  # noqa: E402
from learning import CASES, case_config  # noqa: E402

from morl.agents import algorithm_of  # noqa: E402
from morl.agents.ddpg.networks import NumpyActor  # noqa: E402
from morl.agents.dqn.networks import NumpyQ  # noqa: E402
from morl.evaluate import evaluate_episodes  # noqa: E402
from morl.train import Callback, Run, train  # noqa: E402


def score(evaluation: Any) -> float:
    """Mean Gymnasium score of an evaluation (else the mean return summed over objectives)."""
    scores = evaluation.gymnasium_scores
    return float(np.mean(scores if scores is not None else evaluation.returns.sum(axis=1)))


def trained_network(agent: Any) -> torch.nn.Module:
    """The network whose weights the greedy policy acts with: the actor or the Q-network."""
    return agent.actor if hasattr(agent, "actor") else agent.online


def trained_steps(agent: Any) -> int:
    """Steps of that network so far: actor steps (DDPG) or gradient steps (DQN)."""
    return agent.actor_updates if hasattr(agent, "actor") else agent.updates


def greedy_policy(agent: Any, network: torch.nn.Module) -> Callable[[np.ndarray], Any]:
    """The agent's greedy policy acted out with ``network`` in place of its own."""
    if hasattr(agent, "actor"):
        actor = NumpyActor(network)
        return lambda obs: agent.to_env_actions(actor(np.asarray(obs, np.float32)[None]))[0]
    q_network = NumpyQ(network)

    return lambda obs: int(agent.greedy_choice(q_network(np.asarray(obs, np.float32)[None]))[0])


class OtherNetworks(Callback):
    """Keeps the moving averages and scores every network at each of the run's evaluations."""

    def __init__(self, rates: tuple[float, ...]) -> None:
        self.rates = rates
        self.averages: dict[float, torch.nn.Module] | None = None
        self.seen_steps = 0
        self.rows: list[dict[str, float]] = []

    def on_step(self, run: Run, before: int) -> None:
        agent = run.agent
        if trained_steps(agent) == self.seen_steps:
            return
        self.seen_steps = trained_steps(agent)
        network = trained_network(agent)
        online = [p.detach() for p in network.parameters()]
        if self.averages is None:  # start from the first trained weights
            self.averages = {
                rate: copy.deepcopy(network).requires_grad_(False) for rate in self.rates
            }
            return
        for rate, average in self.averages.items():
            torch._foreach_lerp_([p.data for p in average.parameters()], online, rate)

    def on_evaluation(self, run: Run, rows: list[dict]) -> None:
        agent = run.agent
        row = {"step": agent.steps, "online": score(run.last_evaluation[1])}
        target = agent.actor_target if hasattr(agent, "actor") else agent.target
        others = {} if target is None else {"target": target}
        for rate, average in (self.averages or {}).items():
            others[f"average {rate:g}"] = average
        config = run.config
        for name, network in others.items():
            evaluation = evaluate_episodes(
                config.env_id,
                config.env_kwargs,
                greedy_policy(agent, network),
                config.eval_episodes,
                config.seed,
            )
            row[name] = score(evaluation)
        self.rows.append(row)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("case", help=f"a case of benchmarks/learning.py: {', '.join(CASES)}")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--rates", type=float, nargs="+", default=[1e-3, 2e-4])
    parser.add_argument("--steps", type=int, default=None, help="shorter runs, for diagnostics")
    parser.add_argument("--hyperparams", choices=("case", "tuned"), default="case")
    parser.add_argument("--out", default=None, help="a JSON file for every evaluation")
    args = parser.parse_args()
    if args.case not in CASES:
        raise SystemExit(f"unknown case {args.case!r}; cases: {', '.join(CASES)}")
    # The run's own evaluations are the online network's (a DDPG preset may name another).
    is_ddpg = algorithm_of(CASES[args.case].agent).name == "ddpg_family"
    own_evaluations = {"greedy_actor": "online"} if is_ddpg else {}
    finals: dict[int, dict[str, float]] = {}
    every: dict[int, list[dict[str, float]]] = {}
    for seed in args.seeds:
        config = case_config(args.case, seed, args.steps, own_evaluations, args.hyperparams)
        others = OtherNetworks(tuple(args.rates))
        train(config, progress=False, callbacks=[others])
        finals[seed], every[seed] = others.rows[-1], others.rows
        print(json.dumps({"seed": seed, **finals[seed]}), flush=True)
    names = [name for name in finals[args.seeds[0]] if name != "step"]
    print("| seed | " + " | ".join(names) + " |")
    for seed in args.seeds:
        print(f"| {seed} | " + " | ".join(f"{finals[seed][n]:.1f}" for n in names) + " |")
    medians = [statistics.median(finals[s][n] for s in args.seeds) for n in names]
    print("| median | " + " | ".join(f"{m:.1f}" for m in medians) + " |")
    if args.out:
        with open(args.out, "w") as handle:
            json.dump(every, handle, indent=1)


if __name__ == "__main__":
    main()
