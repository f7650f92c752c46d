"""``morl rollout``: a short rollout of the lander that prints its vector return per objective
and writes an animation of the first episode."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from morl import limits
from morl.cli_args import int_at_least
from morl.envs import CONTINUOUS_ID, DISCRETE_ID, OBJECTIVES
from morl.envs.video import record_episode
from morl.extras import MissingExtraError

POLICIES = ("random", "noop")


def make_policy(name: str, env: gym.Env, seed: int) -> Callable[[np.ndarray], Any]:
    """A policy by name: ``random`` (uniform actions, seeded) or ``noop`` (engines off)."""
    if name == "random":
        env.action_space.seed(seed)
        return lambda observation: env.action_space.sample()
    if name == "noop":
        noop = np.zeros(2, dtype=np.float32) if isinstance(env.action_space, gym.spaces.Box) else 0
        return lambda observation: noop
    raise ValueError(f"unknown policy {name!r}; allowed: {', '.join(POLICIES)}")


def rollout(
    env_id: str, episodes: int, seed: int, policy_name: str, animation: Path | None
) -> np.ndarray:
    """Run ``episodes`` episodes and return their vector returns, shape (episodes, reward_dim)."""
    if episodes < 1:
        raise ValueError(f"episodes={episodes!r} must be at least 1")
    # The passive env checker warns on every vector reward; MO-Gymnasium's make disables it too.
    env = gym.make(
        env_id,
        render_mode="rgb_array" if animation is not None else None,
        disable_env_checker=True,
    )
    policy = make_policy(policy_name, env, seed)
    returns = []
    try:
        for episode in range(episodes):
            episode_seed = seed + episode
            if episode == 0 and animation is not None:
                returns.append(record_episode(env, policy, animation, seed=episode_seed))
                continue
            observation, _ = env.reset(seed=episode_seed)
            total = np.zeros(env.unwrapped.reward_dim)
            while True:
                observation, reward, terminated, truncated, _ = env.step(policy(observation))
                total += reward
                if terminated or truncated:
                    break
            returns.append(total)
    finally:
        env.close()
    return np.array(returns)


def _run(args: argparse.Namespace) -> int:
    env_id = CONTINUOUS_ID if args.continuous else DISCRETE_ID
    animation = None if args.no_animation else Path(args.animation)
    try:
        returns = rollout(env_id, args.episodes, args.seed, args.policy, animation)
    except (ValueError, MissingExtraError) as error:
        # A suffix that is no animation format, or MP4 without its extra: said before playing.
        print(f"morl rollout: --animation {args.animation}: {error}", file=sys.stderr)
        return 2
    objectives = OBJECTIVES
    print(f"{env_id}: {args.episodes} episode(s) of the {args.policy} policy, seed {args.seed}")
    width = max(len(name) for name in objectives)
    print(f"{'objective':<{width}}  {'mean':>10}  {'std':>10}")
    for index, name in enumerate(objectives):
        column = returns[:, index]
        print(f"{name:<{width}}  {column.mean():>10.3f}  {column.std():>10.3f}")
    if animation is not None:
        print(f"animation of episode 0 written to {animation}")
    return 0


def register(subparsers: Any) -> None:
    """Add the ``rollout`` subcommand."""
    parser = subparsers.add_parser(
        "rollout",
        help="roll out the lander; print the vector return per objective, write an animation",
        description=__doc__.replace("\n", " "),
    )
    parser.add_argument(
        "--episodes", type=int_at_least(1, limits.EVAL_EPISODES), default=5, help="episodes to run"
    )
    parser.add_argument(
        "--seed",
        type=int_at_least(0, maximum=limits.MAX_SEED),
        default=0,
        help="seed of the first episode",
    )
    parser.add_argument(
        "--policy",
        choices=POLICIES,
        default="random",
        help="random: uniform random actions (seeded by --seed); noop: the engines stay off",
    )
    parser.add_argument("--continuous", action="store_true", help="continuous actions")
    parser.add_argument(
        "--animation",
        default="results/rollout.gif",
        help="where to write episode 0 (.gif, or .mp4 with imageio-ffmpeg)",
    )
    parser.add_argument("--no-animation", action="store_true", help="write no animation")
    parser.set_defaults(func=_run)
