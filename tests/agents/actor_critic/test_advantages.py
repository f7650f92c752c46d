"""GAE and n-step returns against hand-worked values, truncation and several envs included."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from morl.agents.actor_critic.advantages import gae, n_step_returns

GAMMA = 0.5


def _rollout():
    # Two envs, four steps. Env 0 is truncated at t=1 (bootstrap from its final observation's
    # value 8) and a new episode runs t=2..3. Env 1 terminates at t=2.
    rewards = np.array([[1.0, 2.0], [3.0, 4.0], [5.0, 6.0], [7.0, 8.0]])
    values = np.array([[10.0, 20.0], [11.0, 21.0], [12.0, 22.0], [13.0, 23.0]])
    next_values = np.array([[11.0, 21.0], [8.0, 22.0], [13.0, 99.0], [14.0, 24.0]])
    terminated = np.array([[0, 0], [0, 0], [0, 1], [0, 0]], dtype=bool)
    truncated = np.array([[0, 0], [1, 0], [0, 0], [0, 0]], dtype=bool)
    return rewards, values, next_values, terminated, truncated


def test_one_step_td_targets_by_hand():
    rewards, values, next_values, terminated, truncated = _rollout()
    returns = n_step_returns(rewards, next_values, terminated, truncated, GAMMA, 1)
    expected = np.array(
        [
            [1 + 0.5 * 11, 2 + 0.5 * 21],
            [3 + 0.5 * 8, 4 + 0.5 * 22],  # truncated: bootstraps from the final observation
            [5 + 0.5 * 13, 6.0],  # terminated: no bootstrap (99 is ignored)
            [7 + 0.5 * 14, 8 + 0.5 * 24],
        ]
    )
    np.testing.assert_allclose(returns, expected)
    advantages, targets = gae(rewards, values, next_values, terminated, truncated, GAMMA, 0.0)
    np.testing.assert_allclose(targets, expected)
    np.testing.assert_allclose(advantages, expected - values)


def test_full_return_by_hand():
    rewards, values, next_values, terminated, truncated = _rollout()
    full = n_step_returns(rewards, next_values, terminated, truncated, GAMMA, None)
    expected = np.array(
        [
            # env 0: episode t=0..1 truncated (bootstrap 8); episode t=2..3, rollout end (14).
            [1 + 0.5 * 3 + 0.25 * 8, 2 + 0.5 * 4 + 0.25 * 6],
            [3 + 0.5 * 8, 4 + 0.5 * 6],
            [5 + 0.5 * 7 + 0.25 * 14, 6.0],
            # env 1: a new episode at t=3, bootstrapped at the rollout's end.
            [7 + 0.5 * 14, 8 + 0.5 * 24],
        ]
    )
    np.testing.assert_allclose(full, expected)
    _, targets = gae(rewards, values, next_values, terminated, truncated, GAMMA, 1.0)
    np.testing.assert_allclose(targets, expected)


def test_two_step_returns_by_hand():
    rewards, _, next_values, terminated, truncated = _rollout()
    returns = n_step_returns(rewards, next_values, terminated, truncated, GAMMA, 2)
    expected = np.array(
        [
            [1 + 0.5 * 3 + 0.25 * 8, 2 + 0.5 * 4 + 0.25 * 22],
            [3 + 0.5 * 8, 4 + 0.5 * 6],
            [5 + 0.5 * 7 + 0.25 * 14, 6.0],
            [7 + 0.5 * 14, 8 + 0.5 * 24],
        ]
    )
    np.testing.assert_allclose(returns, expected)


def test_gae_with_lambda_by_hand():
    # One env, no episode end: A_t = d_t + gamma*lam*A_{t+1}.
    rewards = np.array([[1.0], [2.0], [3.0]])
    values = np.array([[1.0], [2.0], [3.0]])
    next_values = np.array([[2.0], [3.0], [4.0]])
    flags = np.zeros((3, 1), dtype=bool)
    advantages, returns = gae(rewards, values, next_values, flags, flags, 0.9, 0.8)
    deltas = [1 + 0.9 * 2 - 1, 2 + 0.9 * 3 - 2, 3 + 0.9 * 4 - 3]
    a2 = deltas[2]
    a1 = deltas[1] + 0.72 * a2
    a0 = deltas[0] + 0.72 * a1
    np.testing.assert_allclose(advantages[:, 0], [a0, a1, a2])
    np.testing.assert_allclose(returns, advantages + values)


def test_vector_rewards_are_per_objective():
    rewards, values, next_values, terminated, truncated = _rollout()
    stacked = np.stack([rewards, -2 * rewards], axis=-1)
    stacked_values = np.stack([values, -2 * values], axis=-1)
    stacked_next = np.stack([next_values, -2 * next_values], axis=-1)
    advantages, _ = gae(stacked, stacked_values, stacked_next, terminated, truncated, GAMMA, 0.7)
    scalar, _ = gae(rewards, values, next_values, terminated, truncated, GAMMA, 0.7)
    np.testing.assert_allclose(advantages[..., 0], scalar)
    np.testing.assert_allclose(advantages[..., 1], -2 * scalar)


def test_a_horizon_below_one_is_refused():
    rewards, _, next_values, terminated, truncated = _rollout()
    with pytest.raises(ValueError, match="must be >= 1"):
        n_step_returns(rewards, next_values, terminated, truncated, GAMMA, 0)


@settings(max_examples=60, deadline=None)
@given(
    steps=st.integers(1, 12),
    envs=st.integers(1, 3),
    gamma=st.floats(0.0, 1.0),
    seed=st.integers(0, 2**31 - 1),
)
def test_gae_at_lambda_one_is_the_full_return_and_n_one_is_td(steps, envs, gamma, seed):
    rng = np.random.default_rng(seed)
    rewards = rng.normal(size=(steps, envs))
    values = rng.normal(size=(steps, envs))
    next_values = rng.normal(size=(steps, envs))
    terminated = rng.random((steps, envs)) < 0.2
    truncated = ~terminated & (rng.random((steps, envs)) < 0.2)
    # Within an episode the next state's value is the value of the next step's state.
    ongoing = ~(terminated | truncated)[:-1]
    next_values[:-1] = np.where(ongoing, values[1:], next_values[:-1])
    _, full = gae(rewards, values, next_values, terminated, truncated, gamma, 1.0)
    mc = n_step_returns(rewards, next_values, terminated, truncated, gamma, None)
    np.testing.assert_allclose(full, mc, atol=1e-9)
    _, td = gae(rewards, values, next_values, terminated, truncated, gamma, 0.0)
    one = n_step_returns(rewards, next_values, terminated, truncated, gamma, 1)
    np.testing.assert_allclose(td, one, atol=1e-9)
    # A horizon as long as the rollout is the full return.
    np.testing.assert_allclose(
        n_step_returns(rewards, next_values, terminated, truncated, gamma, steps), mc, atol=1e-9
    )
