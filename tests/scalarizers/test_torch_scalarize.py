"""The torch versions of utility and best agree with the numpy scalarizers."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from morl import scalarizers
from morl import torch_scalarize as ts
from morl.scalarizers import Chebyshev, Lexicographic, Linear, NoUtilityError, Scalarizer

# Dyadic weights (multiples of 1/4) on small integers keep every sum exact in float32 and
# float64, so exact ties stay exact in both libraries and the tie rule itself is compared.
BUILTINS = [
    Linear([1.0, 0.25, 2.0]),
    scalarizers.get("gymnasium"),
    scalarizers.get("thesis"),
    Chebyshev([1.0, 0.5, 2.0], reference=[3.0, 3.0, 3.0]),
    Chebyshev([0.25, 1.0], reference=[0.0, -1.0]),
    Chebyshev([1.0, 0.5, 2.0], reference=[3.0, 3.0, 3.0], augmentation=0.25),
    Lexicographic([2, 0, 1]),
    Lexicographic([1, 0, 3, 2], thresholds={1: 1.0, 3: 0.0}),
    Lexicographic([0, 1], thresholds={0: -1.0}),
    Lexicographic([1, 0, 3, 2], thresholds={1: 1.0}, slack={1: 1.0, 0: 0.5}),
    Lexicographic([2, 0, 1], slack={2: 2.0}),
]


def _random_q(rng: np.random.Generator, scalarizer: Scalarizer, tied: bool) -> np.ndarray:
    shape = (*rng.integers(1, 4, size=rng.integers(0, 3)), rng.integers(1, 7))
    shape = (*shape, scalarizer.num_objectives)
    if tied:
        return rng.integers(-2, 3, size=shape).astype(np.float64)
    return rng.normal(scale=10.0, size=shape)


@pytest.mark.parametrize("scalarizer", BUILTINS, ids=repr)
@pytest.mark.parametrize("dtype", [torch.float64, torch.float32])
def test_best_agrees_with_numpy_on_random_inputs_with_ties(scalarizer, dtype):
    rng = np.random.default_rng(0)
    ties_seen = 0
    for trial in range(60):
        tied = trial % 2 == 0
        q = _random_q(rng, scalarizer, tied)
        if dtype == torch.float32:
            q = q.astype(np.float32).astype(np.float64)  # same values in both libraries
            if not tied and scalarizer.has_utility:
                continue  # float32 rounding may reorder near-ties of a weighted sum
        expected = np.asarray(scalarizer.best(q))
        got = ts.best(scalarizer, torch.as_tensor(q, dtype=dtype))
        assert got.dtype == torch.int64 and tuple(got.shape) == q.shape[:-2]
        np.testing.assert_array_equal(got.numpy(), expected)
        if tied:
            same_rows = (q[..., :, None, :] == q[..., None, :, :]).all(-1).sum()
            ties_seen += int(same_rows > np.prod(q.shape[:-1]))  # more than the diagonal
    assert ties_seen > 0  # the tie rule was exercised


@pytest.mark.parametrize("scalarizer", [s for s in BUILTINS if not s.has_utility], ids=repr)
def test_lexicographic_best_with_accrued_reward_agrees_with_numpy(scalarizer):
    rng = np.random.default_rng(2)
    for trial in range(40):
        q = _random_q(rng, scalarizer, tied=trial % 2 == 0)
        accrued = rng.integers(-2, 3, size=(*q.shape[:-2], scalarizer.num_objectives))
        expected = np.asarray(scalarizer.best(q, accrued=accrued.astype(np.float64)))
        got = ts.best(scalarizer, torch.as_tensor(q), accrued=torch.as_tensor(accrued))
        np.testing.assert_array_equal(got.numpy(), expected)
    with pytest.raises(ValueError, match="accrued is taken by lexicographic orderings only"):
        ts.best(Linear([1.0, 1.0]), torch.zeros(3, 2), accrued=torch.zeros(2))


@pytest.mark.parametrize("scalarizer", [s for s in BUILTINS if s.has_utility], ids=repr)
def test_utility_agrees_with_numpy(scalarizer):
    rng = np.random.default_rng(1)
    for _ in range(20):
        v = rng.normal(scale=10.0, size=(*rng.integers(1, 4, size=2), scalarizer.num_objectives))
        got = ts.utility(scalarizer, torch.as_tensor(v))
        assert got.dtype == torch.float64 and tuple(got.shape) == v.shape[:-1]
        np.testing.assert_allclose(got.numpy(), scalarizer.utility(v), rtol=1e-12, atol=1e-12)
    single = ts.utility(scalarizer, torch.ones(scalarizer.num_objectives))
    assert single.shape == () and float(single) == pytest.approx(
        scalarizer.utility(np.ones(scalarizer.num_objectives))
    )


def test_nan_ranks_lowest_as_in_numpy():
    q = torch.tensor([[[float("nan"), 0.0], [-1e30, 0.0]], [[0.0, 0.0], [float("nan"), 5.0]]])
    for scalarizer in (Linear([1, 0]), Chebyshev([1, 1], [0, 0]), Lexicographic([0, 1])):
        np.testing.assert_array_equal(
            ts.best(scalarizer, q).numpy(), scalarizer.best(q.numpy().astype(np.float64))
        )
        assert ts.best(scalarizer, q).tolist() == [1, 0]


def test_utility_is_differentiable_and_best_is_not_tracked():
    v = torch.tensor([[1.0, 2.0, 3.0, 4.0]], requires_grad=True)
    ts.utility(scalarizers.get("thesis"), v).sum().backward()
    assert v.grad.tolist() == [[5.0, 50.0, 1.0, 1.0]]
    q = torch.zeros((2, 3, 4), requires_grad=True)
    assert not ts.best(scalarizers.get("thesis"), q).requires_grad


def test_integer_tensors_are_accepted():
    q = torch.tensor([[[1, 2], [2, 1]]])
    assert ts.best(Linear([1, 2]), q).tolist() == [0]
    assert ts.utility(Linear([1, 2]), q).dtype == torch.get_default_dtype()


def test_errors():
    with pytest.raises(NoUtilityError, match="no utility.*best"):
        ts.utility(Lexicographic([0, 1]), torch.zeros(2))
    with pytest.raises(ValueError, match=r"q has shape \(3,\).*\[\.\.\., A, 3\]"):
        ts.best(Linear([1, 1, 1]), torch.zeros(3))
    with pytest.raises(ValueError, match=r"v has shape \(2, 2\).*length 3"):
        ts.utility(Linear([1, 1, 1]), torch.zeros(2, 2))
    with pytest.raises(TypeError, match="Scalarizer"):
        ts.best({"name": "thesis"}, torch.zeros(1, 4))


class _WorstObjective(Scalarizer):
    """A plugin-style scalarizer with a numpy utility only: ``u(v) = min_i v_i``."""

    name = "worst_objective"

    def utility(self, v):
        return np.min(self.as_values(v), axis=-1)[()]

    def params(self):
        return {"num_objectives": self.num_objectives}


def test_plugin_scalarizers_fall_back_to_numpy():
    worst = _WorstObjective(3)
    q = np.random.default_rng(2).integers(-2, 3, size=(5, 4, 3)).astype(np.float64)
    np.testing.assert_array_equal(ts.best(worst, torch.as_tensor(q)).numpy(), worst.best(q))
    np.testing.assert_array_equal(ts.utility(worst, torch.as_tensor(q)).numpy(), worst.utility(q))
