"""200k uniformly random steps per action mode stay finite and inside the declared spaces."""

from __future__ import annotations

import numpy as np
import pytest

from morl.envs import MOLunarLander

STEPS = 200_000
MAX_EPISODE_STEPS = 1000


@pytest.mark.slow
@pytest.mark.parametrize("continuous", [False, True])
def test_random_steps_stay_inside_the_spaces(continuous):
    env = MOLunarLander(continuous=continuous)
    rng = np.random.default_rng(12345)
    if continuous:
        actions = rng.uniform(-1.0, 1.0, size=(STEPS, 2)).astype(np.float32)
    else:
        actions = rng.integers(0, 4, size=STEPS).tolist()
    observations = np.empty((STEPS, 8), dtype=np.float32)
    rewards = np.empty((STEPS, 4), dtype=np.float32)
    env.reset(seed=0)
    episodes, length = 1, 0
    for index in range(STEPS):
        observation, reward, terminated, _, _ = env.step(actions[index])
        observations[index] = observation
        rewards[index] = reward
        length += 1
        if terminated or length == MAX_EPISODE_STEPS:
            env.reset()
            episodes, length = episodes + 1, 0
    assert episodes > 100  # the run covers many episodes, resets included
    assert np.isfinite(observations).all() and np.isfinite(rewards).all()
    obs_space, reward_space = env.observation_space, env.reward_space
    outside_obs = ~((observations >= obs_space.low) & (observations <= obs_space.high)).all(axis=1)
    outside_reward = ~((rewards >= reward_space.low) & (rewards <= reward_space.high)).all(axis=1)
    assert not outside_obs.any(), observations[outside_obs][:5]
    assert not outside_reward.any(), rewards[outside_reward][:5]
    # Every objective is exercised: crashes, leg contacts, shaping and fuel all occur.
    assert (rewards[:, 0] == -100).any()
    assert (rewards[:, 1] != 0).any()
    assert (rewards[:, 3] < 0).any()
