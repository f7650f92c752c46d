"""The actor-critic's forward and backward pass in numpy, on memory shared with the torch module.

An on-policy agent runs its networks once per vector step on a handful of observations, and PPO
takes hundreds of gradient steps on minibatches of 64 per rollout; for 64-64 networks torch
spends most of each call in per-operator dispatch and autograd bookkeeping. The parameters live
in one flat float32 array (``FlatParameters``, whose views the torch parameters become), so
``state_dict``, checkpoints and torch forwards keep working, and the optimisers update them in
place. ``NumpyActorCritic`` computes the policy head and values, and the gradient of the
actor-critic loss (``actor_critic_gradient``) by hand. Tests hold both to torch autograd over
many layouts; a layout this module does not implement is refused.

The same code steps a population: given parameters with a leading member axis (the rows of
``morl.agents.stacked.StackedParameters``), every array gets that axis too ([K, B, ...]), each
matmul is a batched one with the solo call per member, and each reduction runs over the same
axis of the same values, so that a member's result is its solo step's, bit for bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from torch import nn

from morl.agents.actor_critic.networks import LEAKY_SLOPE, ActorCriticNetwork

_HALF_LOG_2PI = np.float32(0.5 * math.log(2.0 * math.pi))
_LEAKY = np.float32(LEAKY_SLOPE)
_ACTIVATION_NAMES = {nn.Tanh: "tanh", nn.ReLU: "relu", nn.LeakyReLU: "leaky_relu"}


@dataclass
class _Layer:
    weight: np.ndarray  # [out, in], a view of the flat parameters
    bias: np.ndarray
    grad_weight: np.ndarray  # views of the flat gradient
    grad_bias: np.ndarray
    activation: str  # "tanh", "relu" or "leaky_relu" (slope LEAKY_SLOPE); heads: "identity"

    def __post_init__(self) -> None:
        # The forward pass's operands, as views made once: the weight as [in, out] and the bias
        # as a row (with any leading member axis); they see every in-place update.
        self.weight_t = np.swapaxes(self.weight, -1, -2)
        self.bias_row = self.bias[..., None, :]


class NumpyActorCritic:
    """``ActorCriticNetwork``'s arithmetic in numpy, on the parameters ``views``: each
    parameter's (values, gradient) arrays in the module's order, as ``FlatParameters.views``
    gives them, or with a leading member axis, as ``StackedParameters.views`` does."""

    def __init__(
        self, network: ActorCriticNetwork, views: list[tuple[np.ndarray, np.ndarray]]
    ) -> None:
        if not isinstance(network, ActorCriticNetwork):
            raise ValueError(f"numpy acting implements ActorCriticNetwork, not {type(network)}")
        views = {id(p): view for p, view in zip(network.parameters(), views, strict=True)}

        def linear(module: nn.Linear) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
            (w, gw), (b, gb) = views[id(module.weight)], views[id(module.bias)]
            return w, b, gw, gb

        def layers(trunk: nn.Sequential) -> list[_Layer]:
            modules = list(trunk)
            if len(modules) % 2:
                raise ValueError("numpy acting needs a trunk of (Linear, activation) pairs")
            out = []
            for module, activation in zip(modules[::2], modules[1::2], strict=True):
                name = _ACTIVATION_NAMES.get(type(activation))
                if name == "leaky_relu" and activation.negative_slope != LEAKY_SLOPE:
                    name = None
                if not isinstance(module, nn.Linear) or name is None:
                    raise ValueError(
                        "numpy acting implements Linear layers with Tanh, ReLU or LeakyReLU("
                        f"{LEAKY_SLOPE}) activations, not Linear + {activation}"
                    )
                out.append(_Layer(*linear(module), activation=name))
            return out

        self.discrete = network.discrete
        self.shared_trunk = network.shared_trunk
        self.actor = layers(network.actor_trunk)
        self.critic = self.actor if self.shared_trunk else layers(network.critic_trunk)
        self.policy_head = _Layer(*linear(network.policy_head), activation="identity")
        self.value_head = _Layer(*linear(network.value_head), activation="identity")
        self.log_std = None if self.discrete else views[id(network.log_std)]

    # ----------------------------------------------------------------------------- forward
    @staticmethod
    def _trunk(layers: list[_Layer], x: np.ndarray, cache: list | None) -> np.ndarray:
        for layer in layers:
            z = x @ layer.weight_t
            z += layer.bias_row
            if layer.activation == "tanh":
                h = np.tanh(z)
            elif layer.activation == "relu":
                h = np.maximum(z, 0.0)
            else:
                h = np.where(z > 0.0, z, _LEAKY * z)
            if cache is not None:
                cache.append((x, h))
            x = h
        return x

    def head(self, obs: np.ndarray) -> np.ndarray:
        """The policy head alone (logits or Gaussian mean [B, A]): greedy acting needs no
        critic."""
        return _linear(self._trunk(self.actor, obs, None), self.policy_head)

    def head_and_value(
        self, obs: np.ndarray, cache: dict | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """(logits or Gaussian mean [B, A], values [B, value_dim]) for float32 ``obs``."""
        actor_cache = None if cache is None else []
        features = self._trunk(self.actor, obs, actor_cache)
        head = _linear(features, self.policy_head)
        if self.shared_trunk:
            critic_features, critic_cache = features, None
        else:
            critic_cache = None if cache is None else []
            critic_features = self._trunk(self.critic, obs, critic_cache)
        value = _linear(critic_features, self.value_head)
        if cache is not None:
            cache.update(
                actor=actor_cache,
                critic=critic_cache,
                actor_features=features,
                critic_features=critic_features,
            )
        return head, value

    # ----------------------------------------------------------------------------- backward
    @staticmethod
    def _backward_trunk(
        layers: list[_Layer], cache: list, grad_h: np.ndarray, accumulate: bool
    ) -> None:
        for i in range(len(layers) - 1, -1, -1):
            layer = layers[i]
            x, h = cache[i]
            if layer.activation == "tanh":
                grad_z = grad_h * (1.0 - h * h)
            elif layer.activation == "relu":
                grad_z = grad_h * (h > 0.0)
            else:  # h > 0 exactly where z > 0, the slope being positive
                grad_z = np.where(h > 0.0, grad_h, _LEAKY * grad_h)
            if accumulate:
                layer.grad_weight += np.swapaxes(grad_z, -1, -2) @ x
                layer.grad_bias += grad_z.sum(axis=-2)
            else:
                np.matmul(np.swapaxes(grad_z, -1, -2), x, out=layer.grad_weight)
                layer.grad_bias[...] = grad_z.sum(axis=-2)
            if i > 0:
                grad_h = grad_z @ layer.weight

    def backward(
        self,
        cache: dict,
        grad_head: np.ndarray,
        grad_value: np.ndarray,
        grad_log_std: np.ndarray | None,
    ) -> None:
        """Write d loss / d parameters into the flat gradient, given d loss / d head [B, A],
        d loss / d values [B, value_dim] and, for a Gaussian, d loss / d log_std [A] (each with
        the parameters' leading member axis, if any)."""
        features, critic_features = cache["actor_features"], cache["critic_features"]
        head, value = self.policy_head, self.value_head
        np.matmul(np.swapaxes(grad_head, -1, -2), features, out=head.grad_weight)
        head.grad_bias[...] = grad_head.sum(axis=-2)
        np.matmul(np.swapaxes(grad_value, -1, -2), critic_features, out=value.grad_weight)
        value.grad_bias[...] = grad_value.sum(axis=-2)
        grad_actor = grad_head @ head.weight
        grad_critic = grad_value @ value.weight
        if self.shared_trunk:
            self._backward_trunk(self.actor, cache["actor"], grad_actor + grad_critic, False)
        else:
            self._backward_trunk(self.actor, cache["actor"], grad_actor, False)
            self._backward_trunk(self.critic, cache["critic"], grad_critic, False)
        if self.log_std is not None:
            self.log_std[1][...] = grad_log_std


def _linear(x: np.ndarray, layer: _Layer) -> np.ndarray:
    """A head's affine map, for any leading member axis."""
    return x @ layer.weight_t + layer.bias_row


@dataclass
class LossTerms:
    """What one gradient step needs besides the network: the minibatch and the loss's options."""

    obs: np.ndarray  # [B, obs_dim] float32
    actions: np.ndarray  # [B] int64 or [B, A] float32
    old_log_probs: np.ndarray  # [B]
    old_values: np.ndarray  # [B, value_dim]
    advantages: np.ndarray  # [B], already scalarized
    returns: np.ndarray  # [B, value_dim]
    clip_range: float | None
    clip_range_value: float | None
    normalize_advantage: bool
    value_coef: float
    entropy_coef: float


def actor_critic_gradient(math_: NumpyActorCritic, terms: LossTerms) -> dict[str, np.ndarray]:
    """Fill the flat gradient with d loss / d parameters of the actor-critic loss
    ``policy_loss + value_coef * value_loss - entropy_coef * entropy`` (the same arithmetic as
    ``OnPolicyLearner``'s torch step) and return the loss's parts: 0-d arrays, or one value per
    member ([K]) for stacked parameters and minibatches ([K, B, ...])."""
    f32 = np.float32
    cache: dict = {}
    head, values = math_.head_and_value(terms.obs, cache)
    batch = head.shape[-2]
    if math_.discrete:
        shifted = head - head.max(axis=-1, keepdims=True)
        exp = np.exp(shifted)
        total = exp.sum(axis=-1, keepdims=True)
        probs = exp / total
        log_probs_all = shifted - np.log(total)
        one_hot = (terms.actions[..., None] == np.arange(head.shape[-1])).astype(np.float32)
        # The taken action's log-probability: the other terms of the sum are zeros, which
        # leave it exact.
        log_probs = (log_probs_all * one_hot).sum(axis=-1)
        entropies = -(probs * log_probs_all).sum(axis=-1)
    else:
        log_std = math_.log_std[0]
        inv_std = np.exp(-log_std)[..., None, :]
        z = (terms.actions - head) * inv_std
        log_probs = (-0.5 * z * z - log_std[..., None, :] - _HALF_LOG_2PI).sum(axis=-1)
        entropy_each = (f32(0.5) + _HALF_LOG_2PI + log_std).sum(axis=-1)
        entropies = np.repeat(entropy_each[..., None], batch, axis=-1).astype(np.float32)
    entropy = entropies.mean(axis=-1)

    advantages = terms.advantages
    if terms.normalize_advantage and batch > 1:
        # torch's std is the unbiased one.
        mean = advantages.mean(axis=-1, keepdims=True)
        std = advantages.std(axis=-1, ddof=1, keepdims=True)
        advantages = (advantages - mean) / (std + f32(1e-8))
    log_ratio = log_probs - terms.old_log_probs
    ratio = np.exp(log_ratio)
    if terms.clip_range is None:
        policy_loss = -(advantages * log_probs).mean(axis=-1)
        grad_log_probs = -advantages / f32(batch)
    else:
        low, high = f32(1.0 - terms.clip_range), f32(1.0 + terms.clip_range)
        unclipped = ratio * advantages
        clipped = np.clip(ratio, low, high) * advantages
        policy_loss = -np.minimum(unclipped, clipped).mean(axis=-1)
        inside = ((ratio >= low) & (ratio <= high)).astype(np.float32)
        # torch's minimum splits the gradient evenly between equal arguments.
        grad_ratio = np.where(
            unclipped < clipped,
            advantages,
            np.where(unclipped > clipped, advantages * inside, 0.5 * advantages * (1.0 + inside)),
        )
        grad_log_probs = -grad_ratio * ratio / f32(batch)

    value_dim = values.shape[-1]
    predicted, value_mask = values, None
    if terms.clip_range_value is not None:
        delta = values - terms.old_values
        limit = f32(terms.clip_range_value)
        predicted = terms.old_values + np.clip(delta, -limit, limit)
        value_mask = ((delta >= -limit) & (delta <= limit)).astype(np.float32)
    error = predicted - terms.returns
    value_loss = (error * error).mean(axis=(-2, -1))
    grad_value = f32(2.0 * terms.value_coef / (batch * value_dim)) * error
    if value_mask is not None:
        grad_value *= value_mask
    loss = policy_loss + f32(terms.value_coef) * value_loss - f32(terms.entropy_coef) * entropy

    entropy_scale = f32(terms.entropy_coef / batch)
    grad_log_std = None
    if math_.discrete:
        grad_head = grad_log_probs[..., None] * (one_hot - probs)
        # d(-c * mean H)/d logits = (c / B) * p * (log p + H).
        grad_head += entropy_scale * probs * (log_probs_all + entropies[..., None])
    else:
        grad_head = grad_log_probs[..., None] * z * inv_std
        grad_log_std = (grad_log_probs[..., None] * (z * z - 1.0)).sum(axis=-2) - f32(
            terms.entropy_coef
        )
    math_.backward(cache, grad_head.astype(np.float32), grad_value.astype(np.float32), grad_log_std)
    approx_kl = ((ratio - 1.0) - log_ratio).mean(axis=-1)
    if terms.clip_range is not None:
        clip_fraction = (np.abs(ratio - 1.0) > terms.clip_range).mean(axis=-1)
    else:
        clip_fraction = np.zeros_like(approx_kl, dtype=np.float64)
    return {
        "loss": loss,
        "policy_loss": policy_loss,
        "value_loss": value_loss,
        "entropy": entropy,
        "approx_kl": approx_kl,
        "clip_fraction": clip_fraction,
    }
