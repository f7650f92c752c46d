"""Every hyperparameter of the DQN-family learner, documented, with overrides by name."""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from typing import Any

from morl.agents.hyperparameters import BACKENDS, Hyperparameters, _doc

EPSILON_SCHEDULES = ("exponential", "asymptotic", "linear", "per_episode")
PRIORITY_SOURCES = ("td_error", "td_loss")
LOSSES = ("huber", "mse")
PRIORITY_METRICS = ("auto", "scalarized", "utility", "norm")
INITS = ("glorot", "torch")


@dataclass(frozen=True)
class DQNConfig(Hyperparameters):
    """Hyperparameters of the off-policy learner. The defaults are the thesis's lander network,
    optimiser, batch, replay and clocks; its exploration schedule, BasicDQN's update every step
    and PDQN's priorities are the basic_dqn, dqn and pdqn presets' (morl.agents.dqn.presets)."""

    hidden_sizes: tuple[int, ...] = _doc(
        "Widths of the hidden layers of the Q-network MLP.", default=(64, 64, 32)
    )
    leaky_relu_slope: float = _doc("Negative slope of the leaky ReLU activations.", default=0.01)
    init: str = _doc(
        f"Initialisation of the Q-network's linear layers, one of {INITS}: 'glorot' (Glorot "
        "uniform weights, zero biases; the thesis's Keras default) or 'torch' (PyTorch's own "
        "nn.Linear default, which stable-baselines3's networks keep and so rl-zoo's tuned "
        "settings were found with).",
        default="glorot",
    )
    dueling: bool = _doc(
        "Dueling head: Q = V + A - mean(A), with separate value and advantage outputs.",
        default=False,
    )
    learning_rate: float = _doc("Adam learning rate.", default=1e-3)
    anneal_learning_rate: bool = _doc(
        "Decay the learning rate linearly to 0 over the run (by environment steps), as "
        "rl-zoo's lin_ schedules do.",
        default=False,
    )
    adam_eps: float = _doc("Adam epsilon (numerical floor of the denominator).", default=1e-8)
    gamma: float = _doc("Discount factor.", default=0.99)
    objective_gammas: tuple[float, ...] | None = _doc(
        "Vector mode only: one discount factor per objective, in the env's reward order, "
        "replacing gamma for each objective's values; None: gamma for every objective. "
        "An objective left undiscounted (1.0) has values that read as its expected end "
        "reward however far the end is, but its backups no longer contract: on the lander "
        "the landing values drifted outside the returns' range (benchmarks/RESULTS.md, 'An "
        "undiscounted landing objective'). Evaluations still record each objective's "
        "return discounted by gamma.",
        default=None,
    )
    batch_size: int = _doc("Transitions per gradient step.", default=64)
    buffer_size: int | None = _doc(
        "Replay capacity in transitions; None means the run's length in steps.", default=None
    )
    learning_starts: int = _doc(
        "Transitions collected before the first gradient step.", default=100
    )
    random_steps: int = _doc(
        "Transitions at the start taken with uniformly random actions (epsilon 1), whatever "
        "the epsilon schedule says: TF-Agents' initial collect with a random policy. 0: none.",
        default=0,
    )
    train_every: int = _doc(
        "Environment transitions per gradient step (with several envs, counted over all).",
        default=4,
    )
    gradient_steps: int = _doc("Gradient steps each time training is due.", default=1)
    use_target_network: bool = _doc(
        "Bootstrap from a separate target network; False bootstraps from the online network "
        "itself (the BasicDQN of the thesis).",
        default=True,
    )
    target_update_every: int = _doc(
        "Environment transitions between target-network updates (hard or soft).", default=100
    )
    tau: float = _doc(
        "Target update rate, applied every target_update_every transitions: 1.0 copies the "
        "online weights (hard update); below 1 blends them in (soft/Polyak update, target <- "
        "tau*online + (1-tau)*target). A soft update every step is target_update_every=1 with "
        "a small tau such as 0.005.",
        default=1.0,
    )
    double_q: bool = _doc(
        "Double Q-learning: the online network picks the next action, the target network "
        "values it.",
        default=False,
    )
    n_step: int = _doc("Length of the multi-step return (1 = one-step TD).", default=1)
    action_gap: float = _doc(
        "Advantage learning (Bellemare et al. 2016), 0 <= alpha < 1: the TD target of (s, a) "
        "loses alpha * (Q(s, a*) - Q(s, a)), with a* the greedy action at s and both values from "
        "the bootstrap network. At its fixed point each action's gap to a* is its one-step gap "
        "divided by 1 - alpha. Where a control step is short the true gaps are small, and "
        "estimation noise can decide the greedy action; 0 is plain Q-learning. Under argmax "
        "and linear scalarizers the greedy policy is kept. In vector mode a* is the "
        "scalarizer's choice and each objective's value is corrected, so under a rule with "
        "slack or thresholds the widened gaps meet an unchanged slack: a slack s acts as about "
        "s * (1 - alpha) on one-step gaps, and the rule's choices can change.",
        default=0.0,
    )
    loss: str = _doc(f"TD loss, one of {LOSSES} (Huber with delta 1).", default="huber")
    bootstrap_gradient: bool = _doc(
        "Without a target network: let the gradient flow through the bootstrap term "
        "max_a Q(s', a) too (a residual gradient), as ReinforcementLearning.jl's BasicDQNLearner "
        "does, which computes it inside its gradient; False is the usual semi-gradient.",
        default=False,
    )
    bootstrap_truncated: bool = _doc(
        "Bootstrap the target of a transition whose episode was truncated (a time limit), as "
        "gymnasium's truncation means; False treats it as terminal, as the thesis's lander "
        "did, which reported its 1,000-step limit as done.",
        default=True,
    )
    max_grad_norm: float | None = _doc(
        "Clip the gradient's global L2 norm to this value; None disables clipping.", default=None
    )
    epsilon_start: float = _doc("Exploration rate at the first step.", default=1.0)
    epsilon_end: float = _doc("Final exploration rate.", default=0.01)
    epsilon_decay_steps: int = _doc(
        "Transitions over which epsilon goes from start to end.", default=3000
    )
    epsilon_schedule: str = _doc(
        f"Epsilon decay, one of {EPSILON_SCHEDULES}: exponential multiplies by a constant factor "
        "each step so that it reaches the end value at epsilon_decay_steps; asymptotic is "
        "end + (start - end) * exp(-t / epsilon_decay_steps) after t transitions, which "
        "approaches the end value without reaching it (ReinforcementLearning.jl's "
        "EpsilonGreedyExplorer of kind :exp, the thesis's; 0.374 at t = epsilon_decay_steps "
        "from 1 to 0.01); linear interpolates; per_episode multiplies by epsilon_decay at every "
        "episode's end (over all envs), down to the end value, as the classic DQN tutorials do.",
        default="exponential",
    )
    epsilon_decay: float = _doc(
        "The per_episode schedule's factor per finished episode.", default=0.995
    )
    prioritized: bool = _doc(
        "Proportional prioritized replay (sum tree); new transitions get the maximum priority.",
        default=False,
    )
    priority_alpha: float = _doc(
        "PER exponent: sampling probability ~ priority**alpha.", default=0.6
    )
    priority_beta_start: float = _doc(
        "PER importance-sampling exponent at the start; annealed linearly to priority_beta_end "
        "at the run's end.",
        default=0.4,
    )
    priority_eps: float = _doc(
        "Added to each priority so that no transition has zero priority.", default=1e-6
    )
    priority_source: str = _doc(
        f"What a replayed transition's priority is, one of {PRIORITY_SOURCES}: 'td_error' its "
        "absolute TD error (Schaul et al. 2016); 'td_loss' its own TD loss, unreduced (the "
        "Huber or squared error of loss; ReinforcementLearning.jl's PrioritizedDQNLearner with "
        "the thesis's huber_loss_unreduced). Either plus priority_eps, to the power "
        "priority_alpha, is the sampling weight. In vector mode both start from "
        "priority_metric's error.",
        default="td_error",
    )
    priority_initial: float | None = _doc(
        "Sampling weight of a new transition until it is first replayed: None gives it the "
        "largest priority seen so far, to the power priority_alpha (Schaul et al.); a number "
        "gives every new transition that weight (ReinforcementLearning.jl's default_priority, "
        "100).",
        default=None,
    )
    priority_stratified: bool = _doc(
        "Draw a prioritized minibatch stratified, one transition from each of batch_size "
        "equal slices of the total priority (Schaul et al.); False draws each independently "
        "(with replacement), as ReinforcementLearning.jl does. Each draw has the same "
        "probability either way; stratifying spreads a batch over the priorities.",
        default=True,
    )
    priority_beta_end: float = _doc(
        "PER importance-sampling exponent at the run's end, annealed linearly from "
        "priority_beta_start; equal values keep it fixed (ReinforcementLearning.jl: 0.5).",
        default=1.0,
    )
    priority_metric: str = _doc(
        f"Priority in vector mode, one of {PRIORITY_METRICS}. 'scalarized': |w . delta| "
        "(linear scalarizers only; equals the scalar-mode TD error). 'utility': |u(target) - "
        "u(Q(s,a))| (scalarizers with a utility). 'norm': the L2 norm of the vector TD error. "
        "'auto': scalarized for a linear scalarizer, else norm, because a non-linear utility "
        "difference can vanish while some objective's error is still large.",
        default="auto",
    )
    vector_mode: bool | None = _doc(
        "True: vector Q (A x d outputs, the scalarizer's best picks actions). False: scalar Q on "
        "linearly scalarized rewards. None: scalar for linear scalarizers, vector otherwise.",
        default=None,
    )
    backend: str = _doc(
        f"Gradient-step implementation, one of {BACKENDS}. 'numpy': the forward/backward pass "
        "and Adam in numpy on memory shared with the torch module (CPU only; several times "
        "faster for small nets). 'torch': autograd and torch.optim.Adam (any device). 'auto': "
        "numpy on the CPU, torch elsewhere.",
        default="auto",
    )
    torch_threads: int = _doc(
        "torch.set_num_threads for the run; small nets are fastest on one thread.", default=1
    )
    envelope: bool = _doc(
        "Envelope Q-learning (Yang et al., 2019): one network Q(s, w) conditioned on the linear "
        "weights w (the observation and w, concatenated, are its input; vector outputs), trained "
        "for all w at once with the envelope target, so that one run holds a policy for every "
        "w. It acts under weights drawn uniformly from the simplex at each episode start; the "
        "run's linear scalarizer is its default preference (evaluation, render). Torch backend.",
        default=False,
    )
    envelope_weights: int = _doc(
        "Envelope: weights drawn (uniformly from the simplex) for each gradient step; each "
        "replayed transition is learned under every one of them, and its target maximises "
        "w . Q(s', a, w') over the actions a and these weights w'.",
        default=4,
    )
    homotopy_start: float = _doc(
        "Envelope: weight lambda of the scalar loss |w . (y - Q)| against the vector loss "
        "(1 - lambda) at the first step; annealed linearly to homotopy_end.",
        default=0.0,
    )
    homotopy_end: float = _doc("Envelope: lambda at the end of the annealing.", default=1.0)
    homotopy_steps: int | None = _doc(
        "Envelope: transitions over which lambda is annealed; None means the run's length.",
        default=None,
    )
    gpi_ls: bool = _doc(
        "GPI-LS (Alegre et al., AAMAS 2023): a weight-conditioned Q(s, w) as envelope's, "
        "trained round by round on the weights that linear support proposes (each round the "
        "corner weight where the GPI policy of the weights learned so far gains most over "
        "their partial convex coverage set), acting by generalized policy improvement over "
        "those weights' policies. The run's linear scalarizer is its default preference. "
        "Torch backend.",
        default=False,
    )
    steps_per_weight: int = _doc(
        "GPI-LS: environment transitions per round, each round learning one proposed weight "
        "(morl-baselines' timesteps_per_iter).",
        default=10000,
    )
    weight_budget: int | None = _doc(
        "GPI-LS: rounds, and so weights proposed, at most; None means as many as the run's "
        "steps hold (total steps // steps_per_weight). Steps beyond the last round go on "
        "training on its weights.",
        default=None,
    )
    gpi_eval_episodes: int = _doc(
        "GPI-LS: greedy episodes per weight when the GPI policy's values at the corner weights "
        "and at a round's weights are measured (discounted by gamma).",
        default=5,
    )
    gpi_corner_weights: int = _doc(
        "GPI-LS: besides the proposed weight and those of the CCS, how many of the next "
        "corner weights in the queue a round also trains on (each episode acts under one of "
        "them, drawn at its start).",
        default=4,
    )

    def __post_init__(self) -> None:
        problems, need = self._checker()
        self._check_ranges(need)
        problems.extend(self._conflicts())
        if problems:
            raise ValueError("invalid agent hyperparameters: " + "; ".join(problems))

    def _check_ranges(self, need: Any) -> None:
        """Each setting on its own: within its range, or one of its allowed values."""
        need(
            len(self.hidden_sizes) > 0 and all(int(h) > 0 for h in self.hidden_sizes),
            "hidden_sizes",
            "a non-empty list of positive ints",
        )
        need(
            math.isfinite(self.learning_rate) and self.learning_rate > 0,
            "learning_rate",
            "a finite number > 0",
        )
        need(math.isfinite(self.gamma) and 0.0 <= self.gamma <= 1.0, "gamma", "0 <= gamma <= 1")
        need(
            self.objective_gammas is None
            or (
                isinstance(self.objective_gammas, list | tuple)
                and len(self.objective_gammas) > 0
                and all(
                    isinstance(g, numbers.Real)
                    and not isinstance(g, bool)
                    and math.isfinite(g)
                    and 0.0 <= g <= 1.0
                    for g in self.objective_gammas
                )
            ),
            "objective_gammas",
            "None or a non-empty list of discounts, each 0 <= gamma <= 1",
        )
        need(self.batch_size >= 1, "batch_size", ">= 1")
        need(self.buffer_size is None or self.buffer_size >= 1, "buffer_size", "None or >= 1")
        need(self.learning_starts >= 0, "learning_starts", ">= 0")
        need(self.random_steps >= 0, "random_steps", ">= 0")
        need(self.train_every >= 1, "train_every", ">= 1")
        need(self.gradient_steps >= 1, "gradient_steps", ">= 1")
        need(self.target_update_every >= 1, "target_update_every", ">= 1")
        need(0.0 < self.tau <= 1.0, "tau", "0 < tau <= 1")
        need(self.n_step >= 1, "n_step", ">= 1")
        need(self.loss in LOSSES, "loss", str(LOSSES))
        need(self.init in INITS, "init", str(INITS))
        need(self.max_grad_norm is None or self.max_grad_norm > 0, "max_grad_norm", "None or > 0")
        need(0.0 <= self.epsilon_end <= 1.0, "epsilon_end", "0..1")
        need(0.0 <= self.epsilon_start <= 1.0, "epsilon_start", "0..1")
        need(self.epsilon_decay_steps >= 1, "epsilon_decay_steps", ">= 1")
        need(self.epsilon_schedule in EPSILON_SCHEDULES, "epsilon_schedule", str(EPSILON_SCHEDULES))
        need(0.0 < self.epsilon_decay <= 1.0, "epsilon_decay", "0 < epsilon_decay <= 1")
        need(self.priority_alpha >= 0, "priority_alpha", ">= 0")
        need(0.0 <= self.priority_beta_start <= 1.0, "priority_beta_start", "0..1")
        need(self.priority_eps > 0, "priority_eps", "> 0")
        need(self.priority_source in PRIORITY_SOURCES, "priority_source", str(PRIORITY_SOURCES))
        need(
            self.priority_initial is None
            or (math.isfinite(self.priority_initial) and self.priority_initial > 0),
            "priority_initial",
            "None or a finite number > 0",
        )
        need(0.0 <= self.priority_beta_end <= 1.0, "priority_beta_end", "0..1")
        need(self.priority_metric in PRIORITY_METRICS, "priority_metric", str(PRIORITY_METRICS))
        need(self.backend in BACKENDS, "backend", str(BACKENDS))
        need(self.torch_threads >= 1, "torch_threads", ">= 1")
        need(self.envelope_weights >= 1, "envelope_weights", ">= 1")
        need(0.0 <= self.homotopy_start <= 1.0, "homotopy_start", "0..1")
        need(0.0 <= self.homotopy_end <= 1.0, "homotopy_end", "0..1")
        need(
            self.homotopy_steps is None or self.homotopy_steps >= 1,
            "homotopy_steps",
            "None or >= 1",
        )
        need(self.steps_per_weight >= 1, "steps_per_weight", ">= 1")
        need(
            self.weight_budget is None or self.weight_budget >= 1,
            "weight_budget",
            "None (as many rounds as the steps hold) or an integer >= 1",
        )
        need(self.gpi_eval_episodes >= 1, "gpi_eval_episodes", ">= 1")
        need(self.gpi_corner_weights >= 0, "gpi_corner_weights", ">= 0")

    def _conflicts(self) -> list[str]:
        """Settings that contradict one another, or that would silently do nothing."""
        problems: list[str] = []
        if self.envelope and self.gpi_ls:
            problems.append(
                "envelope and gpi_ls are two multi-policy methods of the one weight-conditioned "
                "network (allowed: one of them true)"
            )
        if self.weight_conditioned:
            if self.backend == "numpy":
                problems.append(
                    f"backend='numpy' does not implement {self.multi_policy_method}'s "
                    "weight-conditioned network (allowed: backend='torch' or 'auto')"
                )
            if self.vector_mode is False:
                problems.append(
                    f"{self.multi_policy_method}=True learns vector Q-values, but "
                    "vector_mode=False (allowed: vector_mode=true or none)"
                )
        method = self.multi_policy_method
        if not (isinstance(self.action_gap, (int, float)) and 0.0 <= self.action_gap < 1.0):
            problems.append(
                f"action_gap={self.action_gap!r} is not allowed; expected a number with "
                "0 <= action_gap < 1 (0: plain Q-learning)"
            )
        elif self.action_gap and method:
            problems.append(
                f"action_gap applies to the DQN target, which {method}'s target replaces "
                f"(allowed: action_gap=0 with {method}=true)"
            )
        if self.objective_gammas is not None and method:
            problems.append(
                f"objective_gammas applies to the DQN target, which {method}'s target replaces "
                f"(allowed: objective_gammas=none with {method}=true)"
            )
        # Options that would silently do nothing are mistakes worth reporting.
        if self.bootstrap_gradient:
            if self.weight_conditioned or self.action_gap:
                problems.append(
                    "bootstrap_gradient=True is BasicDQN's residual gradient through the plain "
                    "Q-learning target; envelope's and gpi_ls's targets and action_gap's gap "
                    "term have none (allowed: bootstrap_gradient=false with envelope, gpi_ls or "
                    "action_gap)"
                )
            if self.use_target_network:
                problems.append(
                    "bootstrap_gradient=True lets the gradient flow through the online "
                    "network's bootstrap, but use_target_network=True bootstraps from the "
                    "target (allowed: use_target_network=false, or bootstrap_gradient=false)"
                )
        if not self.use_target_network:
            if self.double_q:
                problems.append(
                    "double_q=True needs a target network, but use_target_network=False "
                    "(allowed: set use_target_network=true, or double_q=false)"
                )
            if self.tau != 1.0:
                problems.append(
                    f"tau={self.tau!r} sets the target-network update, but "
                    "use_target_network=False (allowed: tau=1.0, or use_target_network=true)"
                )
        return problems

    @property
    def weight_conditioned(self) -> bool:
        """Whether the network is Q(s, w), conditioned on linear weights (envelope, gpi_ls)."""
        return self.envelope or self.gpi_ls

    @property
    def multi_policy_method(self) -> str | None:
        """'envelope' or 'gpi_ls' where one is on, else None."""
        return "envelope" if self.envelope else "gpi_ls" if self.gpi_ls else None

    def uses_vector_mode(self, scalarizer: Any) -> bool:
        """Whether this config learns vector Q-values with ``scalarizer`` (see vector_mode)."""
        if self.vector_mode is not None:
            return self.vector_mode
        return self.weight_conditioned or not bool(getattr(scalarizer, "is_linear", False))

    def scalarizer_problem(self, scalarizer: Any) -> str | None:
        """Why these hyperparameters cannot train with ``scalarizer``, or None if they can.

        Checked before anything runs (by the learner, and by study validation for every
        agent x scalarizer pair): scalar mode and the 'scalarized' priority need a linear
        scalarizer, and the 'utility' priority needs a scalarizer with a utility.
        """
        name = getattr(scalarizer, "name", scalarizer)
        is_linear = bool(getattr(scalarizer, "is_linear", False))
        vector = self.uses_vector_mode(scalarizer)
        if self.weight_conditioned and not is_linear:
            return (
                f"{self.multi_policy_method} learns the policies of linear weights; {name!r} is "
                "not linear: use "
                "a linear scalarizer (its weights are the default preference), or a vector-mode "
                "DQN preset (dqn, pdqn, ...) for Chebyshev or lexicographic orderings"
            )
        if self.objective_gammas is not None and not vector:
            return (
                "objective_gammas gives each objective's values their own discount, which needs "
                f"vector Q-values; with {name!r} this config learns scalar ones (allowed: "
                "vector_mode=true, or objective_gammas=none)"
            )
        count = getattr(scalarizer, "num_objectives", None)
        if self.objective_gammas is not None and count is not None:
            if len(self.objective_gammas) != int(count):
                return (
                    f"objective_gammas has {len(self.objective_gammas)} discounts but "
                    f"{name!r} has {count} objectives: give one per objective, in the env's "
                    "reward order"
                )
        if not vector and not is_linear:
            return (
                f"scalar mode (vector_mode=false) needs a linear scalarizer; {name!r} is not "
                "linear: use vector_mode=true"
            )
        if self.prioritized and vector and self.priority_metric == "scalarized" and not is_linear:
            return (
                f"priority_metric='scalarized' needs a linear scalarizer; {name!r} is not linear "
                "(allowed: 'norm' or 'auto')"
            )
        if (
            self.prioritized
            and vector
            and self.priority_metric == "utility"
            and not getattr(scalarizer, "has_utility", True)
        ):
            return (
                f"priority_metric='utility' needs a scalarizer with a utility; {name!r} has none "
                "(an ordering such as lexicographic only ranks; allowed: 'norm' or 'auto')"
            )
        return None
