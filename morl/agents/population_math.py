"""K Q-networks of one layout as stacked arrays, stepped together: the kernels of population
training.

K members of a weight sweep share the architecture and every hyperparameter, so their
parameters stack into one [K, P] float32 array. ``StackedParameters`` makes each member's torch
parameters views of its row (so each member's ``state_dict`` and checkpoint are a solo run's);
``StackedQNetworkMath`` runs the forward and backward pass of all K ``QNetwork``s with batched
matmuls, and ``StackedAdam`` is ``NumpyAdam`` on the [K, P] arrays. With K = 1 every result is
bit-identical to the solo kernels of ``morl.agents.numpy_mlp`` (a test holds them to it); a
member of a larger population gets the same arithmetic on its own slice.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

from morl.agents.networks import QNetwork
from morl.agents.numpy_mlp import _torch_layout, adam_update, leaky_relu_grad


def _layout(module: torch.nn.Module) -> list[tuple[str, tuple[int, ...]]]:
    return [(name, tuple(p.shape)) for name, p in module.named_parameters()]


class StackedParameters:
    """The parameters of K modules of one layout as rows of ``values`` [K, P] (and ``grads``).

    Each member's torch parameters become views of its row; ``stacked(i)`` is parameter i of
    every member, [K, *shape], a view of the same memory.
    """

    def __init__(self, modules: list[torch.nn.Module]) -> None:
        if not modules:
            raise ValueError("a population needs at least one member")
        layout = _layout(modules[0])
        for index, module in enumerate(modules[1:], start=1):
            if _layout(module) != layout:
                raise ValueError(
                    f"population member {index} has another network layout than member 0: "
                    "members share the architecture"
                )
        sizes = [int(np.prod(shape)) for _, shape in layout]
        self.members = len(modules)
        self.shapes = [shape for _, shape in layout]
        self.offsets = np.concatenate(([0], np.cumsum(sizes))).astype(int)
        total = int(self.offsets[-1])
        self.values = np.zeros((self.members, total), dtype=np.float32)
        self.grads = np.zeros_like(self.values)
        with torch.no_grad():
            for k, module in enumerate(modules):
                for i, p in enumerate(module.parameters()):
                    if p.device.type != "cpu" or p.dtype != torch.float32:
                        raise ValueError("stacked parameters need float32 parameters on the CPU")
                    view = self.row_view(self.values, k, i)
                    view[...] = p.detach().numpy()
                    p.data = torch.from_numpy(view)

    def row_view(self, array: np.ndarray, member: int, index: int) -> np.ndarray:
        """Parameter ``index`` of ``member`` in ``array`` ([K, P]), in its own shape."""
        start, end = self.offsets[index], self.offsets[index + 1]
        return array[member, start:end].reshape(self.shapes[index])

    def stacked(self, array: np.ndarray, index: int) -> np.ndarray:
        """Parameter ``index`` of every member in ``array`` ([K, P]): [K, *shape]."""
        start, end = self.offsets[index], self.offsets[index + 1]
        return array[:, start:end].reshape(self.members, *self.shapes[index])


class StackedQNetworkMath:
    """Forward and backward of K ``QNetwork``s whose parameters are ``StackedParameters``.

    Inputs and outputs carry the member axis first: observations [K, B, obs_dim], Q-values
    [K, B, A] (scalar) or [K, B, A, d] (vector).
    """

    def __init__(self, network: QNetwork, stacked: StackedParameters) -> None:
        if type(network) is not QNetwork:
            raise ValueError(f"population kernels implement QNetwork, not {type(network)}")
        if network.value_head is not None:
            raise ValueError("population kernels do not implement the dueling head yet")
        count = sum(isinstance(m, torch.nn.Linear) for m in network.trunk)
        layers = []
        for i in range(count + 1):  # the trunk's linears, then the head: (weight, bias) each
            layers.append(
                (
                    stacked.stacked(stacked.values, 2 * i),
                    stacked.stacked(stacked.values, 2 * i + 1),
                    stacked.stacked(stacked.grads, 2 * i),
                    stacked.stacked(stacked.grads, 2 * i + 1),
                )
            )
        self.trunk, self.head = layers[:-1], layers[-1]
        self.slope = np.float32(network.leaky_relu_slope)
        self.num_actions = network.num_actions
        self.m = network.values_per_action
        self.vector = network.reward_dim is not None

    def forward(self, obs: np.ndarray, cache: list | None = None) -> np.ndarray:
        """Q-values of every member for its own observations [K, B, obs_dim]."""
        h = obs
        for w, b, _, _ in self.trunk:
            z = np.matmul(h, w.transpose(0, 2, 1))
            z += b[:, None, :]
            if cache is not None:
                cache.append((h, z))
            h = np.maximum(z, self.slope * z)
        if cache is not None:
            cache.append(h)
        w, b, _, _ = self.head
        out = np.matmul(h, w.transpose(0, 2, 1))
        out += b[:, None, :]
        out = out.reshape(obs.shape[0], obs.shape[1], self.num_actions, self.m)
        return out if self.vector else out[..., 0]

    def backward(self, cache: list, grad_q: np.ndarray) -> None:
        """Write every member's d loss / d parameters into the stacked gradient, given
        d loss / d Q [K, B, A(, d)]."""
        members, batch = grad_q.shape[0], grad_q.shape[1]
        features = cache[-1]
        grad_out = grad_q.reshape(members, batch, -1)
        w, _, gw, gb = self.head
        np.matmul(grad_out.transpose(0, 2, 1), features, out=gw)
        gb[...] = grad_out.sum(axis=1)
        grad_h = np.matmul(grad_out, w)
        for i in range(len(self.trunk) - 1, -1, -1):
            w, _, gw, gb = self.trunk[i]
            h_in, z = cache[i]
            grad_z = leaky_relu_grad(grad_h, z, self.slope)
            np.matmul(grad_z.transpose(0, 2, 1), h_in, out=gw)
            gb[...] = grad_z.sum(axis=1)
            if i > 0:
                grad_h = np.matmul(grad_z, w)


class StackedAdam:
    """``NumpyAdam`` on [K, P] arrays: every member's own Adam, in one pass.

    The members share the step count (they update in lockstep); ``state_dict(k)`` is member k's
    optimiser state in torch.optim.Adam's layout, as its solo run would write it.
    """

    def __init__(
        self, stacked: StackedParameters, lr: float, betas=(0.9, 0.999), eps: float = 1e-8
    ) -> None:
        self.stacked = stacked
        self.lr = float(lr)
        self.beta1, self.beta2 = (float(b) for b in betas)
        self.eps = float(eps)
        self.step_count = 0
        self.exp_avg = np.zeros_like(stacked.values)
        self.exp_avg_sq = np.zeros_like(stacked.values)
        self._scratch = np.zeros_like(stacked.values)

    def step(self) -> None:
        """One Adam step of every member from the stacked gradient."""
        self.step_count += 1
        adam_update(self, self.stacked.values, self.stacked.grads)

    def state_dict(self, member: int) -> dict[str, Any]:
        """Member ``member``'s state in torch.optim.Adam's format (as ``NumpyAdam`` writes)."""

        class _Row:  # the member's parameters, as _torch_layout reads them
            value_views = [
                self.stacked.row_view(self.stacked.values, member, i)
                for i in range(len(self.stacked.shapes))
            ]

        group = {
            "lr": self.lr,
            "betas": (self.beta1, self.beta2),
            "eps": self.eps,
            "weight_decay": 0.0,
            "amsgrad": False,
            "maximize": False,
            "foreach": None,
            "capturable": False,
            "differentiable": False,
            "fused": None,
            "decoupled_weight_decay": False,
        }
        moments = {"exp_avg": self.exp_avg[member], "exp_avg_sq": self.exp_avg_sq[member]}
        return _torch_layout(_Row, self.step_count, moments, group)
