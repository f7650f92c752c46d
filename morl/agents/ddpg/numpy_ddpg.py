"""The DDPG/TD3 gradient step in numpy, on memory shared with the torch modules.

For the small networks that train in minutes on a CPU (64-64, 128-128), torch spends most of a
DDPG update in per-operator dispatch: about 120 operators, each some tens of microseconds here,
against matmuls of a few microseconds. The parameters of the actor, the critics and their
targets live in flat float32 arrays (``FlatParameters``: the torch parameters become views of
them, so ``state_dict``, checkpoints and torch forwards keep working); ``NumpyActorMath`` and
``NumpyCriticMath`` run the forward and backward passes of ``DeterministicActor`` and
``CriticEnsemble`` by hand. Tests hold them to torch autograd over many layouts; a module of
another layout is refused.

The same code steps a population: given parameters with a leading member axis (the rows of
``morl.agents.stacked.StackedParameters``), observations, actions and values get that axis too
([K, B, ...], the critics' [K, E, B, ...]), each matmul is a batched one with the solo call per
member, and each reduction runs over the same axis of the same values, so that a member's
result is its solo step's, bit for bit.
"""

from __future__ import annotations

import numpy as np

from morl.agents.ddpg.networks import CriticEnsemble, DeterministicActor


def _views(module, views: list[tuple[np.ndarray, np.ndarray]]) -> dict[int, tuple]:
    return {id(p): view for p, view in zip(module.parameters(), views, strict=True)}


class NumpyActorMath:
    """``DeterministicActor``'s forward and backward pass on the parameters ``views`` (each
    parameter's (values, gradient) arrays in the module's order: ``FlatParameters.views``, or
    ``StackedParameters.views`` with a leading member axis)."""

    def __init__(
        self, actor: DeterministicActor, views: list[tuple[np.ndarray, np.ndarray]]
    ) -> None:
        if type(actor) is not DeterministicActor:
            raise ValueError(f"the numpy DDPG step implements DeterministicActor, not {actor}")
        views = _views(actor, views)
        # (weight [out, in], bias, grad weight, grad bias), views of the flat arrays.
        self.layers = []
        for module in actor.layers:
            (w, gw), (b, gb) = views[id(module.weight)], views[id(module.bias)]
            self.layers.append((w, b, gw, gb))
        # The forward pass's operands, as views made once: each weight as [in, out] and each
        # bias as a row (with any leading member axis); they see every in-place update.
        self._operands = [(np.swapaxes(w, -1, -2), b[..., None, :]) for w, b, _, _ in self.layers]

    def forward(self, obs: np.ndarray, cache: list | None = None) -> np.ndarray:
        """Actions in [-1, 1] [B, action_dim]; fills ``cache`` for ``backward``."""
        h = obs
        last = len(self.layers) - 1
        for index, (weight_t, bias_row) in enumerate(self._operands):
            z = h @ weight_t
            z += bias_row
            if index == last:
                np.tanh(z, out=z)
            else:
                np.maximum(z, 0.0, out=z)
            if cache is not None:
                cache.append((h, z))
            h = z
        return h

    def backward(self, cache: list, grad_actions: np.ndarray) -> None:
        """Write d loss / d parameters into the flat gradient, given d loss / d actions."""
        _, actions = cache[-1]
        grad = grad_actions * (1.0 - actions * actions)
        for index in range(len(self.layers) - 1, -1, -1):
            weight, _, grad_weight, grad_bias = self.layers[index]
            h_in, _ = cache[index]
            np.matmul(np.swapaxes(grad, -1, -2), h_in, out=grad_weight)
            grad_bias[...] = grad.sum(axis=-2)
            if index > 0:
                grad = grad @ weight
                grad *= cache[index - 1][1] > 0.0


class NumpyCriticMath:
    """``CriticEnsemble``'s forward and backward pass on the parameters ``views`` (as
    ``NumpyActorMath``'s; the critics' axis E follows any member axis)."""

    def __init__(self, critic: CriticEnsemble, views: list[tuple[np.ndarray, np.ndarray]]) -> None:
        if type(critic) is not CriticEnsemble:
            raise ValueError(f"the numpy DDPG step implements CriticEnsemble, not {critic}")
        views = _views(critic, views)
        self.layers = []
        for weight, bias in zip(critic.weights, critic.biases, strict=True):
            (w, gw), (b, gb) = views[id(weight)], views[id(bias)]
            self.layers.append((w, b, gw, gb))  # weight [E, in, out], bias [E, 1, out]
        self.members = critic.members
        self.action_layer = critic.action_layer
        self.action_dim = critic.action_dim

    def forward(
        self,
        obs: np.ndarray,
        actions: np.ndarray,
        first_only: bool = False,
        cache: list | None = None,
    ) -> np.ndarray:
        """Q-values [E, B, value_dim] (E = 1 with ``first_only``); fills ``cache``."""
        members = 1 if first_only else self.members
        h = obs  # [B, in] until the first layer broadcasts it over the critics
        last = len(self.layers) - 1
        for index, (weight, bias, _, _) in enumerate(self.layers):
            if index == self.action_layer:
                if index == 0:
                    h = np.concatenate((h, actions), axis=-1)
                else:
                    tiled = np.broadcast_to(
                        actions[..., None, :, :], (*h.shape[:-1], actions.shape[-1])
                    )
                    h = np.concatenate((h, tiled), axis=-1)
            if index == 0:
                h_critics = h[..., None, :, :]  # the same input for every critic
            else:
                h_critics = h
            z = np.matmul(h_critics, weight[..., :members, :, :])
            z += bias[..., :members, :, :]
            if index != last:
                np.maximum(z, 0.0, out=z)
            if cache is not None:
                cache.append((h, z))
            h = z
        return h

    def backward(
        self, cache: list, grad_q: np.ndarray, weight_grads: bool = True
    ) -> np.ndarray | None:
        """Given d loss / d Q [E, B, value_dim]: write the weights' gradient into the flat
        gradient (``weight_grads``; returns None), or else return d loss / d actions
        [B, action_dim] (summed over the critics), going no deeper than the action's layer."""
        grad = grad_q
        members = grad_q.shape[-3]
        for index in range(len(self.layers) - 1, -1, -1):
            weight, _, grad_weight, grad_bias = self.layers[index]
            h_in, _ = cache[index]
            if weight_grads:
                inputs_t = np.swapaxes(h_in, -1, -2)
                if index == 0:  # the input without the critics' axis
                    inputs_t = inputs_t[..., None, :, :]
                np.matmul(inputs_t, grad, out=grad_weight[..., :members, :, :])
                grad_bias[..., :members, :, :] = grad.sum(axis=-2, keepdims=True)
                if index == 0:
                    return None
            grad_in = np.matmul(grad, np.swapaxes(weight[..., :members, :, :], -1, -2))
            if index == self.action_layer:
                if not weight_grads:
                    return grad_in[..., -self.action_dim :].sum(axis=-3)
                grad_in = grad_in[..., : -self.action_dim]
            grad = grad_in * (cache[index - 1][1] > 0.0)
        return None


def numpy_critic_targets(
    rewards: np.ndarray,
    discounts: np.ndarray,
    next_q: np.ndarray,
    weights: np.ndarray | None = None,
) -> np.ndarray:
    """``morl.agents.ddpg.learner.critic_targets`` on numpy arrays: rewards [B, d] + discounts [B] times
    the next value of the one critic, or of the critic with the smallest (w .) Q' per row
    (with any leading member axis; ``weights`` [d], or [K, d] per member)."""
    if next_q.shape[-3] == 1:
        chosen = next_q[..., 0, :, :]
    elif next_q.shape[-1] == 1:
        chosen = next_q.min(axis=-3)
    else:
        if weights is None:
            raise ValueError("several vector-valued critics need the scalarizer's weights")
        lowest = (next_q @ weights[..., None, :, None])[..., 0].argmin(axis=-2)
        chosen = np.take_along_axis(next_q, lowest[..., None, :, None], axis=-3)[..., 0, :, :]
    return rewards + discounts[..., None] * chosen
