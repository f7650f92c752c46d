"""The lander against Gymnasium's own Box2D LunarLander-v3: first observations, the scalar
reward of weights (1, 0, 1, 1), and the legs' stops."""

from __future__ import annotations

import importlib.util
import sys

import gymnasium as gym
import numpy as np
import pymunk
import pytest
from gymnasium.envs.box2d.lunar_lander import LunarLander, heuristic
from repo_paths import BENCHMARKS

import morl.envs  # noqa: F401  (registers the ids)
from morl.envs import CONTINUOUS_ID, DISCRETE_ID, MOLunarLander

GYMNASIUM_WEIGHTS = np.array([1.0, 0.0, 1.0, 1.0])
LANDING, LEG_FIRST, SHAPING, FUEL = range(4)


def _fidelity_benchmark():
    """benchmarks/lander_fidelity.py, whose tolerances the tests share."""
    path = BENCHMARKS / "lander_fidelity.py"
    spec = importlib.util.spec_from_file_location("lander_fidelity", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault(spec.name, module)  # its dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("enable_wind", [False, True])
def test_first_observations_match_gymnasium_with_and_without_wind(enable_wind):
    """The reset's step carries the random push; with wind on, the wind's force adds to it."""
    benchmark = _fidelity_benchmark()
    tolerance = np.array(benchmark.FIRST_OBSERVATION_TOLERANCE)
    assert benchmark.FIRST_OBSERVATION_SEEDS == tuple(range(10))
    differences = benchmark.first_observation_differences(enable_wind)
    assert differences.shape == (10, 8)
    worst = differences.max(axis=0)
    assert np.all(worst <= tolerance), f"largest differences {worst}, tolerance {tolerance}"
    # The push is what moves the lander at first: no seed starts (nearly) at rest.
    for seed in range(10):
        observation, _ = MOLunarLander(enable_wind=enable_wind).reset(seed=seed)
        assert np.hypot(observation[2], observation[3]) > 0.05


def _episodes(env: gym.Env, policy: str, episodes: int, seed: int):
    """Yield (reward, info, terminated) of every step of seeded episodes."""
    rng = np.random.default_rng(seed)
    for episode in range(episodes):
        observation, _ = env.reset(seed=seed + episode)
        while True:
            if policy == "heuristic":
                action = heuristic(env, observation)
            elif env.unwrapped.continuous:
                action = rng.uniform(-1.0, 1.0, size=2).astype(np.float32)
            else:
                action = int(rng.integers(4))
            observation, reward, terminated, truncated, info = env.step(action)
            yield reward, info, terminated
            if terminated or truncated:
                break


@pytest.mark.parametrize("enable_wind", [False, True])
@pytest.mark.parametrize("env_id", [DISCRETE_ID, CONTINUOUS_ID])
@pytest.mark.parametrize("policy", ["random", "heuristic"])
def test_gymnasium_weights_give_gymnasium_reward_at_every_step(policy, env_id, enable_wind):
    """25 episodes per case, 200 over the 8 cases; the last steps (crash, off screen, at rest)
    included, where Gymnasium's reward is exactly +-100."""
    env = gym.make(env_id, enable_wind=enable_wind)
    endings = set()
    for reward, info, terminated in _episodes(env, policy, episodes=25, seed=100):
        scalar = float(GYMNASIUM_WEIGHTS @ reward.astype(np.float64))
        expected = info["gymnasium_reward"]
        assert scalar == pytest.approx(expected, rel=1e-6, abs=1e-6)
        if terminated:
            assert expected in (-100.0, 100.0) and scalar == expected
            assert reward[SHAPING] == 0.0 and reward[FUEL] == 0.0
            endings.add(expected)
    # Both kinds of last step occur: random actions crash, the heuristic lands at rest.
    assert (100.0 if policy == "heuristic" else -100.0) in endings


def test_mo_gymnasium_convention_keeps_the_last_steps_shaping_and_fuel():
    kept = gym.make(DISCRETE_ID, terminal_shaping_and_fuel=True)
    default = gym.make(DISCRETE_ID)
    last = {}
    for name, env in (("kept", kept), ("default", default)):
        for reward, info, terminated in _episodes(env, "random", episodes=1, seed=3):
            if terminated:
                last[name] = (reward, info["gymnasium_reward"])
    (kept_reward, kept_scalar), (default_reward, default_scalar) = last["kept"], last["default"]
    assert kept_scalar == default_scalar == kept_reward[LANDING] == -100.0
    assert kept_reward[SHAPING] != 0.0  # a crash step changes the potential
    assert default_reward[SHAPING] == default_reward[FUEL] == 0.0
    np.testing.assert_array_equal(kept_reward[:2], default_reward[:2])


def _leg_angles_at_stops(env, lander, legs, motors, step) -> tuple[np.ndarray, np.ndarray]:
    """(lower stop, upper stop) of (leg angle - body angle) for both legs, each reached by the
    legs' own motors at their own speed, in slow free fall."""
    for _ in range(30):
        step()
    lower = np.array([leg.angle - lander().angle for leg in legs()])
    motors()
    for _ in range(200):
        step()
    upper = np.array([leg.angle - lander().angle for leg in legs()])
    return lower, upper


def test_leg_stops_match_box2d():
    """Box2D measures the hinge angle from the legs' initial 0.05 rad turn: Gymnasium's limits
    (0.4, 0.9) sit at (0.35, 0.85) of the physical angle, and the motor holds a leg slightly
    past either stop."""
    reference = LunarLander(gravity=-0.5)
    reference.reset(seed=3)

    def reverse_box2d_motors():
        for leg in reference.legs:
            leg.joint.motorSpeed = -leg.joint.motorSpeed

    box2d = _leg_angles_at_stops(
        reference,
        lambda: reference.lander,
        lambda: reference.legs,
        reverse_box2d_motors,
        lambda: reference.step(0),
    )

    ours = MOLunarLander(gravity=-0.5)
    ours.reset(seed=3)

    def reverse_pymunk_motors():
        for joint in ours.space.constraints:
            if isinstance(joint, pymunk.SimpleMotor):
                joint.rate = -joint.rate

    pymunk_stops = _leg_angles_at_stops(
        ours, lambda: ours.lander, lambda: ours.legs, reverse_pymunk_motors, lambda: ours.step(0)
    )
    for box2d_stop, pymunk_stop in zip(box2d, pymunk_stops, strict=True):
        np.testing.assert_allclose(pymunk_stop, box2d_stop, atol=0.003)
    assert box2d[1][0] == pytest.approx(0.852, abs=0.002)  # the upper stop, not 0.9
