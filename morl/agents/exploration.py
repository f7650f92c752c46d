"""Exploration noise for deterministic policies: Gaussian, or an Ornstein-Uhlenbeck process.

Both draw from the learner's own numpy generator (so a seeded run is reproducible) and keep one
state row per env; the Ornstein-Uhlenbeck state of an env restarts at 0 when its episode ends.
"""

from __future__ import annotations

from typing import Any

import numpy as np


class GaussianNoise:
    """Independent N(0, std^2) noise on every action dimension, at every step."""

    def __init__(self, std: float, num_envs: int, action_dim: int) -> None:
        if not (np.isfinite(std) and std >= 0):
            raise ValueError(f"noise std must be a finite number >= 0, got {std}")
        self.std = float(std)
        self.shape = (int(num_envs), int(action_dim))

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """Noise [n, action_dim] for ``n`` observations."""
        return self.std * rng.standard_normal((n, self.shape[1]))

    def reset(self, ended: np.ndarray) -> None:
        """Gaussian noise has no state to reset."""

    def state_dict(self) -> dict[str, Any]:
        """Nothing to save."""
        return {}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Nothing to restore."""


class OrnsteinUhlenbeckNoise:
    """x <- x + theta * (0 - x) * dt + sigma * sqrt(dt) * N(0, 1), one process per env.

    Temporally correlated noise, as Lillicrap et al. (2016) used (theta 0.15, sigma 0.2).
    """

    def __init__(
        self, sigma: float, theta: float, dt: float, num_envs: int, action_dim: int
    ) -> None:
        if not (np.isfinite(sigma) and sigma >= 0):
            raise ValueError(f"noise sigma must be a finite number >= 0, got {sigma}")
        self.sigma, self.theta, self.dt = float(sigma), float(theta), float(dt)
        self.state = np.zeros((int(num_envs), int(action_dim)))

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """Advance every env's process one step and return the states [num_envs, action_dim]."""
        if n != self.state.shape[0]:
            raise ValueError(
                f"Ornstein-Uhlenbeck noise has one process per env ({self.state.shape[0]}), "
                f"but {n} observations came"
            )
        shock = rng.standard_normal(self.state.shape)
        self.state += -self.theta * self.state * self.dt + self.sigma * np.sqrt(self.dt) * shock
        return self.state.copy()

    def reset(self, ended: np.ndarray) -> None:
        """Restart the processes of the envs whose episode ended."""
        self.state[np.asarray(ended, dtype=bool)] = 0.0

    def state_dict(self) -> dict[str, Any]:
        """The processes' current values."""
        return {"state": self.state.copy()}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore ``state_dict``'s output."""
        self.state[...] = state["state"]


def make_noise(config: Any, num_envs: int, action_dim: int) -> Any:
    """The exploration noise ``config`` (a ``DDPGConfig``) names."""
    if config.exploration == "ornstein_uhlenbeck":
        return OrnsteinUhlenbeckNoise(
            config.exploration_noise, config.ou_theta, config.ou_dt, num_envs, action_dim
        )
    return GaussianNoise(config.exploration_noise, num_envs, action_dim)
