"""OneHotObservation: a grid env's whole-number cell as a one-hot vector (make_env's
``one_hot_observation``)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from morl.envs.adapters import EnvCreationError, env_kwarg_names, make_env
from morl.envs.wrappers import ONE_HOT_CELL_LIMIT, OneHotObservation

pytest.importorskip("mo_gymnasium")

DST = "deep-sea-treasure-v0"


def test_each_deep_sea_treasure_cell_is_its_own_one_hot_vector_and_steps_are_unchanged():
    plain = make_env(DST)
    one_hot = make_env(DST, one_hot_observation=True)
    # The Box is 0..11 in both coordinates: 12 x 12 cells, row-major.
    assert one_hot.observation_space.shape == (144,)
    rng = np.random.default_rng(0)
    seen = set()
    for episode in range(20):
        cell, _ = plain.reset(seed=episode)
        vector, _ = one_hot.reset(seed=episode)
        done = False
        while True:
            assert vector.dtype == np.float32 and one_hot.observation_space.contains(vector)
            assert vector.sum() == 1.0
            assert int(np.argmax(vector)) == int(cell[0]) * 12 + int(cell[1])
            seen.add(int(np.argmax(vector)))
            if done:
                break
            action = int(rng.integers(4))
            cell, reward, terminated, truncated, _ = plain.step(action)
            vector, one_hot_reward, *_ = one_hot.step(action)
            assert np.array_equal(reward, one_hot_reward)
            done = terminated or truncated
    assert len(seen) > 10  # the episodes visit many cells, each with its own index


def test_the_option_is_a_known_env_keyword_and_off_changes_nothing():
    assert "one_hot_observation" in env_kwarg_names(DST)
    assert make_env(DST, one_hot_observation=False).observation_space.shape == (2,)


def test_one_hot_observation_refuses_what_is_not_a_grid_with_a_one_line_error():
    with pytest.raises(EnvCreationError, match="CartPole-v1.*finite whole-number bounds"):
        make_env("CartPole-v1", one_hot_observation=True)
    with pytest.raises(EnvCreationError, match="1-D Box observation space of grid cells"):
        make_env("FrozenLake-v1", one_hot_observation=True)
    with pytest.raises(ValueError, match=r"one_hot_observation='yes'.*allowed: true or false"):
        make_env(DST, one_hot_observation="yes")
    large = gym.make("CartPole-v1")
    large.observation_space = gym.spaces.Box(0, 1000, (2,), np.int64)
    with pytest.raises(ValueError, match=rf"1002001 cells.*at most {ONE_HOT_CELL_LIMIT}"):
        OneHotObservation(large)


def test_an_observation_off_the_grid_is_refused_not_mapped_to_a_wrong_cell():
    wrapper = OneHotObservation(gym.make(DST))
    for bad in ([0.5, 1.0], [12.0, 0.0], [-1.0, 3.0], [1.0, 2.0, 3.0]):
        with pytest.raises(ValueError, match="is not a cell of the grid"):
            wrapper.observation(np.array(bad))
