"""Returns and advantages of an on-policy rollout: GAE(lambda) and bootstrapped n-step returns.

A rollout is ``T`` steps of ``n`` envs: arrays shaped ``[T, n]`` (scalar rewards) or
``[T, n, d]`` (one value per objective). Each step ``t`` carries the value of its own state,
``values[t]``, and the value of the state it led to, ``next_values[t]``. Where an episode ended
at ``t``, ``next_values[t]`` is the value of the true last observation, so that:

- ``terminated[t]``: the episode really ended; nothing is bootstrapped after ``t``;
- ``truncated[t]`` (a time limit, not a terminal state): the return bootstraps from
  ``next_values[t]`` and the recursion still stops there, since ``t + 1`` belongs to the next
  episode;
- the rollout's last step bootstraps from ``next_values[T - 1]``.

With this convention one-step TD (``n = 1``, or ``lam = 0``), n-step returns, and the full
(Monte-Carlo) return (``n = None``, or ``lam = 1``) are the same computation with another
horizon.
"""

from __future__ import annotations

import numpy as np


def _as_flags(flags: np.ndarray, like: np.ndarray) -> np.ndarray:
    # [T, n] flags broadcast over the objective axis of [T, n, d] values.
    flags = np.asarray(flags, dtype=bool)
    return flags.reshape(flags.shape + (1,) * (like.ndim - flags.ndim))


def gae(
    rewards: np.ndarray,
    values: np.ndarray,
    next_values: np.ndarray,
    terminated: np.ndarray,
    truncated: np.ndarray,
    gamma: float,
    lam: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Generalised advantage estimates (Schulman et al., 2016) and the critic's targets.

    Returns ``(advantages, returns)``, each shaped like ``rewards``, with
    ``returns = advantages + values``. ``lam = 0`` gives the one-step TD error; ``lam = 1``
    gives the return to the episode's end (or the rollout's, bootstrapped there) minus V(s).
    """
    rewards = np.asarray(rewards, dtype=np.float64)
    values = np.asarray(values, dtype=np.float64)
    next_values = np.asarray(next_values, dtype=np.float64)
    alive = ~_as_flags(terminated, rewards)
    ended = _as_flags(np.asarray(terminated) | np.asarray(truncated), rewards)
    deltas = rewards + gamma * alive * next_values - values
    advantages = np.zeros_like(rewards)
    running = np.zeros_like(rewards[0])
    for t in range(rewards.shape[0] - 1, -1, -1):
        # At an episode's end the next step's advantage belongs to another episode.
        running = deltas[t] + gamma * lam * np.where(ended[t], 0.0, running)
        advantages[t] = running
    return advantages, advantages + values


def n_step_returns(
    rewards: np.ndarray,
    next_values: np.ndarray,
    terminated: np.ndarray,
    truncated: np.ndarray,
    gamma: float,
    n: int | None,
) -> np.ndarray:
    """The n-step bootstrapped return of every step; ``n = None`` is the full return.

    For step ``t`` the horizon is ``m = min(n, steps to the episode's end, steps to the
    rollout's end)``, and the return is ``sum_{k < m} gamma^k r[t+k] + gamma^m V``, where the
    bootstrap ``V = next_values[t+m-1]`` is dropped when the episode terminated at ``t+m-1``.
    """
    if n is not None and n < 1:
        raise ValueError(f"n={n}: the horizon of an n-step return must be >= 1 (or None)")
    rewards = np.asarray(rewards, dtype=np.float64)
    next_values = np.asarray(next_values, dtype=np.float64)
    terminated = _as_flags(terminated, rewards)
    ended = terminated | _as_flags(truncated, rewards)
    steps = rewards.shape[0]
    horizon = steps if n is None else int(n)
    returns = np.zeros_like(rewards)
    for t in range(steps):
        total = np.zeros_like(rewards[0])
        discount = np.ones_like(rewards[0])
        open_ = np.ones_like(rewards[0], dtype=bool)  # the episode of step t goes on
        bootstrap = np.zeros_like(rewards[0])
        for k in range(min(horizon, steps - t)):
            i = t + k
            total += np.where(open_, discount * rewards[i], 0.0)
            discount = np.where(open_, discount * gamma, discount)
            last = open_ & (ended[i] | (k == horizon - 1) | (i == steps - 1))
            bootstrap = np.where(last & ~terminated[i], next_values[i], bootstrap)
            open_ &= ~last
        returns[t] = total + discount * bootstrap
    return returns
