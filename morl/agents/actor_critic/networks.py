"""Actor-critic networks: a categorical or diagonal-Gaussian policy and a scalar or vector critic.

Weights are orthogonal with gain sqrt(2) in hidden layers, 0.01 on the policy head (near-uniform
first actions) and 1 on the value head, the usual initialisation of A2C and PPO; or Glorot
uniform on every layer (``init="glorot"``, Flux's Dense default, which the thesis's networks
used). Biases start at zero either way.
"""

from __future__ import annotations

import math

import torch
from torch import nn

LEAKY_SLOPE = 0.01  # Flux's (NNlib's) leakyrelu, which the thesis's networks used
_ACTIVATIONS = {"tanh": nn.Tanh, "relu": nn.ReLU, "leaky_relu": lambda: nn.LeakyReLU(LEAKY_SLOPE)}
_HALF_LOG_2PI = 0.5 * math.log(2.0 * math.pi)


def _mlp(
    width: int,
    hidden_sizes: tuple[int, ...],
    activation: str,
    generator: torch.Generator,
    init: str,
) -> tuple[nn.Sequential, int]:
    layers: list[nn.Module] = []
    for size in hidden_sizes:
        linear = nn.Linear(width, size)
        _init(linear, math.sqrt(2.0), generator, init)
        layers += [linear, _ACTIVATIONS[activation]()]
        width = size
    return nn.Sequential(*layers), width


def _init(linear: nn.Linear, gain: float, generator: torch.Generator, init: str) -> None:
    """Orthogonal weights with ``gain``, or Glorot uniform ones (which take no gain)."""
    if init == "glorot":
        nn.init.xavier_uniform_(linear.weight, generator=generator)
    else:
        nn.init.orthogonal_(linear.weight, gain=gain, generator=generator)
    nn.init.zeros_(linear.bias)


class ActorCriticNetwork(nn.Module):
    """Policy and value function over a flat observation.

    ``num_actions`` set: a categorical policy over that many actions (logits out).
    ``action_dim`` set: a diagonal Gaussian with a state-independent log standard deviation.
    The critic has ``value_dim`` outputs: 1 for a scalarized return, d in vector mode.
    """

    def __init__(
        self,
        obs_dim: int,
        *,
        num_actions: int | None = None,
        action_dim: int | None = None,
        value_dim: int = 1,
        actor_hidden_sizes: tuple[int, ...] = (64, 64),
        critic_hidden_sizes: tuple[int, ...] = (64, 64),
        shared_trunk: bool = False,
        activation: str = "tanh",
        log_std_init: float = 0.0,
        generator: torch.Generator | None = None,
        init: str = "orthogonal",
    ) -> None:
        super().__init__()
        if (num_actions is None) == (action_dim is None):
            raise ValueError("give exactly one of num_actions (discrete) or action_dim (Box)")
        generator = generator if generator is not None else torch.Generator().manual_seed(0)
        self.discrete = num_actions is not None
        self.shared_trunk = bool(shared_trunk)
        self.actor_trunk, actor_width = _mlp(
            obs_dim, actor_hidden_sizes, activation, generator, init
        )
        if self.shared_trunk:
            self.critic_trunk, critic_width = self.actor_trunk, actor_width
        else:
            self.critic_trunk, critic_width = _mlp(
                obs_dim, critic_hidden_sizes, activation, generator, init
            )
        outputs = int(num_actions) if self.discrete else int(action_dim)
        self.policy_head = nn.Linear(actor_width, outputs)
        _init(self.policy_head, 0.01, generator, init)
        self.value_head = nn.Linear(critic_width, int(value_dim))
        _init(self.value_head, 1.0, generator, init)
        self.log_std = (
            None if self.discrete else nn.Parameter(torch.full((outputs,), float(log_std_init)))
        )

    def value(self, obs: torch.Tensor) -> torch.Tensor:
        """V(s): [B, value_dim]."""
        return self.value_head(self.critic_trunk(obs))

    def distribution(self, obs: torch.Tensor) -> torch.distributions.Distribution:
        """The policy at ``obs``; a Gaussian's log-prob and entropy sum over action dims."""
        head = self.policy_head(self.actor_trunk(obs))
        if self.discrete:
            return torch.distributions.Categorical(logits=head)
        std = self.log_std.exp().expand_as(head)
        return torch.distributions.Independent(torch.distributions.Normal(head, std), 1)

    def log_prob_and_entropy(
        self, obs: torch.Tensor, actions: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """log pi(a|s) [B] and the policy's entropy [B], written out rather than through
        ``torch.distributions``, whose argument checks and object set-up cost more than the
        arithmetic for networks this small (a test holds the two to the same values)."""
        head = self.policy_head(self.actor_trunk(obs))
        if self.discrete:
            log_probs = head.log_softmax(dim=-1)
            taken = log_probs.gather(1, actions.long().unsqueeze(1)).squeeze(1)
            entropy = -(log_probs.exp() * log_probs).sum(dim=-1)
            return taken, entropy
        log_std = self.log_std
        z = (actions - head) * (-log_std).exp()
        taken = (-0.5 * z.pow(2) - log_std - _HALF_LOG_2PI).sum(dim=-1)
        entropy = (0.5 + _HALF_LOG_2PI + log_std).sum().expand(head.shape[0])
        return taken, entropy
