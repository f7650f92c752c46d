"""Networks of the deterministic actor-critic: a tanh actor, and critics computed as one ensemble.

``CriticEnsemble`` holds E independent Q(s, a) MLPs as stacked weights [E, in, out] and runs
them with batched matmuls, so TD3's twin critics cost one call per layer instead of two.
Every layer is initialised as ``nn.Linear`` is (uniform in +-1/sqrt(fan_in)), member by member,
unless ``final_layer_init`` sets the output layer's range.
"""

from __future__ import annotations

import math

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn


def _uniform(
    shape: tuple[int, ...], bound: float, generator: torch.Generator | None
) -> torch.Tensor:
    return (torch.rand(shape, generator=generator) * 2.0 - 1.0) * bound


class DeterministicActor(nn.Module):
    """obs [B, obs_dim] -> action [B, action_dim] in [-1, 1] (ReLU MLP ending in tanh)."""

    def __init__(
        self,
        obs_dim: int,
        action_dim: int,
        hidden_sizes: tuple[int, ...],
        final_layer_init: float | None = None,
        generator: torch.Generator | None = None,
    ) -> None:
        super().__init__()
        widths = [int(obs_dim), *(int(h) for h in hidden_sizes), int(action_dim)]
        self.layers = nn.ModuleList(
            nn.Linear(a, b) for a, b in zip(widths[:-1], widths[1:], strict=True)
        )
        with torch.no_grad():
            for i, layer in enumerate(self.layers):
                last = i == len(self.layers) - 1
                bound = (
                    final_layer_init
                    if last and final_layer_init is not None
                    else 1.0 / math.sqrt(layer.in_features)
                )
                layer.weight.copy_(_uniform(tuple(layer.weight.shape), bound, generator))
                layer.bias.copy_(_uniform(tuple(layer.bias.shape), bound, generator))

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        h = obs
        for layer in self.layers[:-1]:
            h = F.relu(layer(h))
        return torch.tanh(self.layers[-1](h))


class NumpyActor:
    """The actor's forward pass in numpy on zero-copy views of its CPU parameters.

    Acting on a few observations through torch costs far more in dispatch than in arithmetic;
    the views alias the parameters, so in-place optimiser steps and loads are seen.
    """

    def __init__(self, actor: DeterministicActor) -> None:
        if next(actor.parameters()).device.type != "cpu":
            raise ValueError("NumpyActor needs an actor on the CPU")
        self.layers = [
            (layer.weight.detach().numpy().T, layer.bias.detach().numpy()) for layer in actor.layers
        ]

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """Actions in [-1, 1] for observations [B, obs_dim] (float32)."""
        h = obs.astype(np.float32, copy=False)
        for weight, bias in self.layers[:-1]:
            h = h @ weight + bias
            np.maximum(h, 0.0, out=h)
        weight, bias = self.layers[-1]
        return np.tanh(h @ weight + bias)


class CriticEnsemble(nn.Module):
    """E critics Q(s, a) -> [E, B, value_dim], as stacked weights run by batched matmuls.

    The action joins the input of hidden layer ``action_layer`` (0: concatenated with the
    observation). ``value_dim`` is 1 in scalar mode and the number of objectives in vector mode.
    """

    def __init__(
        self,
        members: int,
        obs_dim: int,
        action_dim: int,
        value_dim: int,
        hidden_sizes: tuple[int, ...],
        action_layer: int = 0,
        final_layer_init: float | None = None,
        generator: torch.Generator | None = None,
    ) -> None:
        super().__init__()
        if not 0 <= action_layer < len(hidden_sizes):
            raise ValueError(
                f"action_layer={action_layer} names no hidden layer (0 to {len(hidden_sizes) - 1})"
            )
        self.members = int(members)
        self.action_layer = int(action_layer)
        self.value_dim = int(value_dim)
        self.action_dim = int(action_dim)
        outputs = [*(int(h) for h in hidden_sizes), self.value_dim]
        inputs = [int(obs_dim), *outputs[:-1]]
        inputs[self.action_layer] += int(action_dim)
        self.weights = nn.ParameterList()
        self.biases = nn.ParameterList()
        count = len(outputs)
        stacks = [
            (torch.empty(self.members, i, o), torch.empty(self.members, 1, o))
            for i, o in zip(inputs, outputs, strict=True)
        ]
        # Member by member, layer by layer, weight then bias: each member is initialised as a
        # separately built nn.Linear MLP would be from the same generator.
        for member in range(self.members):
            for index, ((weight, bias), fan_in) in enumerate(zip(stacks, inputs, strict=True)):
                last = index == count - 1
                bound = (
                    final_layer_init
                    if last and final_layer_init is not None
                    else 1.0 / math.sqrt(fan_in)
                )
                # nn.Linear stores [out, in]; draw in that order, then transpose.
                drawn = _uniform((weight.shape[2], weight.shape[1]), bound, generator)
                weight[member] = drawn.T
                bias[member, 0] = _uniform((bias.shape[2],), bound, generator)
        for weight, bias in stacks:
            self.weights.append(nn.Parameter(weight))
            self.biases.append(nn.Parameter(bias))

    def forward(
        self, obs: torch.Tensor, actions: torch.Tensor, first_only: bool = False
    ) -> torch.Tensor:
        """Q-values [E, B, value_dim] (E = 1 with ``first_only``, e.g. for the actor's loss)."""
        members = 1 if first_only else self.members
        h = obs.unsqueeze(0).expand(members, -1, -1)
        action_input = actions.unsqueeze(0).expand(members, -1, -1)
        last = len(self.weights) - 1
        for index, (weight, bias) in enumerate(zip(self.weights, self.biases, strict=True)):
            if index == self.action_layer:
                h = torch.cat((h, action_input), dim=2)
            if first_only:
                weight, bias = weight[:1], bias[:1]
            h = torch.baddbmm(bias, h, weight)
            if index != last:
                h = F.relu(h)
        return h
