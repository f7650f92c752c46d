"""ScalarizedReward: a vector-reward env made usable by single-objective libraries."""

from __future__ import annotations

import re
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from morl import scalarizers
from morl.envs.wrappers import ScalarizedReward

OBJECTIVES = ("landing", "leg_first", "shaping", "fuel")
# check_env warns for every wrapped env that it differs from env.unwrapped; that says nothing
# about the env, so exactly that one message is allowed and every other warning is an error.
WRAPPED_ENV_NOTICE = r".*The environment .* is different from the unwrapped version"


class VectorRewardWalk(gym.Env):
    """A 1-D walk whose reward vector is (reached goal, steps, -|action|, position); MO conventions."""

    metadata = {"render_modes": []}

    def __init__(self, reward_buffer_reused: bool = True):
        self.observation_space = gym.spaces.Box(-10.0, 10.0, shape=(1,), dtype=np.float32)
        self.action_space = gym.spaces.Discrete(3)
        self.reward_space = gym.spaces.Box(-10.0, 10.0, shape=(4,), dtype=np.float32)
        self.reward_dim = 4
        self.objectives = OBJECTIVES
        self._reward = np.zeros(4, dtype=np.float32)  # reused like a preallocated fast path
        self._reward_buffer_reused = reward_buffer_reused
        self._position = 0.0
        self._steps = 0

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self._position = float(self.np_random.integers(-3, 4))
        self._steps = 0
        return np.array([self._position], dtype=np.float32), {}

    def step(self, action):
        move = int(action) - 1
        self._position = float(np.clip(self._position + move, -9, 9))
        self._steps += 1
        goal = self._position >= 5
        reward = self._reward if self._reward_buffer_reused else np.zeros(4, np.float32)
        reward[:] = (float(goal), 1.0, -abs(move), self._position / 9)
        observation = np.array([self._position], dtype=np.float32)
        return observation, reward, goal, self._steps >= 20, {"position": self._position}


ENV_ID = "morl-test/VectorRewardWalk-v0"
if ENV_ID not in gym.registry:
    # The passive checker expects scalar rewards; a vector-reward env is checked once wrapped.
    gym.register(ENV_ID, entry_point=VectorRewardWalk, disable_env_checker=True)


def _check_without_warnings(env: gym.Env) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.filterwarnings("ignore", message=WRAPPED_ENV_NOTICE)
        check_env(env)


def test_wrapped_env_passes_the_env_checker_with_no_warning():
    env = ScalarizedReward(gym.make(ENV_ID), "thesis")
    _check_without_warnings(env)
    # check_env re-makes the env from its spec; the wrapper is part of that spec, by config.
    remade = env.spec.make()
    assert isinstance(remade, ScalarizedReward) and remade.scalarizer == env.scalarizer


def test_the_allowed_notice_is_the_only_thing_filtered():
    # Without the filter check_env does warn (and only with that notice): the filter is narrow.
    env = ScalarizedReward(gym.make(ENV_ID), "gymnasium")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env)
    messages = [str(w.message) for w in caught]
    assert messages and all(re.search(WRAPPED_ENV_NOTICE, m) for m in messages)


def test_reward_is_the_utility_and_info_keeps_the_vector():
    thesis = scalarizers.get("thesis")
    env = ScalarizedReward(gym.make(ENV_ID), thesis)
    env.reset(seed=3)
    vectors = []
    for action in [2, 2, 0, 2, 1]:
        _, reward, _, _, info = env.step(action)
        vector = info["vector_reward"]
        assert type(reward) is float
        assert vector.dtype == np.float32 and vector.shape == (4,)
        assert reward == pytest.approx(float(vector.astype(np.float64) @ thesis.weights))
        vectors.append(vector)
    # The env reuses its reward buffer; info holds copies, not views of it.
    assert len({tuple(v) for v in vectors}) > 1
    assert info["position"] == env.unwrapped._position


def test_chebyshev_utility_per_step():
    chebyshev = scalarizers.get("chebyshev", weights=[1, 1, 1, 1], reference=[1, 1, 0, 1])
    env = ScalarizedReward(gym.make(ENV_ID), chebyshev.to_config())
    env.reset(seed=0)
    _, reward, _, _, info = env.step(0)
    assert reward == pytest.approx(float(chebyshev.utility(info["vector_reward"])))


def test_bad_scalarizers_are_refused():
    with pytest.raises(ValueError, match="no utility"):
        ScalarizedReward(gym.make(ENV_ID), "lexicographic:[0,1,2,3]")
    with pytest.raises(ValueError, match="takes 3 objectives.*the env has 4"):
        ScalarizedReward(gym.make(ENV_ID), "linear:[1,1,1]")
    with pytest.raises(ValueError, match="names and their order must match"):
        ScalarizedReward(
            gym.make(ENV_ID),
            scalarizers.get("linear", weights=[1, 1, 1, 1], objectives=["a", "b", "c", "d"]),
        )
    with pytest.raises(scalarizers.UnknownScalarizerError, match="did you mean 'thesis'"):
        ScalarizedReward(gym.make(ENV_ID), "theses")


def test_the_morl_lander_passes_the_env_checker_once_scalarized():
    env = ScalarizedReward(gym.make("morl/MOLunarLander-v0", disable_env_checker=True), "gymnasium")
    _check_without_warnings(env)
    env.reset(seed=0)
    _, reward, _, _, info = env.step(0)
    assert reward == pytest.approx(float(info["vector_reward"] @ np.array([1.0, 0.0, 1.0, 1.0])))
