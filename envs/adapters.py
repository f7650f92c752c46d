"""Every environment as a vector-reward environment, so agents treat them all alike.

``make_env`` returns the morl lander with its reward unchanged, and wraps any single-objective
gymnasium environment so that its reward is a float32 vector of shape (1,), with
``reward_dim == 1``, ``objectives == ("reward",)`` and a ``reward_space``.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, SyncVectorEnv


class VectorRewardEnv(gym.Wrapper):
    """Exposes ``reward_dim``, ``objectives`` and ``reward_space`` at the top of the wrapper
    stack, and turns a scalar reward into a float32 vector of one element."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        base = env.unwrapped
        reward_space = getattr(base, "reward_space", None)
        if reward_space is None:
            self.reward_dim = 1
            self.objectives: tuple[str, ...] = ("reward",)
            low, high = (
                env.unwrapped.reward_range
                if hasattr(base, "reward_range")
                else (
                    -np.inf,
                    np.inf,
                )
            )
            self.reward_space = gym.spaces.Box(
                np.float32(low), np.float32(high), shape=(1,), dtype=np.float32
            )
            self._scalar_reward = True
        else:
            self.reward_space = reward_space
            self.reward_dim = int(getattr(base, "reward_dim", reward_space.shape[0]))
            default_names = tuple(f"objective_{i}" for i in range(self.reward_dim))
            self.objectives = tuple(getattr(base, "objectives", default_names))
            self._scalar_reward = False

    def step(self, action: Any):
        obs, reward, terminated, truncated, info = self.env.step(action)
        if self._scalar_reward:
            reward = np.array([reward], dtype=np.float32)
        return obs, reward, terminated, truncated, info


def make_env(env_id: str, **kwargs: Any) -> gym.Env:
    """``gymnasium.make(env_id, **kwargs)`` with a vector reward (see the module docstring).

    The passive environment checker is off by default (``disable_env_checker=True``): it warns
    about vector rewards and costs time on every step; pass ``disable_env_checker=False`` to
    keep it.
    """
    import morl.envs  # noqa: F401  (registers the morl environments)

    kwargs.setdefault("disable_env_checker", True)
    try:
        env = gym.make(env_id, **kwargs)
    except gym.error.Error as error:
        raise ValueError(f"cannot make environment {env_id!r}: {error}") from error
    return VectorRewardEnv(env)


class VectorRewardSyncVectorEnv(SyncVectorEnv):
    """gymnasium's SyncVectorEnv with rewards of shape [num_envs, reward_dim].

    It runs in same-step autoreset mode: an episode's last observation arrives in
    ``info["final_obs"]`` (masked by ``info["_final_obs"]``) and the returned observation is
    already the next episode's first, so no reset transition is ever produced.
    """

    def __init__(self, env_fns, copy: bool = False) -> None:
        super().__init__(env_fns, copy=copy, autoreset_mode=AutoresetMode.SAME_STEP)
        first = self.envs[0]
        self.reward_dim = first.reward_dim
        self.objectives = first.objectives
        self.reward_space = first.reward_space
        self._rewards = np.zeros((self.num_envs, self.reward_dim), dtype=np.float32)


def make_vector_env(env_id: str, num_envs: int, **kwargs: Any) -> VectorRewardSyncVectorEnv:
    """``num_envs`` copies of ``make_env(env_id, **kwargs)`` in one same-step-autoreset vector env."""
    if num_envs < 1:
        raise ValueError(f"num_envs must be >= 1, got {num_envs}")
    return VectorRewardSyncVectorEnv([lambda: make_env(env_id, **kwargs) for _ in range(num_envs)])
