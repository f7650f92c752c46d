"""Training speed (environment steps per second) of morl's A2C and PPO against stable-baselines3's.

Both sides train with the same settings on the same env (Gymnasium's Box2D LunarLander-v3),
one after the other in one process, on one torch thread: 64-64 tanh actor and critic networks
with orthogonal initialisation, and for each case the settings below. SB3's defaults fill in
what a case does not name, and morl's overrides are set to those defaults.

    flock /tmp/morl-bench.lock .venv/bin/python benchmarks/actor_critic_speed.py
    flock /tmp/morl-bench.lock .venv/bin/python benchmarks/actor_critic_speed.py --profile a2c_thesis
"""

from __future__ import annotations

import argparse
import json
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import torch  # noqa: E402

torch.set_num_threads(1)

# The rl-zoo settings as morl overrides, shared with the learning benchmark.
from learning import ZOO_A2C_LANDER, ZOO_PPO_LANDER  # noqa: E402

# name: (morl preset, num_envs, morl overrides, SB3 class, SB3 keyword arguments)
CASES = {
    # rl-baselines3-zoo's A2C for LunarLander: 8 envs, 5 steps, RMSprop, gamma 0.995,
    # learning rate linear from 8.3e-4, entropy 1e-5.
    "a2c_zoo": (
        "a2c",
        8,
        ZOO_A2C_LANDER,
        "A2C",
        {"n_steps": 5, "gamma": 0.995, "learning_rate": "lin_8.3e-4", "ent_coef": 1e-5},
    ),
    # The thesis's A2C: 16 envs, 10 steps, Adam at 1e-3, gamma 0.99, entropy 0.001, no clipping.
    "a2c_thesis": (
        "a2c",
        16,
        {},
        "A2C",
        {
            "n_steps": 10,
            "gamma": 0.99,
            "learning_rate": 1e-3,
            "ent_coef": 0.001,
            "vf_coef": 0.5,
            "use_rms_prop": False,
            "max_grad_norm": 1e10,
        },
    ),
    # rl-baselines3-zoo's PPO for LunarLander: 16 envs x 1024 steps, minibatches of 64,
    # 4 epochs, GAE 0.98, gamma 0.999, entropy 0.01.
    "ppo_zoo": (
        "ppo",
        16,
        ZOO_PPO_LANDER,
        "PPO",
        {
            "n_steps": 1024,
            "batch_size": 64,
            "n_epochs": 4,
            "gae_lambda": 0.98,
            "gamma": 0.999,
            "ent_coef": 0.01,
        },
    ),
}


def morl_steps_per_second(case: str, env_id: str, steps: int, seed: int) -> float:
    from morl.train import TrainConfig, train

    preset, num_envs, overrides, _, _ = CASES[case]
    config = TrainConfig(
        env_id=env_id,
        agent=preset,
        steps=steps,
        seed=seed,
        eval_every=0,
        eval_episodes=1,
        num_envs=num_envs,
        overrides=overrides,
    )
    start = time.perf_counter()
    train(config, progress=False)
    # This includes one final greedy evaluation episode (at most 1000 steps, no learning),
    # which counts against morl.
    return steps / (time.perf_counter() - start)


def sb3_steps_per_second(case: str, env_id: str, steps: int, seed: int) -> float:
    import stable_baselines3
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.utils import get_linear_fn

    _, num_envs, _, algorithm, kwargs = CASES[case]
    kwargs = dict(kwargs)
    rate = kwargs.get("learning_rate")
    if isinstance(rate, str) and rate.startswith("lin_"):
        kwargs["learning_rate"] = get_linear_fn(float(rate[4:]), 0.0, 1.0)
    env = make_vec_env(env_id, n_envs=num_envs, seed=seed)
    model = getattr(stable_baselines3, algorithm)(
        "MlpPolicy", env, seed=seed, device="cpu", verbose=0, **kwargs
    )
    start = time.perf_counter()
    model.learn(total_timesteps=steps)
    return steps / (time.perf_counter() - start)


def profile(case: str, env_id: str, steps: int, seed: int) -> None:
    """Where morl's time goes: the share of the env batch, acting and observing (updates)."""
    import cProfile
    import pstats

    profiler = cProfile.Profile()
    profiler.enable()
    morl_steps_per_second(case, env_id, steps, seed)
    profiler.disable()
    stats = pstats.Stats(profiler).stats
    total = sum(entry[2] for entry in stats.values())  # total own time
    shares = {}
    for (path, _, name), entry in stats.items():
        key = {
            ("env_batch.py", "step"): "env batch step (envs, wrappers)",
            ("on_policy.py", "act"): "act (numpy forward, sampling)",
            ("on_policy.py", "observe"): "observe (storage, and the updates it triggers)",
            ("on_policy.py", "update"): "update (advantages, gradient steps)",
        }.get((os.path.basename(path), name))
        if key is not None:
            shares[key] = entry[3]  # cumulative time
    print(json.dumps({k: f"{100 * v / total:.0f}%" for k, v in shares.items()}))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("cases", nargs="*", default=list(CASES), help=", ".join(CASES))
    parser.add_argument("--env", default="LunarLander-v3")
    parser.add_argument("--steps", type=int, default=100_000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--profile", action="store_true", help="morl's time shares only")
    args = parser.parse_args()
    for case in args.cases:
        if case not in CASES:
            raise SystemExit(f"unknown case {case!r}; cases: {', '.join(CASES)}")
        if args.profile:
            profile(case, args.env, args.steps, args.seed)
            continue
        ours = morl_steps_per_second(case, args.env, args.steps, args.seed)
        theirs = sb3_steps_per_second(case, args.env, args.steps, args.seed)
        row = {
            "case": case,
            "env": args.env,
            "steps": args.steps,
            "morl_sps": round(ours),
            "sb3_sps": round(theirs),
            "ratio": round(ours / theirs, 2),
        }
        print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
