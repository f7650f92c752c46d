"""Which actor should a DDPG run's greedy policy use? The online one, the target one, or a
slower exponential average of the online weights?

One training run per seed of a DDPG-family preset (acting, learning and its own evaluations
with the online actor, ``greedy_actor=online``); at each evaluation the same episodes (same
evaluation seeds) are also played by the target actor and by two exponential moving averages
of the online actor's weights, updated after every actor step. Only the evaluation differs
between the columns, so they compare the final policies of one and the same training run.

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/greedy_actors.py --seeds 0 1 2
    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/greedy_actors.py --env LunarLanderContinuous-v3

Prints each seed's final score per actor and the medians; ``--out`` keeps every evaluation.
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import statistics
from typing import Any

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import torch  # noqa: E402

from morl.agents.continuous_networks import NumpyActor  # noqa: E402
from morl.evaluate import evaluate_episodes  # noqa: E402
from morl.runs import TrainConfig  # noqa: E402
from morl.train import Callback, Run, train  # noqa: E402

AVERAGING_RATES = (1e-3, 2e-4)  # per actor step: horizons of about 1k and 5k actor steps


def score(evaluation: Any) -> float:
    """Mean Gymnasium score of an evaluation (the return itself on a scalar-reward env)."""
    scores = evaluation.gymnasium_scores
    return float(np.mean(scores if scores is not None else evaluation.returns.sum(axis=1)))


class OtherActors(Callback):
    """Keeps the moving averages and scores every actor at each of the run's evaluations."""

    def __init__(self) -> None:
        self.averages: dict[float, torch.nn.Module] | None = None
        self.actor_steps = 0
        self.rows: list[dict[str, float]] = []

    def on_step(self, run: Run, before: int) -> None:
        agent = run.agent
        if agent.actor_updates == self.actor_steps:
            return
        self.actor_steps = agent.actor_updates
        online = [p.detach() for p in agent.actor.parameters()]
        if self.averages is None:  # start from the first trained actor
            self.averages = {
                rate: copy.deepcopy(agent.actor).requires_grad_(False) for rate in AVERAGING_RATES
            }
            return
        for rate, average in self.averages.items():
            torch._foreach_lerp_([p.data for p in average.parameters()], online, rate)

    def on_evaluation(self, run: Run, rows: list[dict]) -> None:
        agent = run.agent
        row = {"step": agent.steps, "online": score(run.last_evaluation[1])}
        actors = {"target": agent.actor_target}
        for rate, average in (self.averages or {}).items():
            actors[f"average {rate:g}"] = average
        for name, module in actors.items():
            forward = NumpyActor(module)

            def policy(obs: np.ndarray, forward: NumpyActor = forward) -> np.ndarray:
                return agent.to_env_actions(forward(np.asarray(obs, np.float32)[None]))[0]

            config = run.config
            evaluation = evaluate_episodes(
                config.env_id, config.env_kwargs, policy, config.eval_episodes, config.seed
            )
            row[name] = score(evaluation)
        self.rows.append(row)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="morl/MOLunarLanderContinuous-v0")
    parser.add_argument("--preset", default="ddpg_lander_nstep")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--steps", type=int, default=150_000)
    parser.add_argument("--out", default=None, help="a JSON file for every evaluation")
    args = parser.parse_args()
    scalarizer = {"name": "gymnasium", "params": {}} if args.env.startswith("morl/") else None
    finals: dict[int, dict[str, float]] = {}
    every: dict[int, list[dict[str, float]]] = {}
    for seed in args.seeds:
        actors = OtherActors()
        config = TrainConfig(
            env_id=args.env,
            agent=args.preset,
            scalarizer=scalarizer,
            seed=seed,
            steps=args.steps,
            eval_every=10_000,
            eval_episodes=10,
            overrides={"greedy_actor": "online"},
        )
        train(config, progress=False, callbacks=[actors])
        finals[seed], every[seed] = actors.rows[-1], actors.rows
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
