"""The Q-network's forward and backward pass by hand, on parameter arrays shared with the torch
module (``morl.agents.numpy_optim.FlatParameters``, or a population's stacked ones).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
from torch import nn

from morl.agents.dqn.networks import QNetwork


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
