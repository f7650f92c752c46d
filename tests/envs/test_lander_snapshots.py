"""Snapshots of the lander: pickle and copy.deepcopy, at any step, continue bit-identically."""

from __future__ import annotations

import copy
import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.envs.box2d.lunar_lander import heuristic

import morl.envs  # noqa: F401  (registers the ids)
from morl.envs import CONTINUOUS_ID, DISCRETE_ID, MOLunarLander


def _pickled(env):
    return pickle.loads(pickle.dumps(env))


COPIES = {"deepcopy": copy.deepcopy, "pickle": _pickled}
# The heuristic lands (legs in contact, joints loaded, the rest counter running) within the 200
# steps after each snapshot; random actions crash within them and go on into new episodes.
CASES = {
    "heuristic": (DISCRETE_ID, {"enable_wind": True}),
    "random": (CONTINUOUS_ID, {}),
}


class _Run:
    """An env made by gymnasium.make (TimeLimit, OrderEnforcing), a policy and its own rng."""

    def __init__(self, policy: str, seed: int) -> None:
        env_id, kwargs = CASES[policy]
        self.env = gym.make(env_id, **kwargs)
        self.policy = policy
        self.rng = np.random.default_rng(seed)
        self.observation, _ = self.env.reset(seed=seed)

    def action(self):
        if self.policy == "heuristic":
            return heuristic(self.env, self.observation)
        return self.rng.uniform(-1.0, 1.0, size=2).astype(np.float32)

    def advance(self, steps: int, draw: bool = True) -> list:
        """Step ``steps`` times, resetting (unseeded) after each episode; every output, and
        where ``draw``, the env's generator state and next draws after them."""
        record = []
        for _ in range(steps):
            self.observation, reward, terminated, truncated, info = self.env.step(self.action())
            record.append(
                (self.observation.tobytes(), reward.tobytes(), terminated, truncated, info)
            )
            if terminated or truncated:
                self.observation, info = self.env.reset()
                record.append(("reset", self.observation.tobytes(), info))
        if not draw:
            return record
        # The env's random numbers go on alike: its generator's state and its next draws.
        generator = self.env.unwrapped.np_random
        record.append(generator.bit_generator.state)
        record.append(generator.random(4).tobytes())
        return record


@pytest.mark.parametrize("method", list(COPIES))
@pytest.mark.parametrize("at_step", [0, 37, 150])
@pytest.mark.parametrize("policy", list(CASES))
def test_a_snapshot_continues_bit_identically(policy, at_step, method):
    original = _Run(policy, seed=8)
    original.advance(at_step, draw=False)
    snapshot = copy.copy(original)
    snapshot.env = COPIES[method](original.env)
    snapshot.rng = copy.deepcopy(original.rng)
    assert type(snapshot.env) is type(original.env) and snapshot.env.spec == original.env.spec
    assert snapshot.env.unwrapped is not original.env.unwrapped

    expected = original.advance(200)
    assert snapshot.advance(200) == expected
    episode_ends = sum(1 for entry in expected if isinstance(entry, tuple) and entry[0] == "reset")
    if policy == "random":
        assert episode_ends >= 1  # the copy went on into new episodes, too
    elif at_step > 0:
        # Seed 8's heuristic episode touches down at step 128 and comes to rest at step 203.
        landed = [e for e in expected if len(e) == 5 and e[2] and e[4]["gymnasium_reward"] == 100]
        assert landed


def test_a_snapshot_after_a_hand_placed_landing_continues_bit_identically():
    env = MOLunarLander()
    env.reset(seed=2)
    terrain = env.terrain
    env.place_lander((terrain.pad_x1 + terrain.pad_x2) / 2, 0.99 * terrain.pad_y + 0.7)
    for _ in range(15):  # the legs touch down
        env.step(0)
    twin = copy.deepcopy(env)
    for _ in range(100):
        expected = env.step(0)
        observation, reward, terminated, truncated, info = twin.step(0)
        assert observation.tobytes() == expected[0].tobytes()
        assert reward.tobytes() == expected[1].tobytes()
        assert (terminated, truncated, info) == expected[2:]
        if terminated:
            break
    assert terminated and info["gymnasium_reward"] == 100.0


def test_a_snapshot_renders_the_same_frames():
    env = MOLunarLander(render_mode="rgb_array")
    env.reset(seed=4)
    for _ in range(10):
        env.step(2)  # the main engine's flames are in the frame
    twin = _pickled(env)
    for _ in range(5):
        env.step(1)
        twin.step(1)
        assert np.array_equal(env.render(), twin.render())


def test_an_env_before_reset_can_be_copied():
    twin = copy.deepcopy(gym.make(DISCRETE_ID))
    with pytest.raises(gym.error.ResetNeeded):
        twin.step(0)
    twin.reset(seed=0)
    twin.step(0)


def test_a_space_changed_by_hand_is_refused_with_a_clear_error():
    env = MOLunarLander()
    env.reset(seed=0)
    env.step(0)
    env.lander.velocity = (3.0, 0.0)  # not through place_lander, so not in the replay log
    with pytest.raises(RuntimeError, match="place_lander"):
        copy.deepcopy(env)
