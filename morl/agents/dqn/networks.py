"""Q-networks: an MLP with leaky ReLU and Glorot-uniform (or PyTorch-default) weights, scalar or
vector valued."""

from __future__ import annotations

import math

import numpy as np
import torch
from torch import nn

from morl.agents.dqn.config import INITS


def init_linear(layer: nn.Linear, init: str, generator: torch.Generator | None) -> None:
    """Initialise ``layer`` from ``generator``: 'glorot' (Glorot uniform weights, zero biases)
    or 'torch' (nn.Linear's own default: Kaiming uniform with a = sqrt(5), i.e. weights and
    biases uniform in +-1/sqrt(fan_in))."""
    if init == "glorot":
        nn.init.xavier_uniform_(layer.weight, generator=generator)
        nn.init.zeros_(layer.bias)
    elif init == "torch":
        nn.init.kaiming_uniform_(layer.weight, a=math.sqrt(5), generator=generator)
        bound = 1.0 / math.sqrt(layer.in_features)
        nn.init.uniform_(layer.bias, -bound, bound, generator=generator)
    else:
        raise ValueError(f"unknown init {init!r} (allowed: {', '.join(INITS)})")


class QNetwork(nn.Module):
    """MLP Q-function over a flat observation.

    Scalar mode (``reward_dim=None``): output [B, A]. Vector mode: output [B, A, d], one value
    per action and objective. With ``dueling`` the last hidden layer feeds a value head V and an
    advantage head A, combined as Q = V + A - mean_a(A) (per objective in vector mode).
    """

    def __init__(
        self,
        obs_dim: int,
        num_actions: int,
        reward_dim: int | None = None,
        hidden_sizes: tuple[int, ...] = (64, 64, 32),
        leaky_relu_slope: float = 0.01,
        dueling: bool = False,
        generator: torch.Generator | None = None,
        init: str = "glorot",
    ) -> None:
        super().__init__()
        self.obs_dim = int(obs_dim)
        self.num_actions = int(num_actions)
        self.reward_dim = reward_dim
        self.dueling = bool(dueling)
        self.leaky_relu_slope = float(leaky_relu_slope)
        self.values_per_action = 1 if reward_dim is None else int(reward_dim)
        layers: list[nn.Module] = []
        width = self.obs_dim
        for size in hidden_sizes:
            layers += [nn.Linear(width, size), nn.LeakyReLU(self.leaky_relu_slope)]
            width = size
        self.trunk = nn.Sequential(*layers)
        self.head = nn.Linear(width, self.num_actions * self.values_per_action)
        self.value_head = nn.Linear(width, self.values_per_action) if self.dueling else None
        for module in self.modules():
            if isinstance(module, nn.Linear):
                init_linear(module, init, generator)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        features = self.trunk(obs)
        out = self.head(features)
        if self.reward_dim is not None:
            out = out.view(-1, self.num_actions, self.values_per_action)
        if self.value_head is not None:
            value = self.value_head(features)
            if self.reward_dim is not None:
                value = value.unsqueeze(1)
            out = value + out - out.mean(dim=1, keepdim=True)
        return out


class NumpyQ:
    """The same forward pass in numpy on zero-copy views of a CPU network's parameters.

    Acting on one observation through torch costs tens of microseconds of dispatch; these few
    small matmuls cost a fraction of that. The views alias the parameters, so the optimiser's
    in-place updates are seen without copying.
    """

    def __init__(self, network: QNetwork) -> None:
        if next(network.parameters()).device.type != "cpu":
            raise ValueError("NumpyQ needs a network on the CPU")
        self.network = network
        self.layers = [
            (m.weight.detach().numpy().T, m.bias.detach().numpy())
            for m in network.trunk
            if isinstance(m, nn.Linear)
        ]
        self.head = (network.head.weight.detach().numpy().T, network.head.bias.detach().numpy())
        vh = network.value_head
        self.value_head = (
            None if vh is None else (vh.weight.detach().numpy().T, vh.bias.detach().numpy())
        )
        self.slope = np.float32(network.leaky_relu_slope)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """Q-values for a batch [B, obs_dim]: [B, A] or [B, A, d]."""
        h = obs.astype(np.float32, copy=False)
        for weight, bias in self.layers:
            h = h @ weight + bias
            h = np.maximum(h, self.slope * h)
        out = h @ self.head[0] + self.head[1]
        net = self.network
        if net.reward_dim is not None:
            out = out.reshape(-1, net.num_actions, net.values_per_action)
        if self.value_head is not None:
            value = h @ self.value_head[0] + self.value_head[1]
            if net.reward_dim is not None:
                value = value[:, None, :]
            out = value + out - out.mean(axis=1, keepdims=True)
        return out
