"""Gymnasium wrappers: a vector-reward env made into one any single-objective library can use
(``ScalarizedReward``), each action held for several steps (``ActionRepeat``), binned
observations (``DiscretisedObservation``), grid cells as one-hot vectors (``OneHotObservation``)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np

from morl.scalarizers import Scalarizer, from_config

__all__ = ["ActionRepeat", "OneHotObservation", "ScalarizedReward"]


def _env_attr(env: gym.Env, name: str) -> Any:
    try:
        return env.get_wrapper_attr(name)
    except AttributeError:
        return None


class ScalarizedReward(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Replace the vector reward ``r[d]`` of ``env`` by the scalar ``u(r)`` of ``scalarizer``.

    ``step`` returns ``float(scalarizer.utility(r))`` as the reward and puts a copy of ``r`` into
    ``info["vector_reward"]``. With a linear scalarizer, ``u(r) = r @ w``, so returns are the
    scalarized vector returns; a nonlinear utility (Chebyshev) is applied per step.

    Args:
        env: an env whose ``step`` returns a reward vector of shape ``(d,)``; where it has
            ``reward_space``/``reward_dim`` and ``objectives`` (MO-Gymnasium's conventions), they
            are checked against the scalarizer.
        scalarizer: a ``Scalarizer`` with a utility, a config ``{"name", "params"}`` or a spec
            string such as ``"thesis"`` or ``"linear:[1,0,1,1]"``.

    Raises:
        ValueError: the scalarizer has no utility (lexicographic orderings only rank actions), or
            its objectives do not match the env's.

    Example:
        >>> env = ScalarizedReward(gymnasium.make("morl/MOLunarLander-v0"), "gymnasium")
    """

    def __init__(self, env: gym.Env, scalarizer: Scalarizer | Mapping[str, Any] | str) -> None:
        resolved = from_config(scalarizer)
        # The config, not the object, is recorded: the env's spec stays JSON-able and re-makeable.
        gym.utils.RecordConstructorArgs.__init__(self, scalarizer=resolved.to_config())
        gym.Wrapper.__init__(self, env)
        if not resolved.has_utility:
            raise ValueError(
                f"scalarizer={resolved.name!r} ranks actions but has no utility, so it cannot "
                "make a scalar reward; allowed: scalarizers with a utility (linear, gymnasium, "
                "thesis, chebyshev, ...); use a lexicographic one through an agent's vector mode"
            )
        reward_space = _env_attr(env, "reward_space")
        reward_dim = _env_attr(env, "reward_dim")
        if reward_dim is None and reward_space is not None and len(reward_space.shape) == 1:
            reward_dim = reward_space.shape[0]
        if reward_dim is not None:
            resolved.check_compatible(int(reward_dim), _env_attr(env, "objectives"))
        self.scalarizer = resolved

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        """Step ``env``; the reward is ``u(r)`` and ``info["vector_reward"]`` holds ``r``."""
        observation, reward, terminated, truncated, info = self.env.step(action)
        vector = np.array(reward, copy=True)  # the env may reuse its reward buffer
        if vector.shape != (self.scalarizer.num_objectives,):
            raise ValueError(
                f"the env returned a reward of shape {vector.shape}; scalarizer "
                f"{self.scalarizer.name!r} expects ({self.scalarizer.num_objectives},)"
            )
        info["vector_reward"] = vector
        return observation, float(self.scalarizer.utility(vector)), terminated, truncated, info


class ActionRepeat(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Hold each action for ``repeat`` steps of ``env``; the reward is their sum.

    An agent then decides ``repeat`` times less often, and each decision moves the env by
    ``repeat`` steps: at the lander's 50 steps a second one action changes little, so its
    Q-values differ little between actions beside their noise, and a rule that compares them
    (a lexicographic slack) is left to that noise; holding an action widens the differences.
    The repeat stops early where an episode ends (terminated or truncated), so a time limit
    inside this wrapper still counts the env's own steps. ``info`` is the last step's, with
    ``info["gymnasium_reward"]`` (the lander's scalar Gymnasium reward) summed where every held
    step gives it and ``info["repeated_steps"]`` the steps taken. A discount then applies per
    decision, not per step of ``env``, and so do episode lengths and step counts; the
    ``render_fps`` of ``metadata`` is divided by ``repeat`` (one frame per decision).

    Args:
        env: any gymnasium env; its reward may be a float or a vector.
        repeat: steps of ``env`` per action, an integer >= 1 (1 changes nothing).

    Raises:
        ValueError: ``repeat`` is not an integer >= 1.
    """

    def __init__(self, env: gym.Env, repeat: int) -> None:
        self.check_repeat(repeat)
        gym.utils.RecordConstructorArgs.__init__(self, repeat=int(repeat))
        gym.Wrapper.__init__(self, env)
        self.repeat = int(repeat)
        # One rendered frame per decision: a video of this env plays at decisions a second.
        fps = env.metadata.get("render_fps")
        if fps:
            self.metadata = {**env.metadata, "render_fps": fps / self.repeat}

    @staticmethod
    def check_repeat(repeat: Any) -> None:
        """Raise ValueError unless ``repeat`` is an integer >= 1."""
        if isinstance(repeat, bool) or not isinstance(repeat, (int, np.integer)) or repeat < 1:
            raise ValueError(
                f"action_repeat={repeat!r} is invalid; it must be an integer >= 1 (1 holds "
                "each action for one step, as without the option)"
            )

    def step(self, action: Any) -> tuple[Any, Any, bool, bool, dict[str, Any]]:
        """Step ``env`` with ``action`` up to ``repeat`` times; return the summed reward."""
        observation, reward, terminated, truncated, info = self.env.step(action)
        total = np.array(reward, dtype=np.float64)  # a copy: the env may reuse its buffer
        score = info.get("gymnasium_reward")
        taken = 1
        while taken < self.repeat and not (terminated or truncated):
            observation, reward, terminated, truncated, info = self.env.step(action)
            total += reward
            step_score = info.get("gymnasium_reward")
            # A sum only where every held step reports one; else none at all.
            score = None if score is None or step_score is None else score + step_score
            taken += 1
        if score is None:
            info.pop("gymnasium_reward", None)
        else:
            info["gymnasium_reward"] = score
        info["repeated_steps"] = taken
        summed = total.astype(np.asarray(reward).dtype) if total.ndim else float(total)
        return observation, summed, terminated, truncated, info


class DiscretisedObservation(gym.ObservationWrapper, gym.utils.RecordConstructorArgs):
    """Observations binned onto an integer grid: ``round((obs - low) * scale)`` per component,
    with ``low`` the observation space's lower bound.

    The course report's MountainCar-v0 state: position and velocity shifted by their lower
    bounds and scaled by (10, 50), so a tabular-sized grid of 19 x 8 cells (positions 0..18,
    velocities 0..7). The observation stays a float32 vector (of whole numbers), so that any
    agent of this library takes it.
    """

    def __init__(self, env: gym.Env, scale: tuple[float, ...]) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, scale=tuple(scale))
        gym.ObservationWrapper.__init__(self, env)
        space = env.observation_space
        if not isinstance(space, gym.spaces.Box) or len(space.shape) != 1:
            raise TypeError(
                f"DiscretisedObservation needs a 1-D Box observation space, got {space}"
            )
        self.scale = np.asarray(scale, dtype=np.float64)
        if self.scale.shape != space.shape or not np.all(self.scale > 0):
            raise ValueError(
                f"scale must give a positive factor per observation component "
                f"({space.shape[0]}), got {tuple(scale)}"
            )
        if not np.all(np.isfinite(space.low)) or not np.all(np.isfinite(space.high)):
            raise ValueError("DiscretisedObservation needs finite observation bounds")
        self.low = space.low.astype(np.float64)
        high = np.round((space.high - self.low) * self.scale)
        self.observation_space = gym.spaces.Box(
            np.zeros_like(high, dtype=np.float32), high.astype(np.float32), dtype=np.float32
        )

    def observation(self, observation: np.ndarray) -> np.ndarray:
        """The observation's grid cell."""
        cells = np.round((np.asarray(observation, dtype=np.float64) - self.low) * self.scale)
        return cells.astype(np.float32)


# Cells a one-hot observation may have: a network's first layer holds this many rows per unit.
ONE_HOT_CELL_LIMIT = 100_000


class OneHotObservation(gym.ObservationWrapper, gym.utils.RecordConstructorArgs):
    """A grid env's cell as a one-hot vector: the observation ``(i, j, ...)`` of whole numbers in
    ``[low, high]`` becomes a float32 vector with a single 1 at the cell's flat index
    (row-major over the Box's bounds), of length ``prod(high - low + 1)``.

    A network's first layer is then a table of the cells, so values of neighbouring cells are
    learned apart rather than interpolated. On deep-sea-treasure that matters: under the weights
    (1, 0) the farthest treasure beats the next by 0.73 of a discounted value near 20, finer
    than a small network fitted to the raw coordinates separates (benchmarks/RESULTS.md,
    "A short run for the test suite").

    Args:
        env: an env with a 1-D Box observation space of finite, whole-number bounds.

    Raises:
        ValueError: the space is not such a Box or has more than ``ONE_HOT_CELL_LIMIT`` cells;
            at a step, an observation that is not a cell of that grid.
    """

    def __init__(self, env: gym.Env) -> None:
        gym.utils.RecordConstructorArgs.__init__(self)
        gym.ObservationWrapper.__init__(self, env)
        space = env.observation_space
        if not isinstance(space, gym.spaces.Box) or len(space.shape) != 1:
            raise ValueError(
                f"one_hot_observation needs a 1-D Box observation space of grid cells, got {space}"
            )
        low, high = space.low.astype(np.float64), space.high.astype(np.float64)
        if not (np.all(np.isfinite(low)) and np.all(np.isfinite(high))) or np.any(
            (low != np.round(low)) | (high != np.round(high))
        ):
            raise ValueError(
                f"one_hot_observation needs finite whole-number bounds, got low {space.low} "
                f"and high {space.high}"
            )
        self.low = low.astype(np.int64)
        self.shape = tuple(int(n) for n in (high - low + 1).astype(np.int64))
        cells = int(np.prod(self.shape, dtype=np.float64))
        if cells > ONE_HOT_CELL_LIMIT:
            raise ValueError(
                f"one_hot_observation would make {cells} cells from bounds {space.low} to "
                f"{space.high}; allowed: at most {ONE_HOT_CELL_LIMIT}"
            )
        self.observation_space = gym.spaces.Box(0.0, 1.0, (cells,), np.float32)

    def observation(self, observation: np.ndarray) -> np.ndarray:
        """The one-hot vector of the observation's cell."""
        values = np.asarray(observation, dtype=np.float64)
        cell = values - self.low if values.shape == self.low.shape else None
        if (
            cell is None
            or np.any(cell != np.round(cell))
            or np.any(cell < 0)
            or np.any(cell >= self.shape)
        ):
            raise ValueError(
                f"observation {observation!r} is not a cell of the grid from {tuple(self.low)} "
                f"of shape {self.shape}; one_hot_observation needs whole numbers within the "
                "observation space's bounds"
            )
        vector = np.zeros(self.observation_space.shape, dtype=np.float32)
        vector[np.ravel_multi_index(tuple(cell.astype(np.int64)), self.shape)] = 1.0
        return vector


MOUNTAINCAR_REPORT_SCALE = (10.0, 50.0)
MOUNTAINCAR_REPORT_STEPS = 500


def make_discretised_mountaincar(**kwargs: Any) -> gym.Env:
    """MountainCar-v0 as the course report ran it: observations discretised by (10, 50) and a
    500-step time limit (Gymnasium's is 200)."""
    env = gym.make("MountainCar-v0", max_episode_steps=MOUNTAINCAR_REPORT_STEPS, **kwargs)
    return DiscretisedObservation(env, MOUNTAINCAR_REPORT_SCALE)
