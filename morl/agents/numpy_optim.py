"""Optimisers and flat parameters in numpy, on memory shared with torch modules: what every
family's hand-written step shares.

``FlatParameters`` moves a module's parameters into one flat float32 array (the torch
parameters become views of it, so checkpoints, ``state_dict`` and torch forwards keep working);
``NumpyAdam`` and ``NumpyRMSprop`` are torch's Adam and RMSprop (same formulas, same state
layout) on such arrays. For the small networks of this library torch spends most of a gradient
step in per-operator dispatch and autograd bookkeeping; the same arithmetic in numpy takes a
fraction of the time on a CPU.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
from torch import nn


class FlatParameters:
    """A module's parameters as views of one contiguous float32 array (``values``)."""

    def __init__(self, module: nn.Module) -> None:
        params = list(module.parameters())
        if any(p.device.type != "cpu" or p.dtype != torch.float32 for p in params):
            raise ValueError("FlatParameters needs float32 parameters on the CPU")
        total = sum(p.numel() for p in params)
        self.values = np.zeros(total, dtype=np.float32)
        self.grads = np.zeros(total, dtype=np.float32)
        self.value_views: list[np.ndarray] = []
        self.grad_views: list[np.ndarray] = []
        offset = 0
        with torch.no_grad():
            for p in params:
                n = p.numel()
                view = self.values[offset : offset + n].reshape(tuple(p.shape))
                view[...] = p.detach().numpy()
                p.data = torch.from_numpy(view)
                self.value_views.append(view)
                self.grad_views.append(self.grads[offset : offset + n].reshape(tuple(p.shape)))
                offset += n

    def views(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """Each parameter's (values, gradient) arrays, in the module's order."""
        return list(zip(self.value_views, self.grad_views, strict=True))

    def use_row(self, stacked: Any, row: int) -> None:
        """Keep these parameters and their gradients in row ``row`` of a population's
        ``StackedParameters`` (whose rows the module's torch parameters already view), so that
        the member's own code and the population's read and write one copy."""
        indices = range(len(stacked.shapes))
        self.values, self.grads = stacked.values[row], stacked.grads[row]
        self.value_views = [stacked.row_view(stacked.values, row, i) for i in indices]
        self.grad_views = [stacked.row_view(stacked.grads, row, i) for i in indices]


class NumpyAdam:
    """torch.optim.Adam (L2 weight decay as torch adds it to the gradient, no amsgrad) on flat
    arrays, with torch's state layout."""

    moments = ("exp_avg", "exp_avg_sq")  # per-element state, shaped like the parameters

    def __init__(
        self,
        flat: FlatParameters,
        lr: float,
        betas=(0.9, 0.999),
        eps: float = 1e-8,
        weight_decay: float = 0.0,
    ):
        self.flat = flat
        self.lr = float(lr)
        self.weight_decay = float(weight_decay)
        self.beta1, self.beta2 = (float(b) for b in betas)
        self.eps = float(eps)
        self.step_count = 0
        self.exp_avg = np.zeros_like(flat.values)
        self.exp_avg_sq = np.zeros_like(flat.values)
        self._scratch = np.zeros_like(flat.values)

    def clip_grad_norm(self, max_norm: float) -> float:
        """Scale the gradient to a global L2 norm of at most ``max_norm`` (torch's rule)."""
        grads = self.flat.grads
        norm = float(np.sqrt(np.dot(grads, grads)))
        coefficient = max_norm / (norm + 1e-6)
        if coefficient < 1.0:
            grads *= np.float32(coefficient)
        return norm

    def step(self) -> None:
        self.step_count += 1
        g = self.flat.grads
        if self.weight_decay:
            g += np.float32(self.weight_decay) * self.flat.values
        adam_update(self, self.flat.values, g)

    def torch_group(self) -> dict[str, Any]:
        """The settings of torch.optim.Adam's parameter group that this optimiser is."""
        return {
            "lr": self.lr,
            "betas": (self.beta1, self.beta2),
            "eps": self.eps,
            "weight_decay": self.weight_decay,
            "amsgrad": False,
            "maximize": False,
            "foreach": None,
            "capturable": False,
            "differentiable": False,
            "fused": None,
            "decoupled_weight_decay": False,
        }

    def state_dict(self) -> dict[str, Any]:
        """In torch.optim.Adam's format, so checkpoints load into either implementation."""
        moments = {"exp_avg": self.exp_avg, "exp_avg_sq": self.exp_avg_sq}
        return _torch_layout(self.flat, self.step_count, moments, self.torch_group())

    def load_state_dict(self, state_dict: dict[str, Any]) -> None:
        moments = {"exp_avg": self.exp_avg, "exp_avg_sq": self.exp_avg_sq}
        self.step_count = _load_torch_layout(self.flat, state_dict, moments)


def linearly_decayed(rate: float, steps: int, total_steps: int) -> float:
    """``rate`` decayed linearly to 0 over a run of ``total_steps`` steps, ``steps`` taken: from
    the steps alone, so that a resumed run carries on where it stopped."""
    return rate * max(0.0, 1.0 - steps / max(1, total_steps))


def set_learning_rate(optimizer: Any, rate: float) -> None:
    """Set the learning rate of a torch optimizer (every parameter group) or of a numpy one
    (``NumpyAdam``, ``NumpyRMSprop``)."""
    if isinstance(optimizer, torch.optim.Optimizer):
        for group in optimizer.param_groups:
            group["lr"] = rate
    else:
        optimizer.lr = rate


def adam_update(optimizer: Any, values: np.ndarray, grads: np.ndarray) -> None:
    """One step of torch.optim.Adam's arithmetic, in place on ``values`` of any shape, with
    ``optimizer``'s moments (``exp_avg``, ``exp_avg_sq``, ``_scratch``, shaped like ``values``),
    betas, eps, learning rate and its already advanced ``step_count``."""
    m, v, scratch = optimizer.exp_avg, optimizer.exp_avg_sq, optimizer._scratch
    m += (grads - m) * np.float32(1.0 - optimizer.beta1)
    v *= np.float32(optimizer.beta2)
    np.multiply(grads, grads, out=scratch)
    scratch *= np.float32(1.0 - optimizer.beta2)
    v += scratch
    bias_correction1 = 1.0 - optimizer.beta1**optimizer.step_count
    bias_correction2_sqrt = np.sqrt(1.0 - optimizer.beta2**optimizer.step_count)
    np.sqrt(v, out=scratch)
    scratch /= np.float32(bias_correction2_sqrt)
    scratch += np.float32(optimizer.eps)
    np.divide(m, scratch, out=scratch)
    scratch *= np.float32(optimizer.lr / bias_correction1)
    values -= scratch


def _torch_layout(
    flat: FlatParameters, step: int, moments: dict[str, np.ndarray], group: dict[str, Any]
) -> dict[str, Any]:
    """A torch optimiser's state dict for per-element ``moments`` over ``flat``'s parameters."""
    state = {}
    offset = 0
    for index, view in enumerate(flat.value_views):
        n = view.size
        entry: dict[str, Any] = {"step": torch.tensor(float(step))}
        for name, values in moments.items():
            entry[name] = torch.from_numpy(values[offset : offset + n].reshape(view.shape).copy())
        state[index] = entry
        offset += n
    return {"state": state, "param_groups": [{**group, "params": list(range(len(state)))}]}


def _load_torch_layout(
    flat: FlatParameters, state_dict: dict[str, Any], moments: dict[str, np.ndarray]
) -> int:
    """Fill ``moments`` from a torch optimiser's state dict; returns its step count."""
    state = state_dict["state"]
    offset = 0
    steps = set()
    for index, view in enumerate(flat.value_views):
        n = view.size
        entry = state.get(index)
        for name, values in moments.items():
            if entry is None:
                values[offset : offset + n] = 0.0
            else:
                values[offset : offset + n] = entry[name].detach().cpu().reshape(-1).numpy()
        steps.add(0 if entry is None else int(float(entry["step"])))
        offset += n
    if len(steps) != 1:
        raise ValueError(f"optimiser state has different step counts per parameter: {steps}")
    return steps.pop()


class NumpyRMSprop:
    """torch.optim.RMSprop (no momentum, not centred, no weight decay) on flat arrays, with
    torch's state layout; ``clip_grad_norm`` as NumpyAdam's."""

    clip_grad_norm = NumpyAdam.clip_grad_norm
    moments = ("square_avg",)  # per-element state, shaped like the parameters

    def __init__(self, flat: FlatParameters, lr: float, alpha: float = 0.99, eps: float = 1e-8):
        self.flat = flat
        self.lr = float(lr)
        self.alpha = float(alpha)
        self.eps = float(eps)
        self.step_count = 0
        self.square_avg = np.zeros_like(flat.values)
        self._scratch = np.zeros_like(flat.values)

    def step(self) -> None:
        self.step_count += 1
        g, v, scratch = self.flat.grads, self.square_avg, self._scratch
        v *= np.float32(self.alpha)
        np.multiply(g, g, out=scratch)
        scratch *= np.float32(1.0 - self.alpha)
        v += scratch
        np.sqrt(v, out=scratch)
        scratch += np.float32(self.eps)
        np.divide(g, scratch, out=scratch)
        scratch *= np.float32(self.lr)
        self.flat.values -= scratch

    def state_dict(self) -> dict[str, Any]:
        """In torch.optim.RMSprop's format, so checkpoints load into either implementation."""
        group = {
            "lr": self.lr,
            "alpha": self.alpha,
            "eps": self.eps,
            "weight_decay": 0,
            "momentum": 0,
            "centered": False,
            "capturable": False,
            "foreach": None,
            "maximize": False,
            "differentiable": False,
        }
        return _torch_layout(self.flat, self.step_count, {"square_avg": self.square_avg}, group)

    def load_state_dict(self, state_dict: dict[str, Any]) -> None:
        moments = {"square_avg": self.square_avg}
        self.step_count = _load_torch_layout(self.flat, state_dict, moments)
