"""The DDPG/TD3 gradient step in numpy, on memory shared with the torch modules.

For the small networks that train in minutes on a CPU (64-64, 128-128), torch spends most of a
DDPG update in per-operator dispatch: about 120 operators, each some tens of microseconds here,
against matmuls of a few microseconds. The parameters of the actor, the critics and their
targets live in flat float32 arrays (``FlatParameters``: the torch parameters become views of
them, so ``state_dict``, checkpoints and torch forwards keep working); ``NumpyActorMath`` and
``NumpyCriticMath`` run the forward and backward passes of ``DeterministicActor`` and
``CriticEnsemble`` by hand. Tests hold them to torch autograd over many layouts; a module of
another layout is refused.
"""

from __future__ import annotations

import numpy as np

from morl.agents.ddpg.networks import CriticEnsemble, DeterministicActor
from morl.agents.numpy_optim import FlatParameters


def _views(module, flat: FlatParameters) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    return {
        id(p): (value, grad)
        for p, value, grad in zip(
            module.parameters(), flat.value_views, flat.grad_views, strict=True
        )
    }


class NumpyActorMath:
    """``DeterministicActor``'s forward and backward pass on the parameters of ``flat``."""

    def __init__(self, actor: DeterministicActor, flat: FlatParameters) -> None:
        if type(actor) is not DeterministicActor:
            raise ValueError(f"the numpy DDPG step implements DeterministicActor, not {actor}")
        views = _views(actor, flat)
        # (weight [out, in], bias, grad weight, grad bias), views of the flat arrays.
        self.layers = []
        for module in actor.layers:
            (w, gw), (b, gb) = views[id(module.weight)], views[id(module.bias)]
            self.layers.append((w, b, gw, gb))

    def forward(self, obs: np.ndarray, cache: list | None = None) -> np.ndarray:
        """Actions in [-1, 1] [B, action_dim]; fills ``cache`` for ``backward``."""
        h = obs
        last = len(self.layers) - 1
        for index, (weight, bias, _, _) in enumerate(self.layers):
            z = h @ weight.T
            z += bias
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
            np.matmul(grad.T, h_in, out=grad_weight)
            grad_bias[...] = grad.sum(axis=0)
            if index > 0:
                grad = grad @ weight
                grad *= cache[index - 1][1] > 0.0


class NumpyCriticMath:
    """``CriticEnsemble``'s forward and backward pass on the parameters of ``flat``."""

    def __init__(self, critic: CriticEnsemble, flat: FlatParameters) -> None:
        if type(critic) is not CriticEnsemble:
            raise ValueError(f"the numpy DDPG step implements CriticEnsemble, not {critic}")
        views = _views(critic, flat)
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
        h = obs  # [B, in] until the first layer broadcasts it over the members
        last = len(self.layers) - 1
        for index, (weight, bias, _, _) in enumerate(self.layers):
            if index == self.action_layer:
                if h.ndim == 2:
                    h = np.concatenate((h, actions), axis=1)
                else:
                    tiled = np.broadcast_to(actions, (h.shape[0], *actions.shape))
                    h = np.concatenate((h, tiled), axis=2)
            z = np.matmul(h, weight[:members])
            z += bias[:members]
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
        [B, action_dim] (summed over the members), going no deeper than the action's layer."""
        grad = grad_q
        members = grad_q.shape[0]
        for index in range(len(self.layers) - 1, -1, -1):
            weight, _, grad_weight, grad_bias = self.layers[index]
            h_in, _ = cache[index]
            if weight_grads:
                inputs_t = h_in.T if h_in.ndim == 2 else h_in.transpose(0, 2, 1)
                np.matmul(inputs_t, grad, out=grad_weight[:members])
                grad_bias[:members] = grad.sum(axis=1, keepdims=True)
                if index == 0:
                    return None
            grad_in = np.matmul(grad, weight[:members].transpose(0, 2, 1))
            if index == self.action_layer:
                if not weight_grads:
                    return grad_in[..., -self.action_dim :].sum(axis=0)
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
    the next value of the one critic, or of the critic with the smallest (w .) Q' per row."""
    if next_q.shape[0] == 1:
        chosen = next_q[0]
    elif next_q.shape[2] == 1:
        chosen = next_q.min(axis=0)
    else:
        if weights is None:
            raise ValueError("several vector-valued critics need the scalarizer's weights")
        lowest = (next_q @ weights).argmin(axis=0)
        chosen = next_q[lowest, np.arange(next_q.shape[1])]
    return rewards + discounts[:, None] * chosen
