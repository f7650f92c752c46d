"""The DQN family's TD targets and replay priorities, one code for numpy and torch: against the
arithmetic written out by hand, and the two backends alike, over random layouts."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from morl.agents.dqn.td_targets import bootstrapped_targets, replay_priorities, select_actions

LAYOUTS = st.fixed_dictionaries(
    {
        "members": st.sampled_from([None, 1, 3]),  # None: one learner, no member axis
        "batch": st.integers(1, 6),
        "actions": st.integers(1, 4),
        "objectives": st.integers(1, 3),
        "vector": st.booleans(),
        "per_objective_discounts": st.booleans(),
        "seed": st.integers(0, 2**16),
    }
)


def arrays(layout):
    rng = np.random.default_rng(layout["seed"])
    lead = () if layout["members"] is None else (layout["members"],)
    b, a, d = layout["batch"], layout["actions"], layout["objectives"]
    q_shape = (*lead, b, a, d) if layout["vector"] else (*lead, b, a)
    discount_shape = (*lead, b, d) if layout["per_objective_discounts"] else (*lead, b)
    return {
        "next_q": rng.normal(size=q_shape).astype(np.float32),
        "selector": rng.normal(size=q_shape).astype(np.float32),
        "rewards": rng.normal(size=(*lead, b, d)).astype(np.float32),
        "discounts": (
            rng.uniform(size=discount_shape) * (rng.uniform(size=discount_shape) > 0.2)
        ).astype(np.float32),
        "weights": rng.uniform(size=d).astype(np.float32),
        "actions": rng.integers(0, a, size=(*lead, b)),
    }


def rows_of(array, lead):
    # The array with its leading (member and batch) axes as one.
    return array.reshape(-1, *array.shape[lead:])


@given(LAYOUTS)
@settings(max_examples=60, deadline=None)
def test_targets_are_the_hand_written_arithmetic_on_numpy_and_on_torch(layout):
    if not layout["vector"] and layout["per_objective_discounts"]:
        layout = {**layout, "per_objective_discounts": False}  # scalar targets have one discount
    x = arrays(layout)
    vector = layout["vector"]

    def choose(q):
        values = q.sum(-1) if vector else q
        return values.argmax(-1)

    weights = x["weights"]
    scalarize = None if vector else (lambda rewards: rewards @ weights)
    got = bootstrapped_targets(
        x["next_q"], x["selector"], x["rewards"], x["discounts"], choose, scalarize
    )
    # By hand, row by row.
    lead = x["actions"].ndim
    next_q, selector, rewards, discounts = (
        rows_of(x[n], lead) for n in ("next_q", "selector", "rewards", "discounts")
    )
    expected = []
    for row in range(len(next_q)):
        chosen = int(np.argmax(selector[row].sum(-1) if vector else selector[row]))
        value = next_q[row][chosen]
        if vector:  # one discount for every objective, or one each
            expected.append(rewards[row] + discounts[row] * value)
        else:
            expected.append(rewards[row] @ weights + discounts[row] * value)
    expected = np.reshape(expected, (len(next_q), -1))
    # A dot product's rounding depends on how the backend accumulates it: within float32's.
    np.testing.assert_allclose(got.reshape(len(next_q), -1), expected, rtol=1e-6, atol=1e-6)

    tensors = {k: torch.as_tensor(v) for k, v in x.items()}
    weights_t = tensors["weights"]
    got_torch = bootstrapped_targets(
        tensors["next_q"],
        tensors["selector"],
        tensors["rewards"],
        tensors["discounts"],
        choose,
        None if vector else (lambda rewards: rewards @ weights_t),
    )
    np.testing.assert_allclose(got_torch.numpy(), got, rtol=1e-6, atol=1e-6)


@given(LAYOUTS)
@settings(max_examples=40, deadline=None)
def test_select_actions_takes_each_rows_action_on_both_backends(layout):
    x = arrays(layout)
    q, actions = x["next_q"], x["actions"]
    got = select_actions(q, actions)
    rows = rows_of(q, actions.ndim)
    expected = np.stack([rows[i][a] for i, a in enumerate(actions.reshape(-1))])
    np.testing.assert_array_equal(got.reshape(expected.shape), expected)
    np.testing.assert_array_equal(
        select_actions(torch.as_tensor(q), torch.as_tensor(actions)).numpy(), got
    )


@pytest.mark.parametrize("metric", ["auto", "scalarized", "utility", "norm"])
@pytest.mark.parametrize("members", [None, 3])
def test_priorities_by_metric_on_both_backends(metric, members):
    rng = np.random.default_rng(7)
    lead = () if members is None else (members,)
    q_taken = rng.normal(size=(*lead, 5, 2)).astype(np.float32)
    targets = rng.normal(size=(*lead, 5, 2)).astype(np.float32)
    error = targets - q_taken
    weights = np.array([0.25, 0.75], dtype=np.float32)

    def utility(values):
        return values @ weights * 2.0  # any utility the backend gives

    got = replay_priorities(
        error, q_taken, targets, vector_mode=True, metric=metric, weights=weights, utility=utility
    )
    expected = {
        "auto": np.abs(error @ weights),
        "scalarized": np.abs(error @ weights),
        "utility": np.abs(utility(targets) - utility(q_taken)),
        "norm": np.sqrt((error**2).sum(-1)),
    }[metric]
    np.testing.assert_allclose(got, expected, rtol=1e-6)
    as_t = torch.as_tensor
    got_torch = replay_priorities(
        as_t(error),
        as_t(q_taken),
        as_t(targets),
        vector_mode=True,
        metric=metric,
        weights=as_t(weights),
        utility=lambda values: values @ as_t(weights) * 2.0,
    )
    np.testing.assert_allclose(got_torch.numpy(), got, rtol=1e-6)


def test_scalar_priorities_are_the_absolute_error_and_auto_without_weights_is_the_norm():
    error = np.array([[-1.5, 2.0], [0.5, -3.0]], dtype=np.float32)
    scalar = replay_priorities(
        error, error, error, vector_mode=False, metric="auto", weights=None, utility=None
    )
    np.testing.assert_array_equal(scalar, np.abs(error))
    norm = replay_priorities(
        error, error, error, vector_mode=True, metric="auto", weights=None, utility=None
    )
    np.testing.assert_allclose(norm, [2.5, np.sqrt(9.25)], rtol=1e-6)
