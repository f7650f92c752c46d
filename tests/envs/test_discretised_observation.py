"""The course report's MountainCar: observations on a (10, 50) grid, a 500-step limit."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import morl.envs  # noqa: F401  (registers the ids)
from morl.envs.wrappers import DiscretisedObservation


def test_mountaincar_cells_are_the_reports_and_episodes_last_500_steps():
    env = gym.make("morl/MountainCarDiscretised-v0")
    raw = gym.make("MountainCar-v0", max_episode_steps=500)
    obs, _ = env.reset(seed=3)
    raw_obs, _ = raw.reset(seed=3)
    low = raw.observation_space.low.astype(np.float64)
    steps = 0
    while True:
        # Position and velocity minus their lower bounds (-1.2, -0.07), times (10, 50).
        expected = np.round((raw_obs.astype(np.float64) - low) * [10.0, 50.0])
        assert obs.tolist() == expected.tolist()
        assert obs.dtype == np.float32 and env.observation_space.contains(obs)
        action = steps % 3
        obs, reward, terminated, truncated, _ = env.step(action)
        raw_obs, raw_reward, *_ = raw.step(action)
        assert reward == raw_reward
        steps += 1
        if terminated or truncated:
            break
    assert steps == 500 and truncated  # pushing back and forth this way never gets there
    assert env.observation_space.high.tolist() == [18.0, 7.0]


def test_discretisation_refuses_what_it_cannot_bin():
    with pytest.raises(ValueError, match="a positive factor per observation component"):
        DiscretisedObservation(gym.make("MountainCar-v0"), (10.0,))
    with pytest.raises(TypeError, match="1-D Box observation space"):
        DiscretisedObservation(gym.make("FrozenLake-v1"), (1.0,))
    with pytest.raises(ValueError, match="finite observation bounds"):
        DiscretisedObservation(gym.make("CartPole-v1"), (1.0, 1.0, 1.0, 1.0))
