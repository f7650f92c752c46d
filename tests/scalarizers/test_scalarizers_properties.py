"""Property tests (hypothesis) of the scalarizers' orderings and configs."""

from __future__ import annotations

import json

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from morl import scalarizers
from morl.scalarizers import Chebyshev, Lexicographic, Linear

QUICK = settings(max_examples=60, deadline=None)

dims = st.integers(1, 4)
# Small integers make ties (and so the tie rule) common; wide floats test the rest.
small_ints = st.integers(-3, 3).map(float)
wide_floats = st.floats(-1e6, 1e6, allow_nan=False, width=64)
entries = st.one_of(small_ints, wide_floats)


@st.composite
def action_values(draw, d=None):
    """q of shape [B, A, d] and its d."""
    d = draw(dims) if d is None else d
    batch, num_actions = draw(st.integers(1, 4)), draw(st.integers(1, 6))
    elements = draw(st.sampled_from([small_ints, entries]))
    q = draw(arrays(np.float64, (batch, num_actions, d), elements=elements))
    return q, d


@st.composite
def weights(draw, d):
    w = draw(arrays(np.float64, d, elements=st.sampled_from([0.0, 0.25, 0.5, 1.0, 2.0, 3.5])))
    if w.sum() == 0:
        w[draw(st.integers(0, d - 1))] = 1.0
    return w


@given(data=st.data())
@QUICK
def test_linear_best_is_the_argmax_of_q_dot_w(data):
    q, d = data.draw(action_values())
    w = data.draw(weights(d))
    expected = np.argmax(q @ w, axis=-1)  # numpy's argmax keeps the first of equal maxima
    np.testing.assert_array_equal(Linear(w).best(q), expected)


def _lexsort_best(rows: np.ndarray, keys_most_important_first: list[np.ndarray]) -> int:
    # np.lexsort sorts by its last key first and ascending; the greatest element comes last.
    # -index as the least important key puts, of equal elements, the lowest index last.
    sort_keys = [-np.arange(len(rows))] + keys_most_important_first[::-1]
    return int(np.lexsort(sort_keys)[-1])


@given(data=st.data())
@QUICK
def test_lexicographic_without_thresholds_is_numpy_lexsort_order(data):
    q, d = data.draw(action_values())
    order = data.draw(st.permutations(range(d)))
    best = Lexicographic(order).best(q)
    for b, rows in enumerate(q):
        assert best[b] == _lexsort_best(rows, [rows[:, i] for i in order])


def _met_prefix(row: np.ndarray, order, thresholds) -> int:
    """How many thresholds, in order, the action meets before it first misses one."""
    count = 0
    for objective in order[:-1]:
        if row[objective] < thresholds[objective]:
            break
        count += 1
    return count


@given(data=st.data())
@QUICK
def test_lexicographic_thresholds_decide_in_order(data):
    q, d = data.draw(action_values())
    order = data.draw(st.permutations(range(d)))
    thresholds = {i: data.draw(small_ints) for i in order[:-1]}
    best = Lexicographic(order, thresholds).best(q)
    for b, rows in enumerate(q):
        met = [_met_prefix(row, order, thresholds) for row in rows]
        # An action that meets every threshold beats any that misses one; otherwise the
        # longest run of met thresholds, in order, wins.
        assert met[best[b]] == max(met)
        if max(met) == d - 1:
            assert all(rows[best[b], i] >= t for i, t in thresholds.items())


@given(data=st.data())
@QUICK
def test_lexicographic_with_thresholds_is_lexsort_of_the_documented_keys(data):
    q, d = data.draw(action_values())
    order = data.draw(st.permutations(range(d)))
    thresholded = data.draw(st.lists(st.sampled_from(order[:-1]), unique=True)) if d > 1 else []
    thresholds = {i: data.draw(small_ints) for i in thresholded}
    best = Lexicographic(order, thresholds).best(q)
    for b, rows in enumerate(q):
        keys = [np.minimum(rows[:, i], thresholds.get(i, np.inf)) for i in order[:-1]]
        keys += [rows[:, order[-1]]] + [rows[:, i] for i in order[:-1] if i in thresholds]
        assert best[b] == _lexsort_best(rows, keys)


@given(data=st.data())
@QUICK
def test_chebyshev_is_monotone_below_a_utopian_reference(data):
    d = data.draw(dims)
    w = data.draw(weights(d))
    reference = data.draw(arrays(np.float64, d, elements=wide_floats))
    gap = data.draw(arrays(np.float64, d, elements=st.floats(0, 1e6)))
    v = reference - gap  # v <= z
    i = data.draw(st.integers(0, d - 1))
    improved = v.copy()
    improved[i] = v[i] + data.draw(st.floats(0, 1)) * gap[i]  # better, still <= z_i
    scalarizer = Chebyshev(w, reference)
    assert scalarizer.utility(improved) >= scalarizer.utility(v)


@st.composite
def any_scalarizer(draw):
    d = draw(dims)
    names = draw(st.none() | st.just([f"objective_{i}" for i in range(d)]))
    kind = draw(st.sampled_from(["linear", "chebyshev", "lexicographic", "preset"]))
    if kind == "preset":
        return scalarizers.get(draw(st.sampled_from(["gymnasium", "thesis"])))
    if kind == "linear":
        return Linear(draw(weights(d)), names)
    if kind == "chebyshev":
        reference = draw(arrays(np.float64, d, elements=wide_floats))
        return Chebyshev(draw(weights(d)), reference, names)
    order = draw(st.permutations(range(d)))
    keys = draw(st.lists(st.sampled_from(order[:-1]), unique=True)) if d > 1 else []
    thresholds = {k: draw(wide_floats) for k in keys}
    return Lexicographic(order, thresholds, names)


@given(scalarizer=any_scalarizer(), data=st.data())
@QUICK
def test_configs_round_trip_to_equal_scalarizers(scalarizer, data):
    config = json.loads(json.dumps(scalarizer.to_config()))
    rebuilt = scalarizers.from_config(config)
    assert rebuilt == scalarizer
    assert rebuilt.to_config() == scalarizer.to_config()
    q, _ = data.draw(action_values(scalarizer.num_objectives))
    np.testing.assert_array_equal(rebuilt.best(q), scalarizer.best(q))
    params = ";".join(f"{key}={json.dumps(value)}" for key, value in config["params"].items())
    spec = config["name"] + (f":{params}" if params else "")
    assert scalarizers.parse(spec) == scalarizer
