"""The actor-critic's forward pass in numpy, for acting.

An on-policy agent runs its networks once per vector step, on a handful of observations; torch
spends most of such a call in per-operator dispatch. The forward pass here reads the torch
parameters through numpy views of the same memory (the optimiser updates them in place), so it
always sees the current weights and nothing needs copying after an update. A test holds it to
torch's forward over many layouts; a layout it does not implement is refused.
"""

from __future__ import annotations

import numpy as np
from torch import nn

from morl.agents.policy_networks import ActorCriticNetwork

_ACTIVATIONS = {nn.Tanh: np.tanh, nn.ReLU: lambda x: np.maximum(x, 0.0)}


def _layers(trunk: nn.Sequential) -> list[tuple[np.ndarray, np.ndarray, object]]:
    modules = list(trunk)
    if len(modules) % 2:
        raise ValueError("numpy acting needs a trunk of (Linear, activation) pairs")
    layers = []
    for linear, activation in zip(modules[::2], modules[1::2], strict=True):
        if not isinstance(linear, nn.Linear) or type(activation) not in _ACTIVATIONS:
            raise ValueError(
                f"numpy acting implements Linear layers with {sorted(a.__name__ for a in _ACTIVATIONS)} "
                f"activations, not {type(linear).__name__} + {type(activation).__name__}"
            )
        layers.append((_view(linear.weight).T, _view(linear.bias), _ACTIVATIONS[type(activation)]))
    return layers


def _view(parameter: nn.Parameter) -> np.ndarray:
    if parameter.device.type != "cpu":
        raise ValueError("numpy acting needs the network on the CPU")
    return parameter.detach().numpy()


class NumpyActorCritic:
    """``ActorCriticNetwork``'s policy head and value, computed in numpy (float32)."""

    def __init__(self, network: ActorCriticNetwork) -> None:
        if not isinstance(network, ActorCriticNetwork):
            raise ValueError(f"numpy acting implements ActorCriticNetwork, not {type(network)}")
        self.actor = _layers(network.actor_trunk)
        self.critic = self.actor if network.shared_trunk else _layers(network.critic_trunk)
        self.policy_head = (_view(network.policy_head.weight).T, _view(network.policy_head.bias))
        self.value_head = (_view(network.value_head.weight).T, _view(network.value_head.bias))
        self.shared_trunk = network.shared_trunk

    @staticmethod
    def _trunk(layers: list, x: np.ndarray) -> np.ndarray:
        for weight, bias, activation in layers:
            x = activation(x @ weight + bias)
        return x

    def head_and_value(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(logits or Gaussian mean [B, A], values [B, value_dim]) for float32 ``obs``."""
        features = self._trunk(self.actor, obs)
        head = features @ self.policy_head[0] + self.policy_head[1]
        critic_features = features if self.shared_trunk else self._trunk(self.critic, obs)
        value = critic_features @ self.value_head[0] + self.value_head[1]
        return head, value
