"""``morl rollout``: a short rollout of the lander that prints its vector return per objective
and writes an animation of the first episode."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from morl.envs.video import record_episode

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
