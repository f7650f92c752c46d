"""ActionRepeat: each action held for several steps of the env, the reward summed over them."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from morl.envs.adapters import make_env
from morl.envs.wrappers import ActionRepeat

LANDER = "morl/MOLunarLander-v0"


def _decisions(seed: int, count: int) -> list[int]:
    return [int(a) for a in np.random.default_rng(seed).integers(0, 4, size=count)]


@pytest.mark.parametrize("repeat", [2, 3, 4])
def test_each_action_is_held_and_the_rewards_and_scores_are_the_sums_of_its_steps(repeat):
    held = make_env(LANDER, action_repeat=repeat)
    plain = make_env(LANDER)
    held_obs, _ = held.reset(seed=11)
    plain_obs, _ = plain.reset(seed=11)
    np.testing.assert_array_equal(held_obs, plain_obs)
    for decision, action in enumerate(_decisions(3, 400)):
        obs, reward, terminated, truncated, info = held.step(action)
        expected = np.zeros(4, dtype=np.float64)
        score, steps, ended = 0.0, 0, False
        while steps < repeat and not ended:
            plain_obs, plain_reward, plain_terminated, plain_truncated, plain_info = plain.step(
                action
            )
            expected += plain_reward
            score += plain_info["gymnasium_reward"]
            steps += 1
            ended = plain_terminated or plain_truncated
        assert info["repeated_steps"] == steps, decision
        assert reward.dtype == np.float32 and reward.shape == (4,)
        np.testing.assert_allclose(reward, expected, rtol=1e-6, atol=1e-5)
        assert info["gymnasium_reward"] == pytest.approx(score)
        np.testing.assert_array_equal(obs, plain_obs)
        assert (terminated, truncated) == (plain_terminated, plain_truncated)
        if terminated or truncated:
            break
    assert terminated or truncated, "the episode should end within 400 decisions"


def test_the_repeat_stops_at_the_end_of_an_episode_and_the_time_limit_counts_env_steps():
    env = make_env(LANDER, action_repeat=4, max_episode_steps=10)
    env.reset(seed=0)
    taken = []
    for _ in range(5):
        _, _, terminated, truncated, info = env.step(0)
        taken.append(info["repeated_steps"])
        if terminated or truncated:
            break
    # 10 steps of the env: 4 + 4 + 2, the last decision cut by the time limit.
    assert taken == [4, 4, 2] and truncated and not terminated

    crashing = make_env(LANDER, action_repeat=4)
    crashing.reset(seed=0)
    steps = 0
    while True:
        _, reward, terminated, truncated, info = crashing.step(0)
        steps += info["repeated_steps"]
        if terminated or truncated:
            break
    falling = make_env(LANDER)
    falling.reset(seed=0)
    fall_steps = 0
    while True:
        _, fall_reward, terminated, truncated, _ = falling.step(0)
        fall_steps += 1
        if terminated or truncated:
            break
    # The free fall ends on the same step of the env, mid-repeat or not.
    assert steps == fall_steps and terminated
    assert reward[0] == fall_reward[0] == -100.0


def test_a_scalar_reward_is_summed_too():
    env = make_env("CartPole-v1", action_repeat=3)
    env.reset(seed=0)
    _, reward, terminated, _, info = env.step(1)
    assert not terminated and info["repeated_steps"] == 3
    assert reward.shape == (1,) and reward[0] == 3.0  # CartPole pays 1 a step
    wrapped = ActionRepeat(gym.make("CartPole-v1"), 2)
    wrapped.reset(seed=0)
    scalar = wrapped.step(0)[1]
    assert isinstance(scalar, float) and scalar == 2.0


@pytest.mark.parametrize("repeat", [0, -1, 2.5, True, "4"])
def test_a_repeat_that_is_not_a_positive_integer_is_refused(repeat):
    with pytest.raises(ValueError, match=r"action_repeat=.* must be an integer >= 1"):
        make_env(LANDER, action_repeat=repeat)


def test_a_repeat_of_one_is_the_env_itself():
    env = make_env(LANDER, action_repeat=1)
    assert not any(isinstance(layer, ActionRepeat) for layer in _layers(env))
    assert any(
        isinstance(layer, ActionRepeat) for layer in _layers(make_env(LANDER, action_repeat=2))
    )


def _layers(env: gym.Env) -> list[gym.Env]:
    layers = [env]
    while isinstance(layers[-1], gym.Wrapper):
        layers.append(layers[-1].env)
    return layers


class _ScoredSometimes(gym.Env):
    """A 1-D env whose info carries a "gymnasium_reward" only on the steps in ``scored``."""

    observation_space = gym.spaces.Box(-1.0, 1.0, (1,), dtype=np.float32)
    action_space = gym.spaces.Discrete(2)
    metadata = {"render_fps": 50}

    def __init__(self, scored: set[int]) -> None:
        self.scored, self.t = scored, 0

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.t = 0
        return np.zeros(1, dtype=np.float32), {}

    def step(self, action):
        self.t += 1
        info = {"gymnasium_reward": 2.0} if self.t in self.scored else {}
        return np.zeros(1, dtype=np.float32), 1.0, False, False, info


@pytest.mark.parametrize("scored", [{1}, {2, 3}, {1, 2, 3}])
def test_a_score_is_summed_only_where_every_held_step_reports_one(scored):
    env = ActionRepeat(_ScoredSometimes(scored), 3)
    env.reset(seed=0)
    _, reward, _, _, info = env.step(0)
    assert reward == 3.0
    if scored == {1, 2, 3}:
        assert info["gymnasium_reward"] == 6.0
    else:
        assert "gymnasium_reward" not in info


def test_a_numpy_integer_repeat_is_taken_and_videos_play_at_decisions_a_second():
    env = make_env(LANDER, action_repeat=np.int64(4))
    assert env.metadata["render_fps"] == 50 / 4
    assert make_env(LANDER).metadata["render_fps"] == 50
