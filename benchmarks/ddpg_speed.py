"""Training speed of morl's DDPG and TD3 against stable-baselines3's, and against a bare update.

For each setting (network widths, batch) and algorithm, one process measures in turn:

- ``floor``: the cost of a bare eager-torch update (nn.Linear MLPs, torch.optim.Adam, no
  replay, no env), the update every DDPG/TD3 implementation in eager torch must pay for;
- ``morl``: morl's ``train`` on Gymnasium's LunarLanderContinuous-v3 (Box2D);
- ``sb3``: stable-baselines3's DDPG or TD3 on the same env with the same settings.

Both libraries take ``--warmup`` random steps first (no updates) and then one gradient step
per transition; the steps/s is timed over the steps after the warm-up only. One torch thread
unless ``--threads``.

    flock /tmp/morl-bench.lock .venv/bin/python benchmarks/ddpg_speed.py
    flock /tmp/morl-bench.lock .venv/bin/python benchmarks/ddpg_speed.py --threads 2
    flock /tmp/morl-bench.lock .venv/bin/python benchmarks/ddpg_speed.py --profile
"""

from __future__ import annotations

import argparse
import json
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import torch  # noqa: E402
import torch.nn.functional as F  # noqa: E402
from torch import nn  # noqa: E402

# name: (hidden sizes, batch size)
SETTINGS = {
    "zoo_400_300_b256": ((400, 300), 256),
    "cleanrl_256_256_b256": ((256, 256), 256),
    "400_300_b100": ((400, 300), 100),
}
ALGORITHMS = ("ddpg", "td3")


def _mlp(sizes: list[int], tanh: bool) -> nn.Sequential:
    layers: list[nn.Module] = []
    for i, (a, b) in enumerate(zip(sizes[:-1], sizes[1:], strict=True)):
        layers.append(nn.Linear(a, b))
        if i < len(sizes) - 2:
            layers.append(nn.ReLU())
    if tanh:
        layers.append(nn.Tanh())
    return nn.Sequential(*layers)


def floor_updates_per_second(
    algorithm: str, hidden: tuple[int, ...], batch: int, updates: int
) -> float:
    """Updates/s of the textbook eager-torch update, one actor step per critic step for DDPG
    and every second one for TD3 (as SB3's defaults)."""
    obs_dim, action_dim = 8, 2
    twin = algorithm == "td3"
    actor = _mlp([obs_dim, *hidden, action_dim], tanh=True)
    critics = [_mlp([obs_dim + action_dim, *hidden, 1], tanh=False) for _ in range(1 + twin)]
    actor_target = _mlp([obs_dim, *hidden, action_dim], tanh=True)
    critic_targets = [_mlp([obs_dim + action_dim, *hidden, 1], tanh=False) for _ in critics]
    actor_optimizer = torch.optim.Adam(actor.parameters(), lr=1e-3)
    critic_optimizer = torch.optim.Adam([p for c in critics for p in c.parameters()], lr=1e-3)
    obs = torch.randn(batch, obs_dim)
    actions = torch.rand(batch, action_dim) * 2 - 1
    rewards = torch.randn(batch, 1)
    next_obs = torch.randn(batch, obs_dim)
    not_done = torch.ones(batch, 1)
    online = [*actor.parameters(), *(p for c in critics for p in c.parameters())]
    targets = [*actor_target.parameters(), *(p for c in critic_targets for p in c.parameters())]

    def update(index: int) -> None:
        with torch.no_grad():
            next_actions = actor_target(next_obs)
            if twin:
                noise = (torch.randn_like(next_actions) * 0.2).clamp(-0.5, 0.5)
                next_actions = (next_actions + noise).clamp(-1, 1)
            next_input = torch.cat((next_obs, next_actions), 1)
            next_q = (
                torch.min(*(c(next_input) for c in critic_targets))
                if twin
                else (critic_targets[0](next_input))
            )
            y = rewards + 0.99 * not_done * next_q
        current = torch.cat((obs, actions), 1)
        loss = sum(F.mse_loss(c(current), y) for c in critics)
        critic_optimizer.zero_grad()
        loss.backward()
        critic_optimizer.step()
        if not twin or index % 2 == 0:
            actor_loss = -critics[0](torch.cat((obs, actor(obs)), 1)).mean()
            actor_optimizer.zero_grad()
            actor_loss.backward()
            actor_optimizer.step()
            with torch.no_grad():
                for t, p in zip(targets, online, strict=True):
                    t.mul_(0.995).add_(p, alpha=0.005)

    for i in range(50):
        update(i)
    start = time.perf_counter()
    for i in range(updates):
        update(i)
    return updates / (time.perf_counter() - start)


def update_milliseconds(backend: str, hidden: tuple[int, ...], batch: int, updates: int) -> float:
    """Milliseconds per TD3 update of morl's learner on a filled replay of random data, with
    the numpy or the torch backend (no env)."""
    from gymnasium import spaces

    from morl import scalarizers
    from morl.agents.ddpg.config import DDPG_PRESETS, DDPGConfig
    from morl.agents.ddpg.learner import DDPGLearner
    from morl.agents.protocol import RunSettings, VectorStep

    config = DDPGConfig().with_overrides(
        {
            **DDPG_PRESETS["td3"],
            "actor_hidden_sizes": list(hidden),
            "critic_hidden_sizes": list(hidden),
            "batch_size": batch,
            "learning_starts": batch,
            "backend": backend,
        }
    )
    space = spaces.Box(-1.0, 1.0, (2,), np.float32)
    run = RunSettings((8,), 1, scalarizers.Linear([1.0]), total_steps=10_000)
    agent = DDPGLearner(config, space, run)
    rng = np.random.default_rng(0)
    for _ in range(batch + 1):
        obs = rng.standard_normal((1, 8)).astype(np.float32)
        agent.observe(
            VectorStep(
                obs,
                agent.act(obs),
                rng.standard_normal((1, 1)).astype(np.float32),
                obs,
                np.zeros(1, bool),
                np.zeros(1, bool),
            )
        )
    for _ in range(20):
        agent.train_step()
    start = time.perf_counter()
    for _ in range(updates):
        agent.train_step()
    return 1e3 * (time.perf_counter() - start) / updates


def morl_overrides(algorithm: str, hidden: tuple[int, ...], batch: int, warmup: int) -> dict:
    """morl's overrides that match SB3's defaults for ``algorithm`` at this setting."""
    return {
        "actor_hidden_sizes": list(hidden),
        "critic_hidden_sizes": list(hidden),
        "batch_size": batch,
        "learning_starts": warmup,
        "actor_learning_rate": 1e-3,
        "critic_learning_rate": 1e-3,
        "policy_delay": 2 if algorithm == "td3" else 1,
        "buffer_size": None,
    }


def morl_steps_per_second(
    algorithm: str,
    hidden: tuple[int, ...],
    batch: int,
    env_id: str,
    warmup: int,
    steps: int,
    threads: int,
) -> float:
    from morl.train import Callback, TrainConfig, train

    marks: dict[str, float] = {}

    class Clock(Callback):
        def on_step(self, run, before):  # noqa: ANN001
            if before < warmup <= run.agent.steps:
                marks["start"] = time.perf_counter()
            if before < warmup + steps <= run.agent.steps:
                marks["end"] = time.perf_counter()

    overrides = morl_overrides(algorithm, hidden, batch, warmup)
    overrides["torch_threads"] = threads
    config = TrainConfig(
        env_id=env_id,
        agent=algorithm,
        steps=warmup + steps,
        seed=0,
        eval_every=0,
        eval_episodes=1,
        overrides=overrides,
    )
    train(config, progress=False, callbacks=[Clock()])
    return steps / (marks["end"] - marks["start"])


def sb3_steps_per_second(
    algorithm: str,
    hidden: tuple[int, ...],
    batch: int,
    env_id: str,
    warmup: int,
    steps: int,
    threads: int,
) -> float:
    import gymnasium as gym
    import stable_baselines3
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.noise import NormalActionNoise

    torch.set_num_threads(threads)
    marks: dict[str, float] = {}

    class Clock(BaseCallback):
        def _on_step(self) -> bool:
            if self.num_timesteps == warmup:
                marks["start"] = time.perf_counter()
            if self.num_timesteps == warmup + steps:
                marks["end"] = time.perf_counter()
            return True

    env = gym.make(env_id)
    model = getattr(stable_baselines3, algorithm.upper())(
        "MlpPolicy",
        env,
        learning_starts=warmup,
        batch_size=batch,
        action_noise=NormalActionNoise(np.zeros(2), 0.1 * np.ones(2)),
        policy_kwargs={"net_arch": list(hidden)},
        seed=0,
        device="cpu",
        verbose=0,
    )
    model.learn(total_timesteps=warmup + steps, callback=Clock())
    return steps / (marks["end"] - marks["start"])


# Functions whose cumulative time the profile reports, by (file, function).
_PROFILED = {
    ("env_batch.py", "step"): "env batch step (Box2D)",
    ("ddpg.py", "act"): "act (numpy actor forward, noise)",
    ("ddpg.py", "train_step"): "update, all of it",
    ("replay.py", "sample"): "  replay sampling",
    ("continuous_networks.py", "forward"): "  network forwards (actor and critics)",
    ("__init__.py", "backward"): "  backward passes (autograd)",
    ("ddpg.py", "_actor_step"): "  actor step (forward, backward, Adam)",
    ("optimizer.py", "wrapper"): "  Adam steps (fused)",
    ("ddpg.py", "polyak_update"): "  Polyak update",
}


def profile(
    algorithm: str, hidden: tuple[int, ...], batch: int, env_id: str, warmup: int, steps: int
) -> None:
    """Where morl's time goes: cumulative shares of the whole run (warm-up included)."""
    import cProfile
    import pstats

    profiler = cProfile.Profile()
    profiler.enable()
    morl_steps_per_second(algorithm, hidden, batch, env_id, warmup, steps, 1)
    profiler.disable()
    stats = pstats.Stats(profiler).stats
    total = sum(entry[2] for entry in stats.values())
    shares: dict[str, float] = {}
    for (path, _, name), entry in stats.items():
        label = _PROFILED.get((os.path.basename(path), name))
        if label is not None:
            shares[label] = shares.get(label, 0.0) + entry[3]
    print(json.dumps({"setting": f"{hidden} b{batch}", "algorithm": algorithm}))
    for label in _PROFILED.values():
        if label in shares:
            print(f"{label:45s} {100 * shares[label] / total:5.1f}%")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("settings", nargs="*", default=list(SETTINGS), help=", ".join(SETTINGS))
    parser.add_argument("--algorithms", nargs="*", default=list(ALGORITHMS))
    parser.add_argument("--env", default="LunarLanderContinuous-v3")
    parser.add_argument("--warmup", type=int, default=1000)
    parser.add_argument("--steps", type=int, default=2000, help="timed steps after the warm-up")
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--no-sb3", action="store_true", help="floor and morl only")
    parser.add_argument("--profile", action="store_true", help="morl's time shares only")
    parser.add_argument(
        "--backends",
        action="store_true",
        help="ms per TD3 update of morl's numpy and torch backends at small and large widths",
    )
    args = parser.parse_args()
    if args.backends:
        for hidden, batch in (((64, 64), 64), ((128, 128), 128), ((256, 256), 256)):
            row = {"hidden": list(hidden), "batch": batch}
            for backend in ("numpy", "torch"):
                row[f"{backend}_ms"] = round(update_milliseconds(backend, hidden, batch, 200), 2)
            print(json.dumps(row), flush=True)
        return
    torch.set_num_threads(args.threads)
    for name in args.settings:
        if name not in SETTINGS:
            raise SystemExit(f"unknown setting {name!r}; settings: {', '.join(SETTINGS)}")
        hidden, batch = SETTINGS[name]
        for algorithm in args.algorithms:
            common = (algorithm, hidden, batch, args.env, args.warmup, args.steps)
            if args.profile:
                profile(*common)
                continue
            torch.set_num_threads(args.threads)
            floor = floor_updates_per_second(algorithm, hidden, batch, args.steps)
            ours = morl_steps_per_second(*common, args.threads)
            row = {
                "setting": name,
                "algorithm": algorithm,
                "threads": args.threads,
                "floor_updates_per_s": round(floor, 1),
                "morl_sps": round(ours, 1),
                "morl_vs_floor": round(ours / floor, 3),
            }
            if not args.no_sb3:
                theirs = sb3_steps_per_second(*common, args.threads)
                row["sb3_sps"] = round(theirs, 1)
                row["morl_vs_sb3"] = round(ours / theirs, 2)
            print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
