"""Every hyperparameter of the on-policy actor-critic core (A2C, PPO and the course report's
one-step, n-step and full-return actor-critic), documented, with overrides by name."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from morl.agents.hyperparameters import BACKENDS, Hyperparameters, _doc

ADVANTAGES = ("gae", "n_step", "full_return")
OPTIMIZERS = ("adam", "rmsprop")
ACTIVATIONS = ("tanh", "relu", "leaky_relu")
INITS = ("orthogonal", "glorot")


@dataclass(frozen=True)
class OnPolicyConfig(Hyperparameters):
    """Hyperparameters of the on-policy learner. The defaults are synchronous A2C with the
    thesis's lander settings; PPO is the same core with clip_range, epochs and minibatches."""

    actor_hidden_sizes: tuple[int, ...] = _doc(
        "Widths of the actor's hidden layers (64-64, as rl-zoo's A2C and PPO on the lander; "
        "the a2c preset has the thesis's small network, 32-32-16).",
        default=(64, 64),
    )
    critic_hidden_sizes: tuple[int, ...] = _doc(
        "Widths of the critic's hidden layers (ignored with shared_trunk).", default=(64, 64)
    )
    shared_trunk: bool = _doc(
        "One trunk (actor_hidden_sizes) feeding both the policy and the value head; False keeps "
        "separate actor and critic networks, as the thesis does.",
        default=False,
    )
    activation: str = _doc(
        f"Hidden activation, one of {ACTIVATIONS} (leaky_relu: slope 0.01, Flux's).",
        default="tanh",
    )
    init: str = _doc(
        f"Weight initialisation, one of {INITS}: 'orthogonal' (gain sqrt(2) in hidden layers, "
        "0.01 on the policy head, 1 on the value head: A2C's and PPO's usual) or 'glorot' "
        "(Glorot uniform on every layer, Flux's Dense default); biases start at 0.",
        default="orthogonal",
    )
    optimizer: str = _doc(f"Optimiser, one of {OPTIMIZERS}.", default="adam")
    learning_rate: float = _doc(
        "Learning rate (Adam's default 1e-3 is the thesis's setting).", default=1e-3
    )
    anneal_learning_rate: bool = _doc(
        "Decay the learning rate linearly to 0 over the run.", default=False
    )
    adam_eps: float = _doc("Adam epsilon.", default=1e-8)
    rmsprop_alpha: float = _doc("RMSprop smoothing constant.", default=0.99)
    rmsprop_eps: float = _doc("RMSprop epsilon.", default=1e-5)
    gamma: float = _doc("Discount factor.", default=0.99)
    n_steps: int = _doc(
        "Rollout length: steps per env between updates. With advantage='full_return' it is "
        "the least number of steps per update, always extended to an episode's end.",
        default=10,
    )
    advantage: str = _doc(
        f"Advantage estimator, one of {ADVANTAGES}: 'gae' uses gae_lambda; 'n_step' bootstraps "
        "after return_steps steps (or at the rollout's end); 'full_return' is the Monte-Carlo "
        "return to the episode's end (REINFORCE with a learned baseline).",
        default="gae",
    )
    gae_lambda: float = _doc(
        "GAE lambda: 1.0 is the n-step return to the rollout's end (A2C), 0.0 one-step TD.",
        default=1.0,
    )
    return_steps: int | None = _doc(
        "Horizon of advantage='n_step'; None means the rollout's length.", default=None
    )
    bootstrap_truncated: bool = _doc(
        "Bootstrap a truncated episode (a time limit) from the value of its last observation, "
        "as gymnasium's truncation means; False ends its returns there as at a termination, "
        "as the thesis's lander did, which reported its 1,000-step limit as done.",
        default=True,
    )
    value_coef: float = _doc("Weight of the critic's loss.", default=0.5)
    entropy_coef: float = _doc("Weight of the entropy bonus.", default=0.001)
    max_grad_norm: float | None = _doc(
        "Clip the gradient's global L2 norm to this value; None disables clipping (the thesis "
        "names no clipping).",
        default=None,
    )
    normalize_advantage: bool = _doc(
        "Standardise the advantages of each minibatch (PPO's habit; off for A2C).", default=False
    )
    clip_range: float | None = _doc(
        "PPO's clipped surrogate with this epsilon; None is the plain policy gradient (A2C).",
        default=None,
    )
    clip_range_value: float | None = _doc(
        "Clip the value update to this distance from the rollout's values; None: no clipping.",
        default=None,
    )
    epochs: int = _doc("Passes over each rollout.", default=1)
    minibatches: int = _doc(
        "Minibatches per pass (the rollout is split evenly; at most n_steps x num_envs, and a "
        "whole-episode rollout shorter than this is split into one-sample minibatches).",
        default=1,
    )
    target_kl: float | None = _doc(
        "Stop a rollout's passes early once the approximate KL to the rollout's policy exceeds "
        "this; None: never.",
        default=None,
    )
    log_std_init: float = _doc(
        "Initial log standard deviation of the Gaussian policy (continuous actions).",
        default=0.0,
    )
    vector_mode: bool = _doc(
        "True: the critic has one value head per objective and the advantage is w . A. False: "
        "the critic learns the linearly scalarized return.",
        default=False,
    )
    backend: str = _doc(
        f"Gradient-step implementation, one of {BACKENDS}. 'numpy': the loss, its gradient and "
        "the optimiser in numpy on memory shared with the torch module (CPU only; several "
        "times faster for small networks). 'torch': autograd and torch.optim (any device). "
        "'auto': numpy on the CPU, torch elsewhere.",
        default="auto",
    )
    torch_threads: int = _doc(
        "torch.set_num_threads for the run; small nets are fastest on one thread.", default=1
    )

    def __post_init__(self) -> None:
        problems, need = self._checker()
        for name in ("actor_hidden_sizes", "critic_hidden_sizes"):
            sizes = getattr(self, name)
            need(len(sizes) > 0 and all(int(h) > 0 for h in sizes), name, "positive ints")
        need(self.activation in ACTIVATIONS, "activation", str(ACTIVATIONS))
        need(self.init in INITS, "init", str(INITS))
        need(self.optimizer in OPTIMIZERS, "optimizer", str(OPTIMIZERS))
        need(
            math.isfinite(self.learning_rate) and self.learning_rate > 0,
            "learning_rate",
            "a finite number > 0",
        )
        need(math.isfinite(self.gamma) and 0.0 <= self.gamma <= 1.0, "gamma", "0 <= gamma <= 1")
        need(self.n_steps >= 1, "n_steps", ">= 1")
        need(self.advantage in ADVANTAGES, "advantage", str(ADVANTAGES))
        need(0.0 <= self.gae_lambda <= 1.0, "gae_lambda", "0 <= gae_lambda <= 1")
        need(self.return_steps is None or self.return_steps >= 1, "return_steps", "None or >= 1")
        need(self.value_coef >= 0, "value_coef", ">= 0")
        need(self.entropy_coef >= 0, "entropy_coef", ">= 0")
        need(self.max_grad_norm is None or self.max_grad_norm > 0, "max_grad_norm", "None or > 0")
        need(self.clip_range is None or self.clip_range > 0, "clip_range", "None or > 0")
        need(
            self.clip_range_value is None or self.clip_range_value > 0,
            "clip_range_value",
            "None or > 0",
        )
        need(self.epochs >= 1, "epochs", ">= 1")
        need(self.minibatches >= 1, "minibatches", ">= 1")
        need(self.target_kl is None or self.target_kl > 0, "target_kl", "None or > 0")
        need(self.backend in BACKENDS, "backend", str(BACKENDS))
        need(self.torch_threads >= 1, "torch_threads", ">= 1")
        if problems:
            raise ValueError("invalid agent hyperparameters: " + "; ".join(problems))

    def num_envs_problem(self, num_envs: int) -> str | None:
        """Why this learner cannot train on ``num_envs`` parallel envs, or None if it can."""
        if self.advantage == "full_return":
            if num_envs == 1:
                return None
            return (
                f"advantage='full_return' trains on whole episodes of one env, got num_envs="
                f"{num_envs} (allowed: num_envs=1, or advantage='gae' / 'n_step')"
            )
        rollout = self.n_steps * num_envs
        if self.minibatches > rollout:
            return (
                f"minibatches={self.minibatches} is more than the {rollout} samples of a rollout "
                f"(n_steps={self.n_steps} x num_envs={num_envs}); allowed: 1 to {rollout}"
            )
        return None

    def scalarizer_problem(self, scalarizer: Any) -> str | None:
        """Why this learner cannot train with ``scalarizer``, or None if it can.

        A policy gradient needs the scalarized advantage, which is w . A only for a linear
        scalarizer; Chebyshev and lexicographic orderings have no such form.
        """
        if bool(getattr(scalarizer, "is_linear", False)):
            return None
        name = getattr(scalarizer, "name", scalarizer)
        return (
            f"on-policy actor-critic agents need a linear scalarizer (linear, gymnasium, "
            f"thesis); {name!r} is not linear: use a DQN-family preset in vector mode "
            "(dqn, double_dqn, pdqn, ...) for Chebyshev or lexicographic orderings"
        )


# Each preset names only what it changes from OnPolicyConfig's defaults (the thesis's A2C).
# ``num_envs`` is the run's number of parallel envs, which the preset recommends.
ON_POLICY_PRESETS: dict[str, dict[str, Any]] = {
    # The thesis: 16 envs, 10-step rollouts, Adam at its default rate, gamma 0.99, loss weights
    # 1.0 / 0.5 / 0.001, separate actor and critic, actions sampled from the softmax
    # (001:1025-1081), and the lander's time limit learned as terminal as the thesis's env
    # reported it.
    "a2c": {
        "num_envs": 16,
        "bootstrap_truncated": False,
        # small_net_model, which the thesis calls (001:1044-1046) but does not define; its only
        # definition, at an earlier commit of the thesis's code (JuliaRL d5b95da, shared.jl),
        # is 8-32-32-16-out with leaky ReLU and Glorot uniform weights.
        "actor_hidden_sizes": (32, 32, 16),
        "critic_hidden_sizes": (32, 32, 16),
        "activation": "leaky_relu",
        "init": "glorot",
    },
    # The course report's variants: one env, an update after every step (TD(0) critic), after
    # n steps (n-step return), or after each episode (the Monte-Carlo return).
    "ac_one_step": {"num_envs": 1, "n_steps": 1, "advantage": "n_step", "return_steps": 1},
    "ac_n_step": {"num_envs": 1, "n_steps": 5, "advantage": "n_step", "return_steps": None},
    "ac_full_return": {"num_envs": 1, "n_steps": 1, "advantage": "full_return"},
    # CleanRL's PPO defaults for classic control, but for three of its loss details: Adam's
    # epsilon (CleanRL 1e-5), the value loss's scale (CleanRL halves the squared error before
    # its 0.5) and its clipping (CleanRL's is on: the larger of the clipped and unclipped
    # errors). paper_figs/cleanrl.py sets the first two for CleanRL's table.
    "ppo": {
        "num_envs": 4,
        "n_steps": 128,
        "learning_rate": 2.5e-4,
        "anneal_learning_rate": True,
        "gae_lambda": 0.95,
        "clip_range": 0.2,
        "epochs": 4,
        "minibatches": 4,
        "entropy_coef": 0.01,
        "normalize_advantage": True,
        "max_grad_norm": 0.5,
    },
}

ON_POLICY_DESCRIPTIONS: dict[str, str] = {
    "a2c": "synchronous advantage actor-critic, the thesis's settings (16 envs, 10-step rollouts, "
    "32-32-16 leaky ReLU)",
    "ac_one_step": "one-step actor-critic: TD(0) critic target, an update every step",
    "ac_n_step": "n-step actor-critic: an update every n = n_steps steps (default 5), each "
    "step's return bootstrapped at the rollout's end (return_steps fixes the horizon instead)",
    "ac_full_return": "full-return actor-critic: REINFORCE with a learned baseline, per episode",
    "ppo": "PPO: clipped surrogate, GAE(0.95), 4 epochs of 4 minibatches (CleanRL's "
    "classic-control rollout and update sizes)",
}
