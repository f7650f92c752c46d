"""Every hyperparameter of the deterministic actor-critic core (DDPG, and TD3 as its options),
documented, with the presets that reproduce CleanRL, Lillicrap et al. (2016) and TD3.

Where the two DDPG presets differ:

| setting | ``ddpg`` (CleanRL) | ``ddpg_lillicrap`` (Lillicrap et al., 2016, section 7) |
|---|---|---|
| Adam learning rate | 3e-4, actor and critic | actor 1e-4, critic 1e-3 |
| critic L2 weight decay | 0 | 1e-2 |
| batch | 256 | 64 |
| tau | 0.005 | 0.001 |
| exploration | Gaussian, std 0.1 | Ornstein-Uhlenbeck, theta 0.15, sigma 0.2 |
| networks | 256-256, action at the critic's input | 400-300, action at the critic's 2nd layer |
| output layers | torch's default initialisation | uniform in +-3e-3 |
| warm-up, actor delay | 25k random steps, actor every 2 critic steps | one batch, every step |

The paper's learning rates are 1e-4 for the actor and 1e-3 for the critic; CleanRL's DDPG page
quotes them the other way round, and this preset follows the paper. Both keep replay 1e6 and
gamma 0.99. The paper's batch normalisation is not implemented.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from morl.agents.hyperparameters import BACKENDS, Hyperparameters, _doc

EXPLORATION_NOISES = ("gaussian", "ornstein_uhlenbeck")
GREEDY_ACTORS = ("online", "target")
NUMPY_AUTO_MAX_WIDTH = 128  # the widest hidden layer for which 'auto' picks numpy (measured)


@dataclass(frozen=True)
class DDPGConfig(Hyperparameters):
    """Hyperparameters of the DDPG/TD3 learner; the defaults are CleanRL's DDPG.

    Actions are learned in [-1, 1] per dimension (the actor ends in tanh) and scaled to the
    env's Box bounds only when handed to the env, so every noise scale below is in units of half
    the action range, as in CleanRL.
    """

    actor_hidden_sizes: tuple[int, ...] = _doc(
        "Widths of the actor's hidden ReLU layers.", default=(256, 256)
    )
    critic_hidden_sizes: tuple[int, ...] = _doc(
        "Widths of each critic's hidden ReLU layers.", default=(256, 256)
    )
    critic_action_layer: int = _doc(
        "Where the action enters the critic: 0 concatenates it with the observation (CleanRL), "
        "1 with the first hidden layer's output (Lillicrap et al.).",
        default=0,
    )
    final_layer_init: float | None = _doc(
        "Initialise the output layers' weights and biases uniformly in [-x, x] (Lillicrap et "
        "al.: 3e-3); None keeps torch's default fan-in initialisation.",
        default=None,
    )
    actor_learning_rate: float = _doc("Adam learning rate of the actor.", default=3e-4)
    critic_learning_rate: float = _doc("Adam learning rate of the critic(s).", default=3e-4)
    anneal_learning_rate: bool = _doc(
        "Decay both learning rates linearly to 0 over the run (by environment steps), as "
        "rl-zoo's lin_ schedules do.",
        default=False,
    )
    critic_weight_decay: float = _doc(
        "L2 weight decay of the critic (Lillicrap et al.: 1e-2).", default=0.0
    )
    adam_eps: float = _doc("Adam epsilon.", default=1e-8)
    gamma: float = _doc("Discount factor.", default=0.99)
    n_step: int = _doc(
        "Multi-step returns: each stored transition sums n discounted rewards and bootstraps "
        "from the n-th next state with gamma^n (0 when the episode terminated within the n "
        "steps; a truncated one bootstraps from its last state). 1 is one-step DDPG/TD3.",
        default=1,
    )
    tau: float = _doc(
        "Polyak rate of the target networks: target <- tau * online + (1 - tau) * target, "
        "after each actor update. 1.0 copies.",
        default=0.005,
    )
    batch_size: int = _doc("Transitions per gradient step.", default=256)
    buffer_size: int | None = _doc(
        "Replay capacity in transitions; None means the run's length in steps.",
        default=1_000_000,
    )
    learning_starts: int = _doc(
        "Transitions taken with uniformly random actions before the first gradient step.",
        default=25_000,
    )
    train_every: int = _doc(
        "Environment transitions per round of gradient steps (counted over all envs).",
        default=1,
    )
    gradient_steps: int = _doc("Critic gradient steps per round.", default=1)
    policy_delay: int = _doc(
        "Critic steps per actor step; the target networks move with the actor. CleanRL's DDPG "
        "and TD3 use 2; Lillicrap et al. 1.",
        default=2,
    )
    exploration: str = _doc(
        f"Exploration noise added to the actor's action, one of {EXPLORATION_NOISES}.",
        default="gaussian",
    )
    exploration_noise: float = _doc(
        "Scale of the exploration noise: the Gaussian's standard deviation, or the "
        "Ornstein-Uhlenbeck process's sigma.",
        default=0.1,
    )
    ou_theta: float = _doc("Mean reversion of the Ornstein-Uhlenbeck noise.", default=0.15)
    ou_dt: float = _doc("Time step of the Ornstein-Uhlenbeck noise.", default=1e-2)
    twin_critics: bool = _doc(
        "TD3's clipped double Q: two critics, each trained towards the smaller target.",
        default=False,
    )
    target_policy_noise: float = _doc(
        "TD3's target policy smoothing: the standard deviation of the Gaussian noise added to "
        "the target actor's action; 0 disables it.",
        default=0.0,
    )
    target_noise_clip: float = _doc("Clip the target policy noise to [-c, c].", default=0.5)
    max_grad_norm: float | None = _doc(
        "Clip each network's gradient L2 norm to this value; None disables clipping.",
        default=None,
    )
    greedy_actor: str = _doc(
        f"The actor the greedy (evaluation) policy acts with, one of {GREEDY_ACTORS}: 'online', "
        "the one being trained, or 'target', the Polyak average of its recent weights (tau "
        "above), which is steadier between gradient steps (weight averaging for a final "
        "policy, as in Nikishin et al., 2018). Exploration always uses the online actor.",
        default="online",
    )
    vector_mode: bool = _doc(
        "True: the critic has one output per objective and the actor maximises w . Q. False: "
        "the critic learns the linearly scalarized return.",
        default=False,
    )
    backend: str = _doc(
        f"Gradient-step implementation, one of {BACKENDS}. 'numpy': the losses, their "
        "gradients and Adam in numpy on memory shared with the torch modules (CPU only; several "
        "times faster for small networks, where torch's per-operator cost dominates). 'torch': "
        "autograd and torch.optim (any device; faster for wide networks, whose matmuls "
        f"dominate). 'auto': numpy on the CPU when every hidden layer is at most "
        f"{NUMPY_AUTO_MAX_WIDTH} wide, else torch.",
        default="auto",
    )
    torch_threads: int = _doc(
        "torch.set_num_threads for the run (2 uses this machine's second core for the matmuls).",
        default=1,
    )

    def __post_init__(self) -> None:
        problems, need = self._checker()
        for name in ("actor_hidden_sizes", "critic_hidden_sizes"):
            sizes = getattr(self, name)
            need(len(sizes) > 0 and all(int(h) > 0 for h in sizes), name, "positive ints")
        need(
            0 <= self.critic_action_layer <= len(self.critic_hidden_sizes) - 1,
            "critic_action_layer",
            f"0 to {len(self.critic_hidden_sizes) - 1}, a hidden layer's index",
        )
        need(
            self.final_layer_init is None or self.final_layer_init > 0,
            "final_layer_init",
            "None or > 0",
        )
        for name in ("actor_learning_rate", "critic_learning_rate"):
            rate = getattr(self, name)
            need(math.isfinite(rate) and rate > 0, name, "a finite number > 0")
        need(self.critic_weight_decay >= 0, "critic_weight_decay", ">= 0")
        need(self.adam_eps > 0, "adam_eps", "> 0")
        need(math.isfinite(self.gamma) and 0.0 <= self.gamma <= 1.0, "gamma", "0 <= gamma <= 1")
        need(0.0 < self.tau <= 1.0, "tau", "0 < tau <= 1")
        need(self.n_step >= 1, "n_step", "an integer >= 1")
        need(self.batch_size >= 1, "batch_size", ">= 1")
        need(self.buffer_size is None or self.buffer_size >= 1, "buffer_size", "None or >= 1")
        need(self.learning_starts >= 0, "learning_starts", ">= 0")
        need(self.train_every >= 1, "train_every", ">= 1")
        need(self.gradient_steps >= 1, "gradient_steps", ">= 1")
        need(self.policy_delay >= 1, "policy_delay", ">= 1")
        need(self.exploration in EXPLORATION_NOISES, "exploration", str(EXPLORATION_NOISES))
        need(self.greedy_actor in GREEDY_ACTORS, "greedy_actor", str(GREEDY_ACTORS))
        for name in ("exploration_noise", "target_policy_noise", "target_noise_clip"):
            value = getattr(self, name)
            need(math.isfinite(value) and value >= 0, name, "a finite number >= 0")
        need(self.ou_theta >= 0, "ou_theta", ">= 0")
        need(self.ou_dt > 0, "ou_dt", "> 0")
        need(self.max_grad_norm is None or self.max_grad_norm > 0, "max_grad_norm", "None or > 0")
        need(self.torch_threads >= 1, "torch_threads", ">= 1")
        need(self.backend in BACKENDS, "backend", str(BACKENDS))
        if problems:
            raise ValueError("invalid agent hyperparameters: " + "; ".join(problems))

    def numpy_by_default(self) -> bool:
        """``backend: auto`` takes numpy on the CPU up to ``NUMPY_AUTO_MAX_WIDTH`` wide."""
        widest = max((*self.actor_hidden_sizes, *self.critic_hidden_sizes))
        return widest <= NUMPY_AUTO_MAX_WIDTH

    def scalarizer_problem(self, scalarizer: Any) -> str | None:
        """Why this learner cannot train with ``scalarizer``, or None if it can.

        The actor ascends the gradient of the scalarized critic. For a linear scalarizer that is
        w . Q, the value of the scalarized return; a Chebyshev or lexicographic ordering of Q
        is not the value of any return the actor could be trained towards.
        """
        if bool(getattr(scalarizer, "is_linear", False)):
            return None
        name = getattr(scalarizer, "name", scalarizer)
        return (
            f"DDPG/TD3 agents need a linear scalarizer (linear, gymnasium, thesis); {name!r} is "
            "not linear: use a linear weighting here, or a DQN-family preset in vector mode "
            "(dqn, pdqn, ...) on a discrete env for Chebyshev or lexicographic orderings"
        )


_TD3 = {"twin_critics": True, "target_policy_noise": 0.2, "target_noise_clip": 0.5}
# rl-zoo's LunarLanderContinuous settings for SB3's DDPG and TD3 (whose defaults are 400-300
# nets, Adam 1e-3, batch 256, tau 0.005, one gradient step per transition).
_ZOO_LANDER = {
    "actor_hidden_sizes": (400, 300),
    "critic_hidden_sizes": (400, 300),
    "actor_learning_rate": 1e-3,
    "critic_learning_rate": 1e-3,
    "gamma": 0.98,
    "buffer_size": 200_000,
    "learning_starts": 10_000,
    "exploration_noise": 0.1,
}

# The lander preset for a working session: TD3 with the zoo's learning rate, discount and
# warm-up on 128-128 nets and batches of 128, which the numpy step trains several times faster
# than torch does (see benchmarks/RESULTS.md).
_TD3_LANDER = {
    **_TD3,
    **_ZOO_LANDER,
    "actor_hidden_sizes": (128, 128),
    "critic_hidden_sizes": (128, 128),
    "batch_size": 128,
}

# Each preset names only what it changes from DDPGConfig's defaults (CleanRL's DDPG).
DDPG_PRESETS: dict[str, dict[str, Any]] = {
    "ddpg": {},
    # Lillicrap et al. (2016), section 7: Adam 1e-4 (actor) and 1e-3 (critic), critic L2 decay
    # 1e-2, gamma 0.99, tau 0.001, 400-300 ReLU nets with the action entering the critic's
    # second layer, output layers initialised in +-3e-3, batch 64, replay 1e6, OU noise with
    # theta 0.15 and sigma 0.2. The paper names no warm-up: learning starts with one batch.
    # (Its batch normalisation is not implemented.)
    "ddpg_lillicrap": {
        "actor_hidden_sizes": (400, 300),
        "critic_hidden_sizes": (400, 300),
        "critic_action_layer": 1,
        "final_layer_init": 3e-3,
        "actor_learning_rate": 1e-4,
        "critic_learning_rate": 1e-3,
        "critic_weight_decay": 1e-2,
        "tau": 0.001,
        "batch_size": 64,
        "learning_starts": 64,
        "policy_delay": 1,
        "exploration": "ornstein_uhlenbeck",
        "exploration_noise": 0.2,
    },
    "td3": dict(_TD3),
    "ddpg_zoo_lander": {**_ZOO_LANDER, "policy_delay": 1},
    "td3_zoo_lander": {**_ZOO_LANDER, **_TD3},
    "td3_lander": dict(_TD3_LANDER),
    # td3_lander with 3-step returns and gamma 0.99: the landing bonus, which comes about 25
    # steps after touchdown (once the lander is at rest), reaches the touchdown's actions in
    # fewer backups (benchmarks/RESULTS.md, "DDPG and TD3", the settings tried).
    "td3_lander_nstep": {**_TD3_LANDER, "gamma": 0.99, "n_step": 3},
    # The same without twin critics (one critic; target smoothing and delayed actor updates
    # kept): TD3's clipped double Q keeps some seeds hovering over the pad to the end of the
    # run, which a single critic does not. Its greedy policy acts with the target actor, whose
    # Polyak-averaged weights end the run steadier than the online actor's (benchmarks/
    # RESULTS.md, "DDPG and TD3").
    "ddpg_lander_nstep": {
        **_TD3_LANDER,
        "gamma": 0.99,
        "n_step": 3,
        "twin_critics": False,
        "greedy_actor": "target",
    },
}

DDPG_DESCRIPTIONS: dict[str, str] = {
    "ddpg": "DDPG with CleanRL's defaults (256-256, Adam 3e-4, batch 256, tau 0.005, Gaussian "
    "noise 0.1, actor every 2 critic steps)",
    "ddpg_lillicrap": "DDPG with Lillicrap et al. (2016)'s settings (400-300, Adam 1e-4/1e-3, "
    "batch 64, tau 0.001, Ornstein-Uhlenbeck noise)",
    "td3": "TD3: DDPG plus twin critics, target policy smoothing and delayed actor updates "
    "(CleanRL's defaults)",
    "ddpg_zoo_lander": "DDPG with rl-zoo's LunarLanderContinuous settings (400-300, Adam 1e-3, "
    "gamma 0.98, 10k warm-up)",
    "td3_zoo_lander": "TD3 with rl-zoo's LunarLanderContinuous settings (400-300, Adam 1e-3, "
    "gamma 0.98, 10k warm-up)",
    "td3_lander": "TD3 for the continuous lander in a working session: 128-128 nets, batch 128, "
    "with rl-zoo's Adam 1e-3, gamma 0.98 and 10k warm-up",
    "td3_lander_nstep": "td3_lander with 3-step returns and gamma 0.99",
    "ddpg_lander_nstep": "td3_lander_nstep with one critic (target smoothing and delayed "
    "actor updates kept) and the target actor as its greedy policy: the continuous lander's "
    "preset that lands within 150k steps",
}
