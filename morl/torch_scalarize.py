"""Scalarizer ``utility`` and ``best`` on torch tensors, for learners in vector mode.

They follow ``morl.scalarizers`` exactly: the same formulas, the same action ordering, ties to the
lowest index and NaN ranked below every number. They compute in the dtype and on the device of the
input tensor (integer tensors in torch's default float dtype); the numpy versions compute in
float64 where weights are involved, so on float32 inputs the two can differ on near-ties.

Built-ins run natively in torch. A plugin scalarizer may add ``torch_utility(v)`` and/or
``torch_best(q)`` methods taking and returning tensors; without them its numpy methods are used
through a copy to the CPU, which is correct but slow.
"""

from __future__ import annotations

import weakref
from typing import Any

import numpy as np
import torch

from morl.scalarizers import Chebyshev, Lexicographic, Linear, NoUtilityError, Scalarizer

__all__ = ["best", "utility"]

# Weights and reference points as tensors, per (device, dtype), so the hot path allocates nothing.
_CONSTANTS: weakref.WeakKeyDictionary[Scalarizer, dict[tuple[Any, ...], torch.Tensor]] = (
    weakref.WeakKeyDictionary()
)


def _constant(
    scalarizer: Scalarizer, label: str, array: np.ndarray, like: torch.Tensor
) -> torch.Tensor:
    per_scalarizer = _CONSTANTS.setdefault(scalarizer, {})
    key = (label, like.device, like.dtype)
    tensor = per_scalarizer.get(key)
    if tensor is None:
        # A writable copy: the scalarizer keeps its arrays read-only, which torch warns about.
        tensor = torch.as_tensor(
            np.array(array, dtype=np.float64), dtype=like.dtype, device=like.device
        )
        per_scalarizer[key] = tensor
    return tensor


def _as_tensor(scalarizer: Scalarizer, x: Any, *, actions: bool) -> torch.Tensor:
    if not isinstance(scalarizer, Scalarizer):
        raise TypeError(
            f"scalarizer must be a morl.scalarizers.Scalarizer, got {type(scalarizer).__name__}"
        )
    tensor = torch.as_tensor(x)
    if not (tensor.is_floating_point()):
        tensor = tensor.to(torch.get_default_dtype())
    d = scalarizer.num_objectives
    if actions:
        if tensor.ndim < 2 or tensor.shape[-1] != d or tensor.shape[-2] < 1:
            raise ValueError(
                f"q has shape {tuple(tensor.shape)}; scalarizer {scalarizer.name!r} expects "
                f"[..., A, {d}] with at least one action"
            )
    elif tensor.ndim < 1 or tensor.shape[-1] != d:
        raise ValueError(
            f"v has shape {tuple(tensor.shape)}; scalarizer {scalarizer.name!r} expects the last "
            f"axis to have length {d}"
        )
    return tensor


def _native_utility(scalarizer: Scalarizer, v: torch.Tensor) -> torch.Tensor | None:
    kind = type(scalarizer)
    if kind is Linear:
        return v @ _constant(scalarizer, "weights", scalarizer.weights, v)
    if kind is Chebyshev:
        weights = _constant(scalarizer, "weights", scalarizer.chebyshev_weights, v)
        reference = _constant(scalarizer, "reference", scalarizer.reference, v)
        distances = weights * (v - reference).abs()
        worst = distances.amax(dim=-1)
        if scalarizer.augmentation:
            worst = worst + scalarizer.augmentation * distances.sum(dim=-1)
        return -worst
    hook = getattr(scalarizer, "torch_utility", None)
    return hook(v) if hook is not None else None


def utility(scalarizer: Scalarizer, v: torch.Tensor) -> torch.Tensor:
    """``scalarizer``'s utility ``u(v)`` of ``v[..., d]`` as a tensor ``[...]`` (differentiable).

    Linear: ``u(v) = v @ w``; Chebyshev: ``u(v) = -(max_i d_i + rho * sum_i d_i)`` with
    ``d_i = w_i * |v_i - z_i|``.

    Raises:
        NoUtilityError: the scalarizer only ranks actions (lexicographic); use ``best``.
    """
    values = _as_tensor(scalarizer, v, actions=False)
    native = _native_utility(scalarizer, values)
    if native is not None:
        return native
    if not scalarizer.has_utility:
        raise NoUtilityError(
            f"scalarizer {scalarizer.name!r} ranks actions but has no utility; use "
            "morl.torch_scalarize.best(scalarizer, q) instead"
        )
    result = np.asarray(scalarizer.utility(values.detach().cpu().numpy()))
    return torch.as_tensor(result, dtype=values.dtype, device=values.device)


def _argmax_lowest(scores: torch.Tensor) -> torch.Tensor:
    # torch.argmax returns the first maximal index; NaN is made the lowest score first.
    return torch.where(scores.isnan(), float("-inf"), scores).argmax(dim=-1)


def _lexicographic_best(
    scalarizer: Lexicographic, q: torch.Tensor, accrued: torch.Tensor | None
) -> torch.Tensor:
    alive = torch.ones(q.shape[:-1], dtype=torch.bool, device=q.device)
    for objective, threshold, slack in scalarizer.comparison_keys:
        key = q[..., objective]
        if threshold is not None:
            if accrued is not None:
                key = key + accrued[..., objective].unsqueeze(-1)
            key = key.clamp(max=threshold)
        key = torch.where(alive & ~key.isnan(), key, float("-inf"))
        alive &= key >= key.amax(dim=-1, keepdim=True) - slack
    return alive.to(torch.uint8).argmax(dim=-1)


def best(
    scalarizer: Scalarizer, q: torch.Tensor, accrued: torch.Tensor | None = None
) -> torch.Tensor:
    """``scalarizer``'s greedy action for ``q[..., A, d]``: a LongTensor ``[...]`` on q's device.

    For utility scalarizers ``argmax_a u(q[..., a, :])``; for lexicographic the rule of
    ``morl.scalarizers.Lexicographic`` (thresholds, slack, and ``accrued[..., d]``, the reward
    already collected, which only a lexicographic ordering takes). Ties go to the lowest
    index, NaN ranks lowest.
    """
    values = _as_tensor(scalarizer, q, actions=True)
    with torch.no_grad():
        if type(scalarizer) is Lexicographic:
            if accrued is not None:
                accrued = _as_tensor(scalarizer, accrued, actions=False).to(values)
            return _lexicographic_best(scalarizer, values, accrued)
        if accrued is not None:
            raise ValueError(
                f"accrued is taken by lexicographic orderings only, not by {scalarizer.name!r}"
            )
        hook = getattr(scalarizer, "torch_best", None)
        if hook is not None:
            return hook(values)
        if scalarizer.has_utility:
            native = _native_utility(scalarizer, values)
            if native is not None:
                return _argmax_lowest(native)
        result = np.asarray(scalarizer.best(values.detach().cpu().numpy()), dtype=np.int64)
        return torch.as_tensor(result, device=values.device)
