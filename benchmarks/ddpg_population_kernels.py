"""The most a DDPG-family population can gain from stacking: its gradient step's bare kernels
for K members at once against one member's.

One gradient step of a preset (the critics' step, and the actor's step and Polyak step that
``policy_delay`` makes due every so often, counted at that rate) is timed as bare kernels on a
fixed random minibatch: ``critic_gradient``, Adam, ``actor_gradient``, Adam and ``polyak_step``,
with no replay, noise or bookkeeping around them. The same kernels run a solo step (K = 1) and a
population's stacked step (K members); their ratio per member bounds what stacking can give the
learning part of a run, whatever the code around it.

    OMP_NUM_THREADS=1 flock /tmp/morl-bench.lock .venv/bin/python benchmarks/ddpg_population_kernels.py --agent td3_lander
"""

from __future__ import annotations

import argparse
import json
import os
import time
from types import SimpleNamespace

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import torch  # noqa: E402

import morl.envs  # noqa: E402, F401  (registers the ids)
from morl import scalarizers  # noqa: E402
from morl.agents import make_agent  # noqa: E402
from morl.agents.ddpg.learner import actor_gradient, critic_gradient, polyak_step  # noqa: E402
from morl.agents.ddpg.population import DDPGPopulation  # noqa: E402
from morl.envs.adapters import make_env  # noqa: E402


def population(agent: str, overrides: dict, size: int) -> DDPGPopulation:
    """A fresh population of ``size`` members of ``agent`` on the continuous lander."""
    env = make_env("morl/MOLunarLanderContinuous-v0")
    members = [
        make_agent(
            agent,
            overrides,
            env.observation_space,
            env.action_space,
            env.reward_dim,
            scalarizers.get("linear", weights=[1.0, 0.0, 1.0, 1.0]),
            total_steps=100_000,
            seed=k,
        )
        for k in range(size)
    ]
    return DDPGPopulation(members)


def step_seconds(pop: DDPGPopulation, repeats: int) -> float:
    """The best time of one gradient step of every member (the actor's share included)."""
    config = pop.config
    size, batch = len(pop.members), config.batch_size
    rng = np.random.default_rng(0)
    obs_dim, action_dim = pop.members[0].obs_shape[0], pop.members[0].action_dim
    data = SimpleNamespace(
        obs=rng.standard_normal((size, batch, obs_dim), dtype=np.float32),
        next_obs=rng.standard_normal((size, batch, obs_dim), dtype=np.float32),
        actions=rng.uniform(-1, 1, (size, batch, action_dim)).astype(np.float32),
        rewards=rng.standard_normal((size, batch, 4), dtype=np.float32),
        discounts=np.full((size, batch), 0.98, dtype=np.float32),
    )
    draws = None
    if config.target_policy_noise > 0:
        draws = rng.standard_normal((size, batch, action_dim), dtype=np.float32)
    vector_mode = pop.members[0].vector_mode

    def critic() -> None:
        critic_gradient(pop.maths, data, pop.weights, draws, config)
        pop.critic_optimizer.step()

    def actor() -> None:
        actor_gradient(pop.maths, data.obs, pop.weights, vector_mode)
        pop.actor_optimizer.step()
        polyak_step(pop.stacks, np.float32(config.tau))

    def best(function) -> float:
        times = []
        for _ in range(repeats):
            start = time.perf_counter()
            function()
            times.append(time.perf_counter() - start)
        return min(times)

    return best(critic) + best(actor) / config.policy_delay


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--agent", default="td3_lander", help="a DDPG-family preset")
    parser.add_argument("--overrides", type=json.loads, default={}, help="as JSON")
    parser.add_argument("--sizes", default="1,8", help="population sizes K (1 first)")
    parser.add_argument("--repeats", type=int, default=200, help="timed calls, best taken")
    args = parser.parse_args()
    torch.set_num_threads(1)
    per_member = {}
    for size in (int(value) for value in args.sizes.split(",")):
        seconds = step_seconds(population(args.agent, args.overrides, size), args.repeats)
        per_member[size] = seconds / size
    solo = per_member[min(per_member)]
    print(
        f"{args.agent} {args.overrides or ''}: one gradient step's bare kernels, best of {args.repeats}"
    )
    print("| K | us per member | solo over that |")
    print("|---|---|---|")
    for size, seconds in per_member.items():
        print(f"| {size} | {seconds * 1e6:.0f} | {solo / seconds:.2f}x |")


if __name__ == "__main__":
    main()
