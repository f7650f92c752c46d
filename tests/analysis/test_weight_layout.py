"""The equally spaced weights: their layout on the simplex, and the on-disk cache that keeps
a computed layout for the next process, never using a damaged one."""

from __future__ import annotations

import numpy as np
import pytest

from morl import weight_layout
from morl.weight_layout import equally_spaced_weights, layout_file


@pytest.fixture
def cache(tmp_path, monkeypatch):
    """An empty cache folder of this test's own, and no layout remembered in the process."""
    monkeypatch.setenv(weight_layout.CACHE_DIR_VARIABLE, str(tmp_path / "cache"))
    weight_layout._energy_directions.cache_clear()
    yield tmp_path / "cache"
    weight_layout._energy_directions.cache_clear()


def test_equally_spaced_weights_cover_the_simplex(cache):
    for d, count in ((2, 3), (3, 10), (4, 20)):
        weights = equally_spaced_weights(d, count)
        assert weights.shape == (count, d)
        np.testing.assert_allclose(weights.sum(axis=1), 1.0)
        assert (weights >= 0).all()
        assert len(np.unique(weights.round(6), axis=0)) == count
    np.testing.assert_allclose(
        equally_spaced_weights(2, 3), [[0, 1], [0.5, 0.5], [1, 0]], atol=0.01
    )
    np.testing.assert_array_equal(equally_spaced_weights(3, 7), equally_spaced_weights(3, 7))


def test_a_computed_layout_is_kept_and_read_back_by_the_next_process(cache):
    computed = equally_spaced_weights(3, 6)
    path = layout_file(3, 6)
    assert path.parent.parent == cache and path.exists()
    assert "pymoo" in path.name and "seed42" in path.name
    np.testing.assert_array_equal(np.load(path), computed)
    # A later process: nothing in memory, so the layout comes from the file.
    weight_layout._energy_directions.cache_clear()
    marked = computed.copy()
    marked[[0, 1]] = marked[[1, 0]]  # a valid layout, told apart from a recomputed one
    np.save(path, marked)
    np.testing.assert_array_equal(equally_spaced_weights(3, 6), marked)


@pytest.mark.parametrize(
    "damage",
    [
        "truncated",
        "not an array",
        "wrong shape",
        "a NaN",
        "rows off the simplex",
        "an object array",
    ],
)
def test_a_damaged_cache_file_is_recomputed_and_replaced_not_used(cache, damage):
    fresh = equally_spaced_weights(2, 4)
    path = layout_file(2, 4)
    weight_layout._energy_directions.cache_clear()
    if damage == "truncated":
        path.write_bytes(path.read_bytes()[:60])
    elif damage == "not an array":
        path.write_text("weights: [0.5, 0.5]\n")
    elif damage == "wrong shape":
        np.save(path, np.full((3, 2), 0.5))
    elif damage == "a NaN":
        broken = fresh.copy()
        broken[1, 0] = np.nan
        np.save(path, broken)
    elif damage == "rows off the simplex":
        np.save(path, fresh * 1.01)
    else:
        np.save(path, np.array([{"w": 1}] * 4, dtype=object), allow_pickle=True)
    np.testing.assert_array_equal(equally_spaced_weights(2, 4), fresh)
    np.testing.assert_array_equal(np.load(path), fresh)


def test_a_cache_that_cannot_be_written_costs_only_the_compute(cache):
    cache.write_text("a file where the cache folder should be\n")  # no folder can go there
    weights = equally_spaced_weights(2, 4)
    np.testing.assert_allclose(weights.sum(axis=1), 1.0)
    assert weights.shape == (4, 2)
    assert cache.read_text() == "a file where the cache folder should be\n"
