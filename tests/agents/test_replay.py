import numpy as np
import pytest

from morl.agents.dqn.prioritized import PrioritizedReplayBuffer
from morl.agents.replay import ReplayBuffer


def fill(buffer, count, start=0):
    for i in range(start, start + count):
        buffer.add(
            np.full(3, i, np.float32),
            i % 4,
            np.array([i, -i], np.float32),
            np.full(3, i + 1, np.float32),
            0.99,
        )


def test_ring_buffer_overwrites_oldest_and_samples_stored_rows():
    buffer = ReplayBuffer(capacity=5, obs_shape=(3,), reward_dim=2, batch_size=32)
    fill(buffer, 8)
    assert len(buffer) == 5
    assert sorted(buffer.obs[:, 0].tolist()) == [3, 4, 5, 6, 7]
    batch = buffer.sample(np.random.default_rng(0))
    assert batch.obs.shape == (32, 3) and batch.rewards.shape == (32, 2)
    ids = batch.obs[:, 0]
    assert set(ids.tolist()) <= {3, 4, 5, 6, 7}
    # Rows stay aligned across arrays.
    np.testing.assert_array_equal(batch.next_obs[:, 0], ids + 1)
    np.testing.assert_array_equal(batch.rewards[:, 0], ids)
    np.testing.assert_array_equal(batch.actions, ids.astype(int) % 4)
    np.testing.assert_array_equal(batch.weights, 1.0)


def test_sample_reuses_preallocated_arrays():
    buffer = ReplayBuffer(capacity=10, obs_shape=(3,), reward_dim=2, batch_size=4)
    fill(buffer, 10)
    first = buffer.sample(np.random.default_rng(0))
    obs_array = first.obs
    second = buffer.sample(np.random.default_rng(1))
    assert second.obs is obs_array


def test_state_dict_round_trip():
    buffer = PrioritizedReplayBuffer(capacity=6, obs_shape=(3,), reward_dim=2, batch_size=4)
    fill(buffer, 9)
    buffer.update_priorities(np.array([0, 1]), np.array([5.0, 0.25]))
    clone = PrioritizedReplayBuffer(capacity=6, obs_shape=(3,), reward_dim=2, batch_size=4)
    clone.load_state_dict(buffer.state_dict())
    a = buffer.sample(np.random.default_rng(3), beta=0.5)
    a_obs, a_w = a.obs.copy(), a.weights.copy()
    b = clone.sample(np.random.default_rng(3), beta=0.5)
    np.testing.assert_array_equal(a_obs, b.obs)
    np.testing.assert_array_equal(a_w, b.weights)


def test_prioritized_new_transitions_enter_at_max_priority():
    buffer = PrioritizedReplayBuffer(
        capacity=8, obs_shape=(3,), reward_dim=2, batch_size=4, alpha=1.0, eps=0.0
    )
    fill(buffer, 4)
    buffer.sample(np.random.default_rng(0))  # flushes the new slots into the tree
    np.testing.assert_allclose(buffer.tree.get(np.arange(4)), 1.0)
    buffer.update_priorities(np.array([0, 1, 2, 3]), np.array([0.5, 3.0, 1.0, 2.0]))
    fill(buffer, 1, start=4)
    buffer.sample(np.random.default_rng(0))
    assert buffer.tree.get(4) == pytest.approx(3.0)


def test_prioritized_probabilities_and_importance_weights():
    alpha, beta = 0.7, 0.4
    buffer = PrioritizedReplayBuffer(
        capacity=4, obs_shape=(3,), reward_dim=2, batch_size=4000, alpha=alpha, eps=1e-6
    )
    fill(buffer, 4)
    td = np.array([1.0, 2.0, 4.0, 8.0])
    buffer.sample(np.random.default_rng(0))
    buffer.update_priorities(np.arange(4), td)
    batch = buffer.sample(np.random.default_rng(1), beta=beta)
    ids = batch.obs[:, 0].astype(int)
    p = (td + 1e-6) ** alpha
    p /= p.sum()
    frequencies = np.bincount(ids, minlength=4) / ids.size
    np.testing.assert_allclose(frequencies, p, atol=0.02)
    w = (4 * p) ** -beta
    w /= w[ids].max()
    np.testing.assert_allclose(batch.weights, w[ids], rtol=1e-5)
