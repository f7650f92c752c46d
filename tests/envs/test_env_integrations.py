"""The lander through Gymnasium's and MO-Gymnasium's machinery."""

from __future__ import annotations

import warnings

import gymnasium as gym
import mo_gymnasium as mo_gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from mo_gymnasium.wrappers import LinearReward, MORecordEpisodeStatistics
from mo_gymnasium.wrappers.vector import MOSyncVectorEnv

import morl.envs  # noqa: F401  (registers the ids)
from morl.envs import CONTINUOUS_ID, DISCRETE_ID

GYMNASIUM_WEIGHTS = np.array([1.0, 0.0, 1.0, 1.0], dtype=np.float32)


@pytest.mark.parametrize("env_id", [DISCRETE_ID, CONTINUOUS_ID])
def test_gymnasium_env_checker_passes(env_id):
    # Made through gymnasium.make so that the checker can also try the other render modes.
    env = gym.make(env_id, render_mode="rgb_array", disable_env_checker=True).unwrapped
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        # The checker expects a scalar reward; a vector reward is this env's purpose, as in
        # MO-Gymnasium, so that warning (and only that one) is silenced.
        warnings.filterwarnings(
            "ignore", message=r".*reward returned by `step\(\)` must be a float"
        )
        check_env(env, skip_render_check=False)


@pytest.mark.parametrize("env_id", [DISCRETE_ID, CONTINUOUS_ID])
def test_mo_gymnasium_make_and_episode_statistics(env_id):
    env = MORecordEpisodeStatistics(mo_gym.make(env_id), gamma=0.99)
    env.reset(seed=0)
    env.action_space.seed(0)
    total = np.zeros(4)
    while True:
        _, reward, terminated, truncated, info = env.step(env.action_space.sample())
        total += reward
        if terminated or truncated:
            break
    episode = info["episode"]
    assert np.asarray(episode["r"]).shape == (4,)
    np.testing.assert_allclose(episode["r"], total, rtol=1e-5, atol=1e-4)


def test_linear_reward_with_gymnasium_weights_matches_the_scalar_reward():
    env = LinearReward(mo_gym.make(DISCRETE_ID), weight=GYMNASIUM_WEIGHTS)
    env.reset(seed=1)
    rng = np.random.default_rng(1)
    for _ in range(300):
        _, reward, terminated, truncated, info = env.step(int(rng.integers(4)))
        assert np.ndim(reward) == 0
        np.testing.assert_allclose(reward, GYMNASIUM_WEIGHTS @ info["vector_reward"], rtol=1e-6)
        assert reward == pytest.approx(info["gymnasium_reward"], abs=1e-4)
        if terminated or truncated:
            env.reset()


def test_mo_sync_vector_env():
    envs = MOSyncVectorEnv([lambda: mo_gym.make(DISCRETE_ID) for _ in range(3)])
    observations, _ = envs.reset(seed=0)
    assert observations.shape == (3, 8)
    for _ in range(50):
        observations, rewards, terminated, truncated, _ = envs.step(envs.action_space.sample())
        assert rewards.shape == (3, 4)
        assert observations.shape == (3, 8)
    envs.close()


def test_gymnasium_make_applies_the_time_limit():
    env = gym.make(DISCRETE_ID, disable_env_checker=True)
    assert env.spec.max_episode_steps == 1000
    short = gym.make(DISCRETE_ID, disable_env_checker=True, max_episode_steps=20)
    short.reset(seed=0)
    for step in range(1, 21):
        _, _, terminated, truncated, _ = short.step(0)
        assert not terminated  # the lander falls for about 50 steps from its start
        assert truncated == (step == 20)
