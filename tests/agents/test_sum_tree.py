import numpy as np
import pytest
from scipy.stats import chisquare

from morl.agents.sum_tree import SumTree, prefix_values


@pytest.mark.parametrize("capacity", [1, 2, 7, 16, 1000])
def test_totals_stay_right_under_updates(capacity):
    rng = np.random.default_rng(0)
    tree = SumTree(capacity)
    leaves = np.zeros(capacity)
    for _ in range(200):
        indices = rng.integers(0, capacity, size=rng.integers(1, 9))
        priorities = rng.random(indices.size) * 10
        tree.update(indices, priorities)
        # With duplicate indices the last write wins, as with numpy assignment.
        leaves[indices] = priorities
        assert tree.total == pytest.approx(leaves.sum(), rel=1e-12, abs=1e-12)
        np.testing.assert_allclose(tree.get(np.arange(capacity)), leaves)
    # Every internal node is the sum of its children.
    nodes = tree.nodes
    internal = np.arange(1, tree.offset)
    np.testing.assert_allclose(nodes[internal], nodes[2 * internal] + nodes[2 * internal + 1])


def test_find_maps_prefix_sums_to_leaves():
    tree = SumTree(5)
    tree.update(np.arange(5), np.array([1.0, 0.0, 2.0, 3.0, 0.5]))
    # Intervals: [0,1) -> 0, [1,3) -> 2, [3,6) -> 3, [6,6.5) -> 4; leaf 1 is empty.
    values = np.array([0.0, 0.99, 1.0, 2.99, 3.0, 5.99, 6.0, 6.49])
    np.testing.assert_array_equal(tree.find(values), [0, 0, 2, 2, 3, 3, 4, 4])
    # A value at or past the total never lands on an empty leaf (e.g. an unfilled slot).
    assert tree.find(np.array([6.5, 7.0])).tolist() == [4, 4]


def test_sampling_frequencies_match_priorities():
    rng = np.random.default_rng(12345)
    priorities = np.array([1.0, 2.0, 3.0, 4.0, 0.0, 10.0, 0.5, 7.5, 2.0, 5.0, 1.0])
    tree = SumTree(priorities.size)
    tree.update(np.arange(priorities.size), priorities)
    expected = priorities / priorities.sum()
    draws = 20_000

    # Independent draws (uniform prefix sums) follow the multinomial law exactly.
    iid = tree.find(rng.random(draws) * tree.total)
    counts = np.bincount(iid, minlength=priorities.size)
    assert counts[4] == 0
    nonzero = priorities > 0
    result = chisquare(counts[nonzero], expected[nonzero] * draws)
    assert result.pvalue > 0.001, result

    # Stratified batches, as replay samples them, have the same expected frequencies.
    stratified = np.concatenate([tree.sample(64, rng) for _ in range(draws // 64)])
    counts = np.bincount(stratified, minlength=priorities.size)
    assert counts[4] == 0
    result = chisquare(counts[nonzero], expected[nonzero] * stratified.size)
    assert result.pvalue > 0.001, result


def test_bad_input_is_rejected():
    tree = SumTree(4)
    with pytest.raises(IndexError):
        tree.update(np.array([4]), np.array([1.0]))
    with pytest.raises(ValueError, match="finite"):
        tree.update(np.array([0]), np.array([np.nan]))
    with pytest.raises(ValueError, match="all zero"):
        tree.sample(8, np.random.default_rng(0))


@pytest.mark.parametrize("capacity", [1, 5, 64, 1000])
def test_a_stack_of_trees_is_each_tree_on_its_own_bit_for_bit(capacity):
    rng = np.random.default_rng(capacity)
    count, batch = 4, 6
    stack = SumTree(capacity, trees=count)
    alone = [SumTree(capacity) for _ in range(count)]
    for _ in range(60):
        # A subset of the trees at a time, as a population with failed members steps.
        members = np.flatnonzero(rng.random(count) < 0.7)
        if members.size == 0:
            continue
        rows = members[:, None]
        indices = rng.integers(0, capacity, size=(members.size, batch))
        priorities = rng.random((members.size, batch)) * 10
        stack.update(indices, priorities, rows)
        for row, k in enumerate(members):
            alone[k].update(indices[row], priorities[row])
        totals = stack.totals(rows)
        values = np.stack(
            [
                prefix_values(float(t), batch, np.random.default_rng(k))
                for k, t in zip(members, totals[:, 0], strict=True)
            ]
        )
        found = stack.find(values, rows)
        for row, k in enumerate(members):
            assert totals[row, 0] == alone[k].total
            np.testing.assert_array_equal(found[row], alone[k].find(values[row]))
            np.testing.assert_array_equal(stack.get(found, rows)[row], alone[k].get(found[row]))
    leaves = np.arange(capacity)
    for k in range(count):
        row = np.array([[k]])
        np.testing.assert_array_equal(stack.get(leaves[None], row)[0], alone[k].get(leaves))
        # Every sum of tree k, level by level, as its own tree holds it.
        for level in range(stack.depth + 1):
            width = 1 << level
            own = alone[k].nodes[width : 2 * width]
            start = int(stack.roots[k]) * width
            np.testing.assert_array_equal(stack.nodes[start : start + width], own)


def test_a_row_of_a_stack_shares_its_memory():
    stack = SumTree(8, trees=3)
    row = stack.row(1)
    row.update(np.array([2, 5]), np.array([1.5, 2.5]))
    assert stack.totals().ravel().tolist() == [0.0, 4.0, 0.0]
    assert stack.row(1).get(np.array([2, 5, 0])).tolist() == [1.5, 2.5, 0.0]
    stack.update(np.array([[0], [0], [7]]), np.array([[1.0], [1.0], [3.0]]))
    assert row.total == 5.0
    assert (
        row.sample(4, np.random.default_rng(0)).tolist()
        == stack.row(1).sample(4, np.random.default_rng(0)).tolist()
    )
    with pytest.raises(ValueError, match="totals"):
        _ = stack.total
