"""gymnasium.make_vec on the lander ids: a vector env with rewards of shape (n, 4)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import morl.envs  # noqa: F401  (registers the ids)
from morl.envs import CONTINUOUS_ID, DISCRETE_ID, OBJECTIVES, VectorRewardSyncVectorEnv

NUM_ENVS = 3
# Short enough that some episodes end by the time limit and others by a crash.
MAX_STEPS = 110


def _single_envs(env_id: str, seed: int) -> list[gym.Env]:
    envs = [gym.make(env_id, max_episode_steps=MAX_STEPS) for _ in range(NUM_ENVS)]
    for index, env in enumerate(envs):
        env.reset(seed=seed + index)  # make_vec's reset(seed=s) seeds env i with s + i
    return envs


@pytest.mark.parametrize("env_id", [DISCRETE_ID, CONTINUOUS_ID])
def test_make_vec_matches_single_envs_with_next_step_autoreset(env_id):
    vector = gym.make_vec(env_id, num_envs=NUM_ENVS, max_episode_steps=MAX_STEPS)
    assert isinstance(vector, VectorRewardSyncVectorEnv)
    assert vector.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP  # Gymnasium's default
    assert vector.reward_dim == 4 and vector.objectives == OBJECTIVES
    singles = _single_envs(env_id, seed=10)
    vector.reset(seed=10)
    vector.action_space.seed(0)
    resetting = [False] * NUM_ENVS
    ends = {"terminated": 0, "truncated": 0}
    for _ in range(400):
        actions = vector.action_space.sample()
        observations, rewards, terminated, truncated, _ = vector.step(actions)
        assert rewards.shape == (NUM_ENVS, 4) and rewards.dtype == np.float32
        for index, env in enumerate(singles):
            if resetting[index]:  # the step after an episode's end is the reset
                observation, _ = env.reset()
                reward, done, cut = np.zeros(4, np.float32), False, False
            else:
                observation, reward, done, cut, _ = env.step(actions[index])
            assert observations[index].tobytes() == observation.tobytes()
            assert rewards[index].tobytes() == reward.tobytes()
            assert (terminated[index], truncated[index]) == (done, cut)
            resetting[index] = done or cut
            ends["terminated"] += done
            ends["truncated"] += cut
    assert ends["terminated"] and ends["truncated"]
    vector.close()


def test_make_vec_same_step_autoreset_matches_single_envs():
    vector = gym.make_vec(
        DISCRETE_ID, num_envs=NUM_ENVS, max_episode_steps=MAX_STEPS, autoreset_mode="SameStep"
    )
    assert vector.metadata["autoreset_mode"] is AutoresetMode.SAME_STEP
    singles = _single_envs(DISCRETE_ID, seed=20)
    vector.reset(seed=20)
    rng = np.random.default_rng(1)
    finals = 0
    for _ in range(150):
        actions = rng.integers(4, size=NUM_ENVS)
        observations, rewards, terminated, truncated, info = vector.step(actions)
        for index, env in enumerate(singles):
            observation, reward, done, cut, _ = env.step(int(actions[index]))
            assert rewards[index].tobytes() == reward.tobytes()
            if done or cut:
                assert info["_final_obs"][index]
                assert info["final_obs"][index].tobytes() == observation.tobytes()
                observation, _ = env.reset()
                finals += 1
            assert observations[index].tobytes() == observation.tobytes()
    assert finals > 0


def test_make_vec_passes_env_options_on():
    vector = gym.make_vec(CONTINUOUS_ID, num_envs=2, enable_wind=True, gravity=-3.0)
    for env in vector.envs:
        lander = env.unwrapped
        assert lander.continuous and lander.enable_wind and lander.gravity == -3.0
    assert vector.envs[0].spec.max_episode_steps == 1000
