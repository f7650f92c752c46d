import numpy as np
import pytest

from morl.agents.nstep import NStepAccumulator


class Sink:
    def __init__(self):
        self.rows = []

    def __call__(self, obs, action, reward, next_obs, discount):
        self.rows.append(
            (
                float(obs[0]),
                int(action),
                np.array(reward, dtype=np.float64),
                float(next_obs[0]),
                float(discount),
            )
        )


def run(n, gamma, rewards, end=None, num_envs=1, env_index=0, sink=None, acc=None):
    """Feed states 0, 1, 2, ... with the given rewards; ``end`` marks the last step."""
    sink = sink or Sink()
    acc = acc or NStepAccumulator(n, gamma, num_envs, sink)
    for t, r in enumerate(rewards):
        last = t == len(rewards) - 1
        acc.push(
            env_index,
            np.array([t], np.float32),
            t,
            np.array([r], np.float32),
            np.array([t + 1], np.float32),
            last and end == "terminated",
            last and end == "truncated",
        )
    return sink, acc


def test_full_windows_on_a_running_episode():
    sink, _ = run(3, 0.5, [1.0, 2.0, 3.0, 4.0, 5.0])
    # (s0: 1 + .5*2 + .25*3 = 2.75 -> s3), (s1: 2 + 1.5 + 1 = 4.5 -> s4), (s2: 3+2+1.25 -> s5)
    assert [(r[0], r[3], r[4]) for r in sink.rows] == [(0, 3, 0.125), (1, 4, 0.125), (2, 5, 0.125)]
    np.testing.assert_allclose([r[2][0] for r in sink.rows], [2.75, 4.5, 6.25])
    assert [r[1] for r in sink.rows] == [0, 1, 2]


def test_termination_flushes_without_bootstrap():
    sink, _ = run(3, 0.5, [1.0, 2.0, 3.0, 4.0], end="terminated")
    # s0, s1 complete normally; at termination s2 and s3 are flushed with discount 0.
    assert [(r[0], r[3]) for r in sink.rows] == [(0, 3), (1, 4), (2, 4), (3, 4)]
    np.testing.assert_allclose([r[2][0] for r in sink.rows], [2.75, 4.5, 3 + 0.5 * 4, 4.0])
    assert [r[4] for r in sink.rows] == [0.125, 0.0, 0.0, 0.0]


def test_truncation_flushes_with_bootstrap_from_the_last_state():
    sink, _ = run(3, 0.5, [1.0, 2.0], end="truncated")
    # Shorter than n: each k-step return bootstraps with gamma**k from the final state s2.
    assert [(r[0], r[3], r[4]) for r in sink.rows] == [(0, 2, 0.25), (1, 2, 0.5)]
    np.testing.assert_allclose([r[2][0] for r in sink.rows], [2.0, 2.0])


def test_termination_on_a_full_window():
    sink, _ = run(2, 0.9, [1.0, 1.0], end="terminated")
    assert [(r[0], r[3], r[4]) for r in sink.rows] == [(0, 2, 0.0), (1, 2, 0.0)]
    np.testing.assert_allclose([r[2][0] for r in sink.rows], [1.9, 1.0])


@pytest.mark.parametrize("end,discount", [("terminated", 0.0), ("truncated", 0.99), (None, 0.99)])
def test_one_step(end, discount):
    sink, _ = run(1, 0.99, [3.0], end=end)
    assert sink.rows[0][4] == discount
    assert sink.rows[0][2][0] == 3.0


def test_windows_are_per_environment_and_vector_rewards_sum_per_objective():
    sink = Sink()
    acc = NStepAccumulator(2, 0.5, 2, sink)
    for t in range(3):
        for env in (0, 1):
            acc.push(
                env,
                np.array([10 * env + t], np.float32),
                t,
                np.array([1.0, float(env + 1)], np.float32),
                np.array([10 * env + t + 1], np.float32),
                False,
                False,
            )
    rows = {r[0]: r for r in sink.rows}
    assert sorted(rows) == [0, 1, 10, 11]
    np.testing.assert_allclose(rows[0][2], [1.5, 1.5])
    np.testing.assert_allclose(rows[10][2], [1.5, 3.0])
    assert rows[10][3] == 12 and rows[0][3] == 2


class VectorSink(Sink):
    def __call__(self, obs, action, reward, next_obs, discount):
        self.rows.append(
            (float(obs[0]), np.array(reward, np.float64), np.array(discount, np.float64))
        )


@pytest.mark.parametrize("end", ["terminated", "truncated"])
def test_a_discount_per_objective_sums_each_objective_with_its_own_powers(end):
    """gamma [1.0, 0.5]: the first objective's return is a plain sum, the second's discounted
    by halves; the bootstrap factor is [1, 0.5**k], or 0 for both at a termination."""
    sink = VectorSink()
    acc = NStepAccumulator(2, np.array([1.0, 0.5]), 1, sink)
    for t, last in enumerate([False, False, True]):
        acc.push(
            0,
            np.array([t], np.float32),
            t,
            np.array([1.0, 4.0], np.float32),
            np.array([t + 1], np.float32),
            last and end == "terminated",
            last and end == "truncated",
        )
    assert [r[0] for r in sink.rows] == [0, 1, 2]
    np.testing.assert_allclose([r[1] for r in sink.rows], [[2, 6], [2, 6], [1, 4]])
    bootstrapped = end == "truncated"
    np.testing.assert_allclose(
        [r[2] for r in sink.rows],
        [
            [1.0, 0.25],
            [1.0, 0.25] if bootstrapped else [0, 0],
            [1.0, 0.5] if bootstrapped else [0, 0],
        ],
    )


def test_one_step_with_a_discount_per_objective():
    sink = VectorSink()
    acc = NStepAccumulator(1, np.array([1.0, 0.9]), 1, sink)
    for terminated in (False, True):
        acc.push(0, np.zeros(1), 0, np.ones(2), np.zeros(1), terminated, False)
    np.testing.assert_allclose([r[2] for r in sink.rows], [[1.0, 0.9], [0, 0]])
