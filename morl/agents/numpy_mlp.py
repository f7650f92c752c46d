"""The Q-network's training step in numpy, on memory shared with the torch module.

For a 64-64-32 MLP on a batch of 64, torch spends most of a gradient step in per-operator
dispatch and autograd bookkeeping; the same arithmetic in numpy takes a fraction of the time on
a CPU. ``FlatParameters`` moves a module's parameters into one flat float32 array (the torch
parameters become views of it, so checkpoints, ``state_dict`` and torch forwards keep working),
``QNetworkMath`` runs the forward and backward pass of ``QNetwork`` by hand (of one network, or
of a population's K stacked ones with the same code), and ``NumpyAdam``
is torch's Adam (same formulas, same state layout) on the flat arrays.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
from torch import nn

from morl.agents.networks import QNetwork


def leaky_relu_grad(grad_h: np.ndarray, z: np.ndarray, slope: float) -> np.ndarray:
    """d loss / d z of ``h = leaky_relu(z)``: ``grad_h`` where z > 0, else ``slope * grad_h``.

    The same values as ``np.where(z > 0, grad_h, slope * grad_h)``, bit for bit, through
    torch's kernel on zero-copy views: numpy's ``where`` branches on every element, and with
    ReLU's half-random mask it was the slowest step of the whole backward pass (measured 16x
    slower for a [8, 64, 64] block).
    """
    grad = torch.ops.aten.leaky_relu_backward(
        torch.from_numpy(np.ascontiguousarray(grad_h)),
        torch.from_numpy(np.ascontiguousarray(z)),
        float(slope),
        False,
    )
    return grad.numpy()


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


class QNetworkMath:
    """Forward and backward of a ``QNetwork`` by hand, on parameter arrays shared with it.

    One code for one network and for a population's K networks of one layout: ``parameters``
    is a ``FlatParameters`` (each array in its parameter's shape) or a population's
    ``StackedParameters`` (each with a leading member axis, ``[K, *shape]``), and the
    observations, Q-values and gradients then carry the same leading axes: ``[B, obs]`` and
    ``[B, A(, d)]`` alone, ``[K, B, obs]`` and ``[K, B, A(, d)]`` stacked. Every operation
    broadcasts over those axes or is a batched matmul, so a member of a population takes its
    solo run's arithmetic on its own slice, bit for bit.
    """

    def __init__(self, network: QNetwork, parameters: Any) -> None:
        self.network = network
        self.flat = parameters
        views = iter(parameters.views())
        # Parameter order is the module's: trunk linears, head, value head (weight, bias each).
        self.trunk = []
        for module in network.trunk:
            if isinstance(module, nn.Linear):
                (w, gw), (b, gb) = next(views), next(views)
                self.trunk.append((w, b, gw, gb))
        (w, gw), (b, gb) = next(views), next(views)
        self.head = (w, b, gw, gb)
        self.value_head = None
        if network.value_head is not None:
            (w, gw), (b, gb) = next(views), next(views)
            self.value_head = (w, b, gw, gb)
        self.slope = np.float32(network.leaky_relu_slope)
        self.num_actions = network.num_actions
        self.m = network.values_per_action
        self.vector = network.reward_dim is not None
        # The forward pass's operands, as views made once (they alias the parameters, so
        # every update shows through): each weight transposed, each bias with a row axis.
        self._forward_layers = [(w.swapaxes(-1, -2), b[..., None, :]) for w, b, _, _ in self.trunk]
        self._forward_head = self._operands(self.head)
        self._forward_value = self._operands(self.value_head) if self.value_head else None

    @staticmethod
    def _operands(layer: tuple) -> tuple[np.ndarray, np.ndarray]:
        return layer[0].swapaxes(-1, -2), layer[1][..., None, :]

    def forward(self, obs: np.ndarray, cache: list | None = None) -> np.ndarray:
        """Q-values [..., B, A] (scalar) or [..., B, A, d] (vector); fills ``cache`` for
        ``backward``."""
        h = obs
        for w_t, b in self._forward_layers:
            z = h @ w_t
            z += b
            if cache is not None:
                cache.append((h, z))
            h = np.maximum(z, self.slope * z)
        features = h
        if cache is not None:
            cache.append(features)
        w_t, b = self._forward_head
        out = features @ w_t
        out += b
        out = out.reshape(*features.shape[:-1], self.num_actions, self.m)
        if self._forward_value is not None:
            vw_t, vb = self._forward_value
            value = features @ vw_t + vb
            out = value[..., None, :] + out - out.mean(axis=-2, keepdims=True)
        return out if self.vector else out[..., 0]

    def backward(self, cache: list, grad_q: np.ndarray) -> None:
        """Write d loss / d parameters into the gradient arrays, given d loss / d Q
        [..., B, A(, d)]."""
        features = cache[-1]
        lead = features.shape[:-1]  # [..., B]
        grad_q = grad_q.reshape(*lead, self.num_actions, self.m)
        grad_features = None
        if self.value_head is not None:
            vw, _, gvw, gvb = self.value_head
            grad_value = grad_q.sum(axis=-2)
            np.matmul(grad_value.swapaxes(-1, -2), features, out=gvw)
            gvb[...] = grad_value.sum(axis=-2)
            grad_features = grad_value @ vw
            grad_q = grad_q - grad_q.mean(axis=-2, keepdims=True)
        grad_out = grad_q.reshape(*lead, -1)
        w, _, gw, gb = self.head
        np.matmul(grad_out.swapaxes(-1, -2), features, out=gw)
        gb[...] = grad_out.sum(axis=-2)
        grad_h = grad_out @ w
        if grad_features is not None:
            grad_h += grad_features
        for i in range(len(self.trunk) - 1, -1, -1):
            w, _, gw, gb = self.trunk[i]
            h_in, z = cache[i]
            grad_z = leaky_relu_grad(grad_h, z, self.slope)
            np.matmul(grad_z.swapaxes(-1, -2), h_in, out=gw)
            gb[...] = grad_z.sum(axis=-2)
            if i > 0:
                grad_h = grad_z @ w


class NumpyAdam:
    """torch.optim.Adam (L2 weight decay as torch adds it to the gradient, no amsgrad) on flat
    arrays, with torch's state layout."""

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
