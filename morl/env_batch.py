"""The training envs of a run, stepped as one batch with same-step autoreset.

gymnasium's ``SyncVectorEnv`` does the same job, but merging each env's ``info`` into the
batch's costs more than a step of the lander, and a training loop reads none of it. This batch
steps plain ``make_env`` envs in a loop and keeps only what learning needs: observations,
vector rewards, the two end flags, and each ended episode's true last observation. Its
trajectories are those of ``SyncVectorEnv`` in same-step mode with the same seeds: an ended
env is reset at once (without a seed, so its own generator goes on), and the next
observation to act on is the new episode's first.

From ``BATCH_PAYS_FROM`` envs of morl's lander on, the batch hands them to a ``LanderBatch``,
which steps them together on the same trajectories, bit for bit, at a lower cost per lander.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

from morl.messages import allowed_list, suggest


class EnvBatch:
    """``num_envs`` envs seen as one: ``step`` then ``advance``.

    After ``step(actions)``, ``next_obs`` holds each transition's next state (the true last
    observation where an episode ended), with ``rewards``, ``terminated`` and ``truncated``;
    ``advance`` then moves ``obs`` to the observations to act on next.
    """

    def __init__(
        self, env_id: str, env_kwargs: dict[str, Any], num_envs: int, seeds: list[int]
    ) -> None:
        from morl.envs.adapters import make_env
        from morl.envs.lander_batch import BATCH_PAYS_FROM, LanderBatch

        if num_envs < 1:
            raise ValueError(f"num_envs must be >= 1, got {num_envs}")
        if len(seeds) != num_envs:
            raise ValueError(f"{len(seeds)} seeds for {num_envs} envs")
        self.n = num_envs
        self.envs = []
        try:
            for _ in range(num_envs):
                self.envs.append(make_env(env_id, **env_kwargs))
        except BaseException:
            self.close()
            raise
        first = self.envs[0]
        self.action_space = first.action_space
        self.observation_space = first.observation_space
        self.reward_dim = first.reward_dim
        self.objectives = tuple(first.objectives)
        self._discrete = isinstance(self.action_space, spaces.Discrete)
        shape = self.observation_space.shape
        self.obs = np.zeros((num_envs, *shape), dtype=np.float32)
        self.next_obs = np.zeros_like(self.obs)
        self._after = np.zeros_like(self.obs)
        self.rewards = np.zeros((num_envs, self.reward_dim), dtype=np.float32)
        self.terminated = np.zeros(num_envs, dtype=bool)
        self.truncated = np.zeros(num_envs, dtype=bool)
        for i, (env, seed) in enumerate(zip(self.envs, seeds, strict=True)):
            self.obs[i], _ = env.reset(seed=int(seed))
        # The landers of ``envs`` stepped together, where that pays (None: one by one).
        self.landers = LanderBatch.adopt(self.envs) if num_envs >= BATCH_PAYS_FROM else None

    def step(self, actions: np.ndarray) -> None:
        """Step every env with its action; ended episodes restart at once."""
        if self.landers is not None:
            self.landers.step_into(
                actions, self.next_obs, self.rewards, self.terminated, self.truncated, self._after
            )
            return
        for i, env in enumerate(self.envs):
            action = int(actions[i]) if self._discrete else actions[i]
            obs, reward, terminated, truncated, _ = env.step(action)
            self.next_obs[i] = obs
            self.rewards[i] = reward
            self.terminated[i] = terminated
            self.truncated[i] = truncated
            if terminated or truncated:
                obs, _ = env.reset()
            self._after[i] = obs

    def advance(self) -> None:
        """Move ``obs`` to the observations to act on next."""
        self.obs[:] = self._after

    def close(self) -> None:
        """Close every env."""
        for env in self.envs:
            env.close()


RENDERING_KWARGS = ("render_mode",)
"""Env keywords that a training run must not set: it draws nothing, and a window
(``render_mode=human``) would slow every step to the screen's frame rate."""


def rendering_kwarg_problem(key: str) -> str | None:
    """Why ``key`` may not be set on an env that trains or evaluates, or None."""
    if key in RENDERING_KWARGS:
        return (
            f"{key} is not a training setting; training draws nothing (allowed: leave it out, "
            "and record a policy with morl render CHECKPOINT)"
        )
    return None


def check_env_kwargs(env_id: str, env_kwargs: dict[str, Any], where: str = "env_kwargs") -> None:
    """Refuse keyword arguments that ``env_id``'s constructor does not take, listing those it
    does (read from its signature); an env that takes ``**kwargs`` is left to check its own.
    A rendering keyword (``render_mode``) is refused too: training draws nothing."""
    import gymnasium

    # Lazy: importing morl.envs registers its envs, and the study's validation imports this
    # module without them.
    from morl.envs.adapters import env_kwarg_names

    for key in env_kwargs:
        problem = rendering_kwarg_problem(key)
        if problem is not None:
            raise ValueError(f"{where} {key}={env_kwargs[key]!r}: {problem}")
    try:
        allowed = env_kwarg_names(env_id)
    except gymnasium.error.Error:
        return  # an unknown id: make_env reports it
    if allowed is None:
        return
    for key in env_kwargs:
        if key not in allowed:
            raise ValueError(
                f"{where} {key}={env_kwargs[key]!r}: {env_id} takes no keyword argument "
                f"{key!r}{suggest(key, allowed)} (allowed: {allowed_list(allowed)})"
            )
