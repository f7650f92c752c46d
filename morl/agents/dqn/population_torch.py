"""K Q-networks of one layout as stacked torch tensors: population training on the torch path.

The numpy kernels (``morl.agents.stacked``) are the CPU default; these are for the
torch backend, on any device. Each parameter of the K members becomes one leaf tensor
[K, *shape], and each member's own module parameters become views of its slice, so that a
member's ``state_dict`` (and checkpoint) reads its current weights. The forward pass is batched
matmuls (``torch.baddbmm``), autograd gives every member the gradient of its own loss (the
members' losses are summed, and no member's loss depends on another's parameters), and one
``torch.optim.Adam`` over the stacked tensors is K independent Adams, Adam being elementwise.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F

from morl.agents.dqn.networks import QNetwork


class StackedTorchQ:
    """The parameters of K ``QNetwork``s as stacked tensors ``params`` ([K, ...] each)."""

    def __init__(self, networks: list[QNetwork], requires_grad: bool) -> None:
        first = networks[0]
        if type(first) is not QNetwork or first.value_head is not None:
            raise ValueError("the stacked torch kernels implement QNetwork without dueling head")
        layout = [tuple(p.shape) for p in first.parameters()]
        for index, network in enumerate(networks[1:], start=1):
            if [tuple(p.shape) for p in network.parameters()] != layout:
                raise ValueError(
                    f"population member {index} has another network layout than member 0: "
                    "members share the architecture"
                )
        self.params: list[torch.Tensor] = []
        with torch.no_grad():
            for group in zip(*(list(n.parameters()) for n in networks), strict=True):
                stacked = torch.stack([p.detach() for p in group]).requires_grad_(requires_grad)
                for k, parameter in enumerate(group):
                    parameter.data = stacked.data[k]  # the member reads its slice
                self.params.append(stacked)
        self.slope = float(first.leaky_relu_slope)
        self.num_actions = first.num_actions
        self.values_per_action = first.values_per_action
        self.vector = first.reward_dim is not None

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        """Q-values of every member for its own observations [K, B, obs_dim]: [K, B, A] or
        [K, B, A, d]."""
        h = obs
        layers = len(self.params) // 2
        for i in range(layers):
            weight, bias = self.params[2 * i], self.params[2 * i + 1]
            h = torch.baddbmm(bias.unsqueeze(1), h, weight.transpose(1, 2))
            if i < layers - 1:
                h = F.leaky_relu(h, self.slope)
        out = h.reshape(obs.shape[0], obs.shape[1], self.num_actions, self.values_per_action)
        return out if self.vector else out[..., 0]


def member_norms(grads: list[torch.Tensor]) -> torch.Tensor:
    """Each member's gradient norm over all its parameters, [K], as clip_grad_norm_ sees it."""
    squares = [g.reshape(g.shape[0], -1).pow(2).sum(dim=1) for g in grads]
    return torch.stack(squares).sum(dim=0).sqrt()


def clip_member_grads(grads: list[torch.Tensor], max_norm: float) -> torch.Tensor:
    """Clip each member's gradient to ``max_norm`` as ``torch.nn.utils.clip_grad_norm_``
    does for one model (coefficient max_norm / (norm + 1e-6), at most 1); returns the norms
    before clipping [K]."""
    norms = member_norms(grads)
    coefficients = (max_norm / (norms + 1e-6)).clamp(max=1.0)
    for grad in grads:
        grad.mul_(coefficients.view(-1, *([1] * (grad.dim() - 1))))
    return norms
