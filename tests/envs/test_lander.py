"""Behaviour of the pymunk lander: spaces, rewards in hand-built situations, seeding, bad input."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import morl.envs  # noqa: F401  (registers the ids)
from morl.envs import CONTINUOUS_ID, DISCRETE_ID, OBJECTIVES, InvalidActionError, MOLunarLander
from morl.envs import constants as C
from morl.envs.lunar_lander import REST_STEPS

LANDING, LEG_FIRST, SHAPING, FUEL = range(4)
# Height of the body's origin above the pad at which the feet (legs at their stops) hang just
# clear of it.
FEET_CLEARANCE = 0.575


def make(continuous: bool = False, **kwargs) -> MOLunarLander:
    env = MOLunarLander(continuous=continuous, **kwargs)
    env.reset(seed=0)
    return env


def run_noop(env: MOLunarLander, steps: int = 400) -> list[tuple[np.ndarray, dict]]:
    """Step the no-op action until the episode ends; return (reward, info) per step."""
    noop = np.zeros(2, dtype=np.float32) if env.continuous else 0
    history = []
    for _ in range(steps):
        _, reward, terminated, _, info = env.step(noop)
        history.append((reward, info))
        if terminated:
            return history
    raise AssertionError(f"the episode did not end within {steps} steps")


def pad_centre(env: MOLunarLander) -> tuple[float, float]:
    terrain = env.terrain
    return (terrain.pad_x1 + terrain.pad_x2) / 2.0, 0.99 * terrain.pad_y


def test_contract_attributes_and_spaces():
    env = make()
    assert env.reward_dim == 4
    assert env.objectives == OBJECTIVES == ("landing", "leg_first", "shaping", "fuel")
    assert env.reward_space.dtype == np.float32 and env.reward_space.shape == (4,)
    assert env.observation_space.shape == (8,) and env.observation_space.dtype == np.float32
    assert env.action_space == gym.spaces.Discrete(4)
    assert make(continuous=True).action_space == gym.spaces.Box(-1, 1, (2,), np.float32)
    observation, reward, terminated, truncated, info = env.step(0)
    assert observation.dtype == np.float32 and observation.shape == (8,)
    assert reward.dtype == np.float32 and reward.shape == (4,)
    for key in (
        "main_throttle",
        "side_throttle",
        "legs_in_contact",
        "left_leg_contact",
        "right_leg_contact",
        "first_leg",
        "gymnasium_reward",
    ):
        assert key in info


def test_registration():
    for env_id, continuous in ((DISCRETE_ID, False), (CONTINUOUS_ID, True)):
        spec = gym.spec(env_id)
        assert spec.max_episode_steps == 1000
        assert spec.reward_threshold == 200
        env = gym.make(env_id, disable_env_checker=True)
        assert env.unwrapped.continuous is continuous


def test_first_observation_matches_gymnasium_normalisation():
    """At reset the lander starts at the top centre: x ~ 0, y ~ 1.4 in Gymnasium's units."""
    env = MOLunarLander()
    observation, _ = env.reset(seed=3)
    expected_y = (C.VIEWPORT_H_M - (C.VIEWPORT_H_M / 4 + C.LEG_DOWN / C.SCALE)) / (
        C.VIEWPORT_H_M / 2
    )
    assert abs(observation[0]) < 0.02
    assert observation[1] == pytest.approx(expected_y, abs=0.01)
    assert observation[6] == observation[7] == 0.0


def test_soft_landing_gives_plus_100_once():
    env = make()
    x, pad_y = pad_centre(env)
    env.place_lander(x, pad_y + FEET_CLEARANCE, velocity=(0.0, -0.3))
    history = run_noop(env)
    landing = np.array([reward[LANDING] for reward, _ in history])
    assert landing[-1] == 100.0
    assert np.count_nonzero(landing) == 1
    final_info = history[-1][1]
    assert final_info["legs_in_contact"] == 2
    assert final_info["gymnasium_reward"] == 100.0


def test_observe_rest_counts_the_quiet_steps_to_the_landing_bonus():
    """The ninth observation is the rest time served: it climbs by 1 / REST_STEPS a quiet step,
    drops to 0 when an engine stirs the lander, reads 1 on the step that pays +100, and the
    first eight observations are Gymnasium's, as without the option."""
    plain, observed = make(), make(observe_rest=True)
    assert observed.observation_space.shape == (9,)
    assert observed.observation_space.low[8] == 0.0 and observed.observation_space.high[8] == 1.0
    x, pad_y = pad_centre(plain)
    for env in (plain, observed):
        env.place_lander(x, pad_y + FEET_CLEARANCE, velocity=(0.0, -0.3))
    rest_share, stirred = [], False
    for _ in range(400):
        # Once the lander has rested for ten steps, one main-engine burst stirs it.
        action = 2 if not stirred and rest_share[-10:] == [*range(1, 11)] else 0
        stirred = stirred or action == 2
        plain_obs, plain_reward, plain_done, _, _ = plain.step(action)
        obs, reward, terminated, _, _ = observed.step(action)
        assert observed.observation_space.contains(obs)
        np.testing.assert_array_equal(obs[:8], plain_obs)
        np.testing.assert_array_equal(reward, plain_reward)
        assert terminated == plain_done
        rest_share.append(round(float(obs[8]) * REST_STEPS))
        if terminated:
            break
    assert stirred and terminated and reward[LANDING] == 100.0
    assert rest_share[-REST_STEPS:] == list(range(1, REST_STEPS + 1))
    assert 0 in rest_share[rest_share.index(10) :], "the engine burst did not reset the count"


def test_crash_gives_minus_100():
    env = make()
    x, pad_y = pad_centre(env)
    env.place_lander(x, pad_y + 2.0, velocity=(0.0, -8.0))
    history = run_noop(env)
    assert history[-1][0][LANDING] == -100.0
    assert history[-1][1]["gymnasium_reward"] == -100.0
    assert all(reward[LANDING] == 0.0 for reward, _ in history[:-1])


def test_leaving_the_screen_gives_minus_100():
    env = make()
    env.place_lander(1.0, 10.0, velocity=(-5.0, 0.0))
    history = run_noop(env)
    assert history[-1][0][LANDING] == -100.0


@pytest.mark.parametrize(
    ("angle", "expected", "first_leg"),
    [(0.25, 1.0, "left"), (-0.25, -1.0, "right")],
)
def test_leg_first_is_given_once_for_the_leg_that_touches_first(angle, expected, first_leg):
    # A positive angle turns the lander anticlockwise, which lowers its left (-x) leg.
    env = make()
    x, pad_y = pad_centre(env)
    env.place_lander(x, pad_y + FEET_CLEARANCE + 0.15, angle=angle, velocity=(0.0, -0.5))
    history = run_noop(env)
    leg_first = np.array([reward[LEG_FIRST] for reward, _ in history])
    assert np.count_nonzero(leg_first) == 1
    assert leg_first.sum() == expected
    touched = next(info for _, info in history if info["legs_in_contact"])
    assert touched["first_leg"] == first_leg
    assert touched[f"{first_leg}_leg_contact"]
    # Both legs end on the ground, and the reward is not repeated when the second one lands.
    assert history[-1][1]["legs_in_contact"] == 2
    assert history[-1][1]["first_leg"] == first_leg


def test_leg_first_is_zero_when_both_legs_touch_together():
    env = make()
    x, pad_y = pad_centre(env)
    env.place_lander(x, pad_y + FEET_CLEARANCE, velocity=(0.0, -0.5))
    history = run_noop(env)
    assert all(reward[LEG_FIRST] == 0.0 for reward, _ in history)
    assert next(info for _, info in history if info["legs_in_contact"])["first_leg"] == "both"


def test_observation_contact_flags_are_right_then_left():
    env = make()
    x, pad_y = pad_centre(env)
    env.place_lander(x, pad_y + FEET_CLEARANCE + 0.15, angle=-0.25, velocity=(0.0, -0.5))
    for _ in range(200):
        observation, _, _, _, info = env.step(0)
        if info["legs_in_contact"]:
            break
    assert info["right_leg_contact"] and not info["left_leg_contact"]
    assert observation[6] == 1.0 and observation[7] == 0.0


@pytest.mark.parametrize(
    ("continuous", "action", "fuel", "main", "side"),
    [
        (False, 0, 0.0, 0.0, 0.0),
        (False, 2, -0.3, 1.0, 0.0),
        (False, 1, -0.03, 0.0, 1.0),
        (False, 3, -0.03, 0.0, 1.0),
        (True, [1.0, 0.0], -0.3, 1.0, 0.0),
        (True, [0.5, 0.0], -0.3 * 0.75, 0.75, 0.0),
        (True, [0.0, 0.0], 0.0, 0.0, 0.0),  # main engine is off at and below 0
        (True, [-1.0, 0.45], 0.0, 0.0, 0.0),  # lateral dead zone
        (True, [-1.0, -0.75], -0.03 * 0.75, 0.0, 0.75),
        (True, [1.0, 1.0], -0.33, 1.0, 1.0),
    ],
)
def test_fuel_cost_and_throttles(continuous, action, fuel, main, side):
    env = make(continuous=continuous)
    action = np.array(action, dtype=np.float32) if continuous else action
    _, reward, _, _, info = env.step(action)
    assert reward[FUEL] == pytest.approx(fuel, abs=1e-6)
    assert info["main_throttle"] == pytest.approx(main, abs=1e-6)
    assert info["side_throttle"] == pytest.approx(side, abs=1e-6)


def test_engines_push_the_right_way():
    """Main pushes up; as in Gymnasium, the left engine (1) turns the lander anticlockwise."""
    up = make()
    idle = make()
    for _ in range(10):
        obs_up, *_ = up.step(2)
        obs_idle, *_ = idle.step(0)
    assert obs_up[3] > obs_idle[3] + 0.1
    left = make()
    right = make()
    for _ in range(10):
        obs_left, *_ = left.step(1)
        obs_right, *_ = right.step(3)
    assert obs_left[5] > 0.1 and obs_right[5] < -0.1


def test_gymnasium_weights_reproduce_the_scalar_reward_at_every_step():
    env = make()
    rng = np.random.default_rng(1)
    weights = np.array([1.0, 0.0, 1.0, 1.0])
    for _ in range(500):
        _, reward, terminated, _, info = env.step(int(rng.integers(4)))
        assert float(weights @ reward) == pytest.approx(info["gymnasium_reward"], abs=1e-4)
        if terminated:
            assert info["gymnasium_reward"] == reward[LANDING]
            assert reward[SHAPING] == reward[FUEL] == 0.0  # Gymnasium replaces the reward
            env.reset()


def test_same_seed_and_actions_give_bit_identical_episodes():
    def trajectory(seed: int, continuous: bool) -> tuple[np.ndarray, np.ndarray]:
        env = MOLunarLander(continuous=continuous, enable_wind=True)
        env.action_space.seed(seed)
        actions = [env.action_space.sample() for _ in range(600)]
        observations, rewards = [env.reset(seed=seed)[0]], []
        for action in actions:
            observation, reward, terminated, _, _ = env.step(action)
            observations.append(observation)
            rewards.append(reward)
            if terminated:
                observations.append(env.reset()[0])
        return np.array(observations), np.array(rewards)

    for continuous in (False, True):
        first, second = trajectory(7, continuous), trajectory(7, continuous)
        assert np.array_equal(first[0], second[0]) and np.array_equal(first[1], second[1])
        other = trajectory(8, continuous)
        assert not np.array_equal(first[0][:50], other[0][:50])


def test_a_seeded_episode_does_not_depend_on_earlier_episodes():
    def episode(env: MOLunarLander, seed: int) -> np.ndarray:
        rng = np.random.default_rng(seed)
        observations = [env.reset(seed=seed)[0]]
        for _ in range(300):
            observation, reward, terminated, _, _ = env.step(int(rng.integers(4)))
            observations.append(np.concatenate([observation, reward]))
            if terminated:
                break
        return np.array(observations[1:])

    fresh = episode(MOLunarLander(), 5)
    used = MOLunarLander()
    for seed in (1, 2, 3):
        episode(used, seed)
    assert np.array_equal(episode(used, 5), fresh)


@pytest.mark.parametrize("continuous", [False, True])
def test_a_seeded_episode_is_bit_identical_after_any_history(continuous):
    """The env reuses one pymunk space; a reset must leave no trace of the episodes before it.

    The histories end in the states that leave the most behind in the space: a crash with the
    hull on the ground, a landing at rest (legs in contact, loaded joints) and an episode cut
    short while falling. After each one more episode, the seeded episode must equal a fresh
    env's, bit for bit.
    """

    def episode(env: MOLunarLander, seed: int) -> np.ndarray:
        rng = np.random.default_rng(seed)
        rows = [env.reset(seed=seed)[0]]
        for _ in range(300):
            if continuous:
                action = rng.uniform(-1.0, 1.0, size=2).astype(np.float32)
            else:
                action = int(rng.integers(4))
            observation, reward, terminated, _, _ = env.step(action)
            rows.append(np.concatenate([observation, reward]))
            if terminated:
                break
        return np.array(rows[1:])

    def land_at_rest(env: MOLunarLander, seed: int) -> None:
        env.reset(seed=seed)
        x, pad_y = pad_centre(env)
        env.place_lander(x, pad_y + FEET_CLEARANCE, velocity=(0.0, -0.3))
        assert run_noop(env)[-1][0][LANDING] == 100.0

    def cut_short(env: MOLunarLander, seed: int) -> None:
        env.reset(seed=seed)
        for _ in range(20):
            env.step(env.action_space.sample())

    kwargs = {"continuous": continuous, "enable_wind": True}
    fresh = episode(MOLunarLander(**kwargs), 5)
    assert len(fresh) < 300  # the episode ends, with a crash, inside the step budget
    used = MOLunarLander(**kwargs)
    histories = (episode, land_at_rest, cut_short, land_at_rest, episode, cut_short)
    for index, history in enumerate(histories):
        history(used, 20 + index)
        assert np.array_equal(episode(used, 5), fresh), f"after history {index}"


def test_reset_clears_contacts_and_joint_impulses_and_lays_out_the_new_terrain():
    used = make()
    x, pad_y = pad_centre(used)
    used.place_lander(x, pad_y + FEET_CLEARANCE, velocity=(0.0, -0.3))
    run_noop(used)  # ends at rest, legs on the pad
    contacts: list = []
    for body in (used.lander, *used.legs):
        body.each_arbiter(contacts.append)
    assert contacts

    for seed in (1, 2):
        used.reset(seed=seed)
        fresh = MOLunarLander()
        fresh.reset(seed=seed)
        space = used.space
        contacts = []
        for body in (used.lander, *used.legs):
            body.each_arbiter(contacts.append)
        assert contacts == []
        # The reset's first step loads the joints exactly as a new env's does.
        assert [joint.impulse for joint in space.constraints] == [
            joint.impulse for joint in fresh.space.constraints
        ]
        assert len(space.bodies) == 3 and len(space.constraints) == 6
        segments = sorted(
            (tuple(shape.a), tuple(shape.b))
            for shape in space.shapes
            if shape.body is space.static_body and shape.b.x - shape.a.x < C.VIEWPORT_W_M
        )
        assert segments == sorted(used.terrain.segments)
        assert len(space.shapes) == 1 + len(segments) + 3  # floor, terrain, hull and feet


def test_terrain_and_push_follow_gymnasium_random_draws():
    """The same seed gives Gymnasium's terrain: its heights come from the same draws."""
    env = MOLunarLander()
    env.reset(seed=11)
    rng = np.random.default_rng(np.random.SeedSequence(11))
    heights = rng.uniform(0, C.VIEWPORT_H_M / 2, size=C.CHUNKS + 1)
    heights[3:8] = C.VIEWPORT_H_M / 4
    assert env.terrain.y[0] == pytest.approx(0.33 * (heights[-1] + heights[0] + heights[1]))
    assert env.terrain.y[5] == pytest.approx(0.99 * C.VIEWPORT_H_M / 4)


def test_options_gravity_and_wind():
    light = make(gravity=-2.0)
    heavy = make(gravity=-11.0)
    for _ in range(20):
        obs_light, *_ = light.step(0)
        obs_heavy, *_ = heavy.step(0)
    assert obs_light[3] > obs_heavy[3]
    with pytest.raises(ValueError, match="gravity"):
        MOLunarLander(gravity=-13.0)
    with pytest.raises(ValueError, match="gravity"):
        MOLunarLander(gravity=0.0)
    calm, windy = make(), make(enable_wind=True, wind_power=20.0, turbulence_power=2.0)
    for _ in range(30):
        obs_calm, *_ = calm.step(0)
        obs_windy, *_ = windy.step(0)
    assert not np.allclose(obs_calm[[0, 2, 4, 5]], obs_windy[[0, 2, 4, 5]], atol=1e-3)


def test_step_before_reset_raises():
    with pytest.raises(gym.error.ResetNeeded, match="reset"):
        MOLunarLander().step(0)
    with pytest.raises(gym.error.ResetNeeded):
        gym.make(DISCRETE_ID, disable_env_checker=True).step(0)


@pytest.mark.parametrize("action", [4, -1, 2.0, "2", None, [1]])
def test_discrete_action_outside_the_space_raises(action):
    env = make()
    with pytest.raises(InvalidActionError) as error:
        env.step(action)
    message = str(error.value)
    assert repr(action) in message and "Discrete(4)" in message
    assert isinstance(error.value, ValueError)


def test_numpy_integer_actions_are_accepted():
    env = make()
    env.step(np.int64(2))
    env.step(np.array(3))


@pytest.mark.parametrize(
    ("action", "reason"),
    [
        ([1.5, 0.0], "outside"),
        ([0.0, -1.01], "outside"),
        ([math.nan, 0.0], "NaN"),
        ([0.0, math.nan], "NaN"),
        ([0.0, 0.0, 0.0], "expected 2 floats"),
        ("up", "expected 2 floats"),
    ],
)
def test_continuous_action_outside_the_space_raises(action, reason):
    env = make(continuous=True)
    with pytest.raises(InvalidActionError) as error:
        env.step(action)
    message = str(error.value)
    assert reason in message and "Box(" in message and repr(action) in message


def test_bad_render_mode_raises():
    with pytest.raises(ValueError, match="render_mode"):
        MOLunarLander(render_mode="ascii")
