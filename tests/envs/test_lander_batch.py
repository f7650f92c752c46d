"""The batched lander is the single lander, bit for bit, and refuses what it cannot step."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from morl.env_batch import EnvBatch
from morl.envs import CONTINUOUS_ID, DISCRETE_ID, InvalidActionError
from morl.envs.adapters import make_env
from morl.envs.lander_batch import BATCH_PAYS_FROM, LanderBatch


def _hover_controller(obs: np.ndarray, rng: np.random.Generator, continuous: bool) -> np.ndarray:
    """Actions that steer the landers towards the pad and down, with some random ones: enough
    landings, leg-first touches and crashes for every branch of the reward to occur."""
    x, y, vx, vy, angle, spin, right, left = obs[:, :8].T
    wanted_angle = np.clip(0.6 * x + 1.2 * vx, -0.4, 0.4)
    turn = 0.6 * (wanted_angle - angle) - 1.1 * spin
    lift = 0.5 * (0.5 * np.abs(x) - y) - 0.6 * vy
    grounded = (right > 0) | (left > 0)
    turn = np.where(grounded, 0.0, turn)
    lift = np.where(grounded, -0.5 * vy, lift)
    if continuous:
        actions = np.stack([lift * 20.0 - 1.0, -turn * 20.0], axis=1).clip(-1.0, 1.0)
        noise = rng.uniform(-1.0, 1.0, actions.shape)
        return np.where(rng.random((len(obs), 1)) < 0.2, noise, actions).astype(np.float32)
    actions = np.where(
        (lift > np.abs(turn)) & (lift > 0.05),
        2,
        np.where(turn < -0.05, 3, np.where(turn > 0.05, 1, 0)),
    )
    return np.where(rng.random(len(obs)) < 0.2, rng.integers(0, 4, len(obs)), actions)


SETTINGS = {
    "discrete": {},
    "discrete_wind": {"enable_wind": True, "wind_power": 20.0, "turbulence_power": 2.0},
    "continuous": {"continuous": True},
    "continuous_wind": {"continuous": True, "enable_wind": True},
    "mo_gymnasium_layout": {"reward_layout": "mo-gymnasium"},
    "rest_observed_terminal_kept": {"observe_rest": True, "terminal_shaping_and_fuel": True},
    "low_gravity": {"gravity": -7.0, "enable_wind": True},
}


def _env_id(kwargs: dict) -> str:
    return CONTINUOUS_ID if kwargs.get("continuous") else DISCRETE_ID


@pytest.mark.parametrize("kwargs", SETTINGS.values(), ids=SETTINGS)
def test_a_batch_steps_its_landers_as_the_single_lander_does(kwargs):
    count, steps = 12, 1500
    env_kwargs = {k: v for k, v in kwargs.items() if k != "continuous"}
    singles = [make_env(_env_id(kwargs), **env_kwargs) for _ in range(count)]
    batch = LanderBatch(count, **kwargs)
    seeds = [7 * i + 3 for i in range(count)]
    obs = batch.reset(seeds)
    assert np.array_equal(
        obs, [env.reset(seed=seed)[0] for env, seed in zip(singles, seeds, strict=True)]
    )
    rng = np.random.default_rng(0)
    landings = leg_first = crashes = 0
    for _ in range(steps):
        actions = _hover_controller(obs, rng, batch.continuous)
        obs, rewards, terminated, truncated = batch.step(actions)
        for i, env in enumerate(singles):
            action = actions[i] if batch.continuous else int(actions[i])
            single_obs, reward, single_terminated, single_truncated, info = env.step(action)
            # Bit for bit: the same float32 bytes, not merely close values.
            assert obs[i].tobytes() == single_obs.tobytes()
            assert rewards[i].tobytes() == reward.tobytes()
            assert batch.gymnasium_rewards[i] == info["gymnasium_reward"]
            assert (terminated[i], truncated[i]) == (single_terminated, single_truncated)
        landings += int((rewards[:, 0] == 100.0).sum())
        crashes += int((rewards[:, 0] == -100.0).sum())
        if batch.reward_dim == 4 and batch.objectives[1] == "leg_first":
            leg_first += int((rewards[:, 1] != 0.0).sum())
        ended = np.flatnonzero(terminated | truncated)
        if len(ended):
            obs[ended] = batch.reset_landers(ended)
            for i in ended:
                assert obs[i].tobytes() == singles[i].reset()[0].tobytes()
    # Every branch of the reward was taken: landings at rest, crashes, first touches.
    assert landings > 0 and crashes > 0
    if batch.objectives[1] == "leg_first":
        assert leg_first > 0


def test_a_batch_takes_over_envs_in_mid_episode_and_truncates_at_their_time_limit():
    count = 6
    envs = [make_env(DISCRETE_ID, max_episode_steps=60) for _ in range(count)]
    twins = [make_env(DISCRETE_ID, max_episode_steps=60) for _ in range(count)]
    for i, (env, twin) in enumerate(zip(envs, twins, strict=True)):
        env.reset(seed=i)
        twin.reset(seed=i)
    # Some steps one by one first: the batch must start from each lander's current state.
    for _ in range(25):
        for env, twin in zip(envs, twins, strict=True):
            env.step(0)
            twin.step(0)
    batch = LanderBatch.adopt(envs)
    assert batch is not None
    truncations = 0
    for _ in range(80):
        obs, rewards, terminated, truncated = batch.step(np.zeros(count, dtype=np.int64))
        for i, twin in enumerate(twins):
            twin_obs, twin_reward, twin_terminated, twin_truncated, _ = twin.step(0)
            assert obs[i].tobytes() == twin_obs.tobytes()
            assert rewards[i].tobytes() == twin_reward.tobytes()
            assert (terminated[i], truncated[i]) == (twin_terminated, twin_truncated)
        truncations += int(truncated.sum())
        ended = np.flatnonzero(terminated | truncated)
        if len(ended):
            batch.reset_landers(ended)
            for i in ended:
                twins[i].reset()
    assert truncations > 0  # hovering no-op landers fall, but some reach the 60-step limit


def test_an_env_batch_of_many_landers_steps_them_as_one_batch_on_the_same_trajectories():
    count = BATCH_PAYS_FROM
    seeds = list(range(100, 100 + count))
    batched = EnvBatch(DISCRETE_ID, {"enable_wind": True}, count, seeds)
    assert batched.landers is not None
    singles = [make_env(DISCRETE_ID, enable_wind=True) for _ in range(count)]
    obs = np.array([env.reset(seed=seed)[0] for env, seed in zip(singles, seeds, strict=True)])
    assert np.array_equal(batched.obs, obs)
    rng = np.random.default_rng(1)
    for _ in range(300):
        actions = rng.integers(0, 4, count)
        batched.step(actions)
        for i, env in enumerate(singles):
            next_obs, reward, terminated, truncated, _ = env.step(int(actions[i]))
            assert batched.next_obs[i].tobytes() == next_obs.tobytes()
            assert batched.rewards[i].tobytes() == reward.tobytes()
            assert batched.terminated[i] == terminated and batched.truncated[i] == truncated
            if terminated or truncated:
                next_obs, _ = env.reset()
            assert batched._after[i].tobytes() == next_obs.tobytes()
        batched.advance()


def test_few_envs_or_other_envs_are_stepped_one_by_one():
    many, fewer = list(range(BATCH_PAYS_FROM)), list(range(BATCH_PAYS_FROM - 1))
    assert EnvBatch(DISCRETE_ID, {}, len(fewer), fewer).landers is None
    assert EnvBatch(DISCRETE_ID, {"action_repeat": 2}, len(many), many).landers is None
    assert EnvBatch("CartPole-v1", {}, len(many), many).landers is None


def test_adopt_declines_envs_it_cannot_step_together():
    def started(**kwargs):
        env = make_env(DISCRETE_ID, **kwargs)
        env.reset(seed=0)
        return env

    assert LanderBatch.adopt([started(), started(enable_wind=True)]) is None
    assert LanderBatch.adopt([started(), started(max_episode_steps=50)]) is None
    assert LanderBatch.adopt([started(action_repeat=3)]) is None
    assert LanderBatch.adopt([make_env(DISCRETE_ID)]) is None  # no episode yet
    placed = started()
    placed.unwrapped.place_lander(10.0, 8.0)
    assert LanderBatch.adopt([placed]) is None  # placed by hand: its next step has no shaping
    assert LanderBatch.adopt([started(), started()]) is not None


def test_bad_actions_and_misuse_get_one_line_errors():
    batch = LanderBatch(3)
    with pytest.raises(RuntimeError, match="before reset"):
        batch.step(np.zeros(3, dtype=np.int64))
    batch.reset(seeds=[0, 1, 2])
    for actions, where in (
        (np.array([0, 4, 1]), "lander 1's action 4"),
        (np.array([0, 1, -1]), "lander 2's action -1"),
        (np.zeros(2, dtype=np.int64), "shape \\(2,\\)"),
        (np.zeros(3), "dtype float64"),  # floats are not discrete actions
    ):
        with pytest.raises(InvalidActionError, match=where) as error:
            batch.step(actions)
        assert "integers 0 (noop)" in str(error.value) and "\n" not in str(error.value)
    with pytest.raises(ValueError, match="2 seeds for 1 landers to reset \\(allowed: one seed"):
        batch.reset_landers([0], seeds=[1, 2])
    with pytest.raises(ValueError, match="2 seeds for 3 landers \\(allowed"):
        batch.reset(seeds=[1, 2])
    continuous = LanderBatch(2, continuous=True)
    continuous.reset(seeds=[0, 1])
    with pytest.raises(InvalidActionError, match="lander 1's action .* contains NaN"):
        continuous.step(np.array([[0.0, 0.0], [np.nan, 0.0]]))
    with pytest.raises(InvalidActionError, match="lander 0's action .* outside"):
        continuous.step(np.array([[1.5, 0.0], [0.0, 0.0]]))
    with pytest.raises(ValueError, match="num_landers=0"):
        LanderBatch(0)
    with pytest.raises(ValueError, match="draws nothing"):
        LanderBatch(2, render_mode="rgb_array")
    with pytest.raises(TypeError, match="cannot be pickled"):
        pickle.dumps(batch)
