"""Training speed (environment steps per second) of morl's DQN against stable-baselines3's DQN.

Both use the thesis setting: MLP 64-64-32 with leaky ReLU, Adam lr 1e-3, batch 64, learning
after 100 transitions, a gradient step every 4 transitions, the target network copied every
100 transitions, one torch thread. Same env (gymnasium's LunarLander-v3), same number of steps,
measured in the same process one after the other.

    flock /tmp/morl-bench.lock .venv/bin/python benchmarks/train_speed.py --steps 30000
    .venv/bin/python benchmarks/train_speed.py --agent basic_dqn --env morl/MOLunarLander-v0 \
        --num-envs 1 --compare-backends   # morl's two gradient steps, no SB3
"""

from __future__ import annotations

import argparse
import json
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import torch  # noqa: E402

torch.set_num_threads(1)


def morl_steps_per_second(
    env_id: str, steps: int, num_envs: int, seed: int, agent: str, backend: str = "auto"
) -> float:
    from morl.train import TrainConfig, train

    config = TrainConfig(
        env_id=env_id,
        agent=agent,
        steps=steps,
        seed=seed,
        eval_every=0,
        eval_episodes=1,
        num_envs=num_envs,
        overrides={"backend": backend},
    )
    start = time.perf_counter()
    train(config, progress=False)
    # This includes one final greedy evaluation episode (at most 1000 env steps, no learning):
    # under 2% of the time at 30k steps, and it counts against morl.
    return steps / (time.perf_counter() - start)


def sb3_steps_per_second(env_id: str, steps: int, num_envs: int, seed: int) -> float:
    import gymnasium as gym
    from stable_baselines3 import DQN
    from stable_baselines3.common.env_util import make_vec_env

    env = make_vec_env(env_id, n_envs=num_envs, seed=seed) if num_envs > 1 else gym.make(env_id)
    model = DQN(
        "MlpPolicy",
        env,
        learning_rate=1e-3,
        batch_size=64,
        buffer_size=steps,
        learning_starts=100,
        # One gradient step per 4 transitions, over all envs (SB3 counts train_freq in vector
        # steps: 8 envs x 1 step with 2 gradient steps is the same ratio).
        train_freq=4 if num_envs == 1 else 1,
        gradient_steps=1 if num_envs == 1 else max(1, num_envs // 4),
        target_update_interval=100,
        exploration_fraction=3000 / steps,
        exploration_final_eps=0.01,
        policy_kwargs={"net_arch": [64, 64, 32], "activation_fn": torch.nn.LeakyReLU},
        seed=seed,
        device="cpu",
        verbose=0,
    )
    start = time.perf_counter()
    model.learn(total_timesteps=steps)
    return steps / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="LunarLander-v3")
    parser.add_argument("--steps", type=int, default=30_000)
    parser.add_argument("--num-envs", type=int, nargs="+", default=[1, 8])
    parser.add_argument("--agent", default="dqn")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--backend", default="auto", help="morl gradient step: auto, numpy, torch")
    parser.add_argument(
        "--compare-backends",
        action="store_true",
        help="time morl's torch (autograd) and numpy (hand-written) gradient steps against each "
        "other, one after the other, instead of against SB3",
    )
    args = parser.parse_args()
    if args.compare_backends:
        for num_envs in args.num_envs:
            speeds = {
                backend: morl_steps_per_second(
                    args.env, args.steps, num_envs, args.seed, args.agent, backend
                )
                for backend in ("torch", "numpy")
            }
            row = {"env": args.env, "agent": args.agent, "num_envs": num_envs}
            row.update({f"{b}_sps": round(v) for b, v in speeds.items()})
            row["numpy_over_torch"] = round(speeds["numpy"] / speeds["torch"], 2)
            print(json.dumps(row), flush=True)
        return
    rows = []
    for num_envs in args.num_envs:
        ours = morl_steps_per_second(
            args.env, args.steps, num_envs, args.seed, args.agent, args.backend
        )
        theirs = sb3_steps_per_second(args.env, args.steps, num_envs, args.seed)
        row = {
            "env": args.env,
            "agent": args.agent,
            "backend": args.backend,
            "num_envs": num_envs,
            "steps": args.steps,
            "morl_sps": round(ours),
            "sb3_sps": round(theirs),
            "ratio": round(ours / theirs, 2),
        }
        rows.append(row)
        print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
