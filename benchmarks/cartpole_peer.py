"""CartPole-v1 DQN: morl's Q-values beside stable-baselines3's, with the same settings.

Both sides train the ``dqn`` preset's settings (``morl.agents.make_config``, with ``--set``
overrides on top, e.g. the README's ``learning_rate=5e-4``): the same MLP (leaky ReLU,
Glorot-uniform weights and zero biases, which SB3's network is re-initialised to), Huber loss,
Adam, learning rate, batch, replay capacity, learning starts, one gradient step per
``train_every`` transitions, the target copied every ``target_update_every`` transitions,
gamma, no gradient clipping, and morl's epsilon schedule (SB3's own is replaced by it).

Every ``--probe-every`` steps each side's Q-values are read the same way: the online network's
mean Q(s, a) over every transition in its replay (``q_replay``, the whole-replay form of the
``q_mean`` column of ``metrics.csv``) and the largest max_a Q(s, a) there (``q_max``). With a
reward of 1 per step and gamma 0.99 no true value exceeds 1 / (1 - gamma) = 100. The final
greedy evaluation is the same ``morl.evaluate.evaluate_policy`` (10 episodes, the run's seed)
for both. One side and its seeds per call, one at a time:

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/cartpole_peer.py --side morl --seeds 0 1 2 \
        --set learning_rate=5e-4
    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/cartpole_peer.py --side sb3 --seeds 0 1 2 \
        --set learning_rate=5e-4

Each seed prints one JSON line (its probes and final evaluation; on morl's side also the
distinct rewards and discounts in its replay at the end, and the share of terminal transitions),
then a summary line with the median final evaluation over the seeds.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from typing import Any

import numpy as np

os.environ.setdefault("OMP_NUM_THREADS", "1")

from learning import sb3_dqn_schedule  # noqa: E402  (benchmarks/, after the thread setting)

ENV_ID = "CartPole-v1"
EVAL_EPISODES = 10


def replay_q(q_of: Any, obs: np.ndarray, actions: np.ndarray) -> tuple[float, float]:
    """Mean Q(s, a) over the stored transitions and the largest max_a Q(s, a) among them;
    ``q_of`` maps observations [n, 4] to Q-values [n, A]."""
    q = np.asarray(q_of(obs), dtype=np.float64)
    taken = q[np.arange(len(actions)), actions.reshape(-1)]
    return float(taken.mean()), float(q.max())


def run_morl(seed: int, steps: int, overrides: dict[str, str], probe_every: int) -> dict:
    """Train morl's ``dqn`` preset as ``morl train`` does; probe its replay's Q-values."""
    from morl.train import Callback, TrainConfig, train

    probes: dict[int, tuple[float, float]] = {}
    replay_facts: dict[str, Any] = {}

    class Probe(Callback):
        def on_step(self, run: Any, before: int) -> None:
            agent = run.agent
            if agent.steps // probe_every != before // probe_every:
                n = len(agent.replay)
                probes[agent.steps] = replay_q(
                    agent.q_values, agent.replay.obs[:n], agent.replay.actions[:n]
                )
            if agent.steps >= steps:
                # What the targets are built from: CartPole pays 1 a step, and a transition
                # bootstraps with gamma unless its episode terminated there.
                n = len(agent.replay)
                discounts = agent.replay.discounts[:n]
                replay_facts["rewards"] = np.unique(agent.replay.rewards[:n]).tolist()
                replay_facts["discounts"] = np.unique(discounts).tolist()
                replay_facts["terminal_share"] = round(float(np.mean(discounts == 0.0)), 4)

    config = TrainConfig(
        env_id=ENV_ID, agent="dqn", seed=seed, steps=steps, overrides=dict(overrides)
    )
    start = time.perf_counter()
    result = train(config, progress=False, callbacks=[Probe()])
    seconds = time.perf_counter() - start
    record = _record("morl", seed, probes, result.final_evaluation["utility_mean"], seconds)
    return {**record, "replay": replay_facts}


def run_sb3(seed: int, steps: int, overrides: dict[str, str], probe_every: int) -> dict:
    """Train stable-baselines3's DQN with the preset's settings; probe its replay likewise."""
    import gymnasium as gym
    import torch
    from stable_baselines3 import DQN
    from stable_baselines3.common.callbacks import BaseCallback

    from morl.agents import make_config
    from morl.agents.dqn.learner import epsilon_at
    from morl.evaluate import evaluate_policy

    torch.set_num_threads(1)
    config = make_config("dqn", overrides)
    if config.double_q or config.dueling or config.prioritized or config.n_step != 1:
        raise SystemExit("SB3's DQN has no double Q, dueling, prioritized or n-step option")
    if config.max_grad_norm is not None or config.loss != "huber" or config.tau != 1.0:
        raise SystemExit("this comparison maps huber loss, no clipping and hard updates only")
    model = DQN(
        "MlpPolicy",
        gym.make(ENV_ID),
        **sb3_dqn_schedule(config, steps),
        # The norm is clipped to infinity: no clipping, as in the preset.
        max_grad_norm=float("inf"),
        policy_kwargs={
            "net_arch": list(config.hidden_sizes),
            "activation_fn": lambda: torch.nn.LeakyReLU(config.leaky_relu_slope),
            "optimizer_kwargs": {"eps": config.adam_eps},
        },
        seed=seed,
        device="cpu",
        verbose=0,
    )
    if config.init == "glorot":
        # SB3 keeps nn.Linear's default initialisation; the preset draws Glorot-uniform
        # weights and zero biases. The optimiser holds the same tensors, so it needs no rebuild.
        generator = torch.Generator().manual_seed(seed)
        with torch.no_grad():
            for module in model.q_net.modules():
                if isinstance(module, torch.nn.Linear):
                    torch.nn.init.xavier_uniform_(module.weight, generator=generator)
                    torch.nn.init.zeros_(module.bias)
            model.q_net_target.load_state_dict(model.q_net.state_dict())
    # morl's epsilon as a function of the step (SB3 passes the fraction of the run left).
    model.exploration_schedule = lambda remaining: epsilon_at(
        config, round((1.0 - remaining) * steps)
    )
    probes: dict[int, tuple[float, float]] = {}

    class Probe(BaseCallback):
        def _on_step(self) -> bool:
            if self.num_timesteps % probe_every == 0:
                buffer = model.replay_buffer
                n = buffer.size()
                obs = buffer.observations[:n, 0]
                actions = buffer.actions[:n, 0].astype(np.int64)

                def q_of(x: np.ndarray) -> np.ndarray:
                    with torch.no_grad():
                        return model.q_net(torch.as_tensor(x)).numpy()

                probes[self.num_timesteps] = replay_q(q_of, obs, actions)
            return True

    start = time.perf_counter()
    model.learn(steps, callback=Probe())
    seconds = time.perf_counter() - start
    returns = evaluate_policy(
        ENV_ID,
        {},
        lambda obs: int(model.predict(obs, deterministic=True)[0]),
        EVAL_EPISODES,
        seed,
    )
    return _record("sb3", seed, probes, float(returns[:, 0].mean()), seconds)


def _record(
    side: str, seed: int, probes: dict[int, tuple[float, float]], final: float, seconds: float
) -> dict:
    return {
        "side": side,
        "seed": seed,
        "final_eval": round(final, 2),
        "seconds": round(seconds, 1),
        "q_replay": {step: round(q[0], 2) for step, q in sorted(probes.items())},
        "q_max": {step: round(q[1], 2) for step, q in sorted(probes.items())},
    }


def main() -> None:
    """Train one side on each seed; print a JSON line per seed and a summary."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--side", choices=("morl", "sb3"), required=True)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--steps", type=int, default=20_000)
    parser.add_argument("--probe-every", type=int, default=1000)
    parser.add_argument(
        "--set", action="append", default=[], metavar="NAME=VALUE", help="a dqn override"
    )
    args = parser.parse_args()
    overrides = dict(item.split("=", 1) for item in args.set)
    run = run_morl if args.side == "morl" else run_sb3
    finals = []
    for seed in args.seeds:
        record = run(seed, args.steps, overrides, args.probe_every)
        finals.append(record["final_eval"])
        print(json.dumps(record), flush=True)
    summary = {
        "side": args.side,
        "overrides": overrides,
        "steps": args.steps,
        "seeds": args.seeds,
        "final_evals": finals,
        "median_final_eval": statistics.median(finals),
    }
    print(json.dumps(summary), flush=True)


if __name__ == "__main__":
    main()
