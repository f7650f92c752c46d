"""The one off-policy learner of the DQN family; every variant is a combination of its options.

Options (see ``DQNConfig``): target network (hard or soft), double Q, dueling head, n-step
returns, proportional prioritized replay, Huber or MSE loss, gradient clipping, and
epsilon-greedy exploration with exponential or linear decay.

Scalar mode learns Q(s, a) of the linearly scalarized reward; vector mode learns Q(s, a) in
R^d, one value per objective, and lets the scalarizer's ``best`` choose greedy and bootstrap
actions, which is what non-linear scalarizers (Chebyshev, lexicographic) need.

The TD targets and replay priorities are written once for both backends
(``morl.agents.dqn.td_targets``), and so is the hand-written loss and its gradient for a learner and
a population (``morl.agents.dqn.td_loss``). The gradient step itself has two implementations: torch
autograd with Adam (any device) and the hand-written one in numpy on memory shared with the
torch module (``morl.agents.dqn.q_network_math``, the CPU default, several times faster for nets this
small). Tests hold them to the same steps.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
import torch
import torch.nn.functional as F
from gymnasium import spaces

from morl import torch_scalarize
from morl.agents.dqn.config import DQNConfig
from morl.agents.dqn.networks import NumpyQ, QNetwork
from morl.agents.dqn.prioritized import PrioritizedReplayBuffer
from morl.agents.dqn.q_network_math import QNetworkMath
from morl.agents.dqn.td_loss import td_step
from morl.agents.dqn.td_targets import bootstrapped_targets, replay_priorities, select_actions
from morl.agents.nstep import NStepAccumulator
from morl.agents.numpy_optim import (
    FlatParameters,
    NumpyAdam,
    linearly_decayed,
    set_learning_rate,
)
from morl.agents.protocol import NonFiniteLossError, RunSettings, Supports, VectorStep
from morl.agents.replay import (
    Batch,
    BatchTensors,
    ReplayBuffer,
    replay_capacity,
)
from morl.agents.update_metrics import UpdateMetrics

if TYPE_CHECKING:
    from morl.agents.stacked import StackedParameters


def epsilon_at(config: DQNConfig, step: int, episodes: int = 0) -> float:
    """Exploration rate after ``step`` environment transitions and ``episodes`` finished
    episodes (only the per_episode schedule counts those); 1 during the first
    ``random_steps`` transitions."""
    if step < config.random_steps:
        return 1.0
    start, end, horizon = config.epsilon_start, config.epsilon_end, config.epsilon_decay_steps
    if config.epsilon_schedule == "per_episode":
        return max(end, start * config.epsilon_decay**episodes)
    if config.epsilon_schedule == "asymptotic":
        return end + (start - end) * math.exp(-step / horizon)
    fraction = min(1.0, step / horizon)
    if config.epsilon_schedule == "linear" or start == 0.0 or end == 0.0:
        # A geometric decay cannot start or end at 0; fall back to linear there.
        return start + (end - start) * fraction
    return start * (end / start) ** fraction


class DQNLearner:
    """DQN-family agent: acting, storing transitions, and learning from replay.

    Observations are batched over ``num_envs`` environments: ``act`` takes [n, *obs_shape] and
    ``observe`` takes the matching [n, ...] arrays of one vector step.
    """

    supports = Supports(
        action_spaces=(spaces.Discrete,),
        non_linear=True,
        without_utility=True,
        note="any scalarizer: linear ones in scalar or vector mode, others in vector mode",
    )
    # Whether the numpy gradient step implements this learner's network (a weight-conditioned
    # one, as Envelope's, it does not).
    numpy_backend = True

    def __init__(
        self,
        config: DQNConfig,
        num_actions: int,
        run: RunSettings,
    ) -> None:
        self.config = config
        run.apply(self)
        scalarizer = run.scalarizer
        self.num_actions = int(num_actions)
        scalarizer_d = getattr(scalarizer, "num_objectives", None)
        if scalarizer_d is not None and int(scalarizer_d) != self.reward_dim:
            raise ValueError(
                f"scalarizer {getattr(scalarizer, 'name', scalarizer)!r} has {scalarizer_d} "
                f"objectives but the environment's reward has {self.reward_dim}"
            )
        is_linear = bool(getattr(scalarizer, "is_linear", False))
        problem = config.scalarizer_problem(scalarizer)
        if problem is not None:
            raise ValueError(problem)
        self.vector_mode = config.uses_vector_mode(scalarizer)
        if len(self.obs_shape) != 1:
            raise ValueError(
                f"the MLP Q-network needs flat observations, got shape {self.obs_shape}"
            )

        torch.set_num_threads(config.torch_threads)
        self._build_networks(config)
        self._build_backend(config)
        self.rng = np.random.default_rng(self.seed)

        gamma = self._build_replay(config)
        self.nstep = NStepAccumulator(config.n_step, gamma, self.num_envs, self.replay.add)

        self.steps = 0  # environment transitions seen
        self.episodes = 0  # episodes finished (terminated or truncated), over all envs
        self.updates = 0  # gradient steps taken
        self.last_loss = float("nan")
        self.update_metrics = UpdateMetrics()  # read by take_metrics
        self.weights = None
        if is_linear:
            self.weights = np.asarray(scalarizer.weights, dtype=np.float32).reshape(-1)
        self.bind_batch_tensors()
        self.numpy_q = NumpyQ(self.online) if self.device.type == "cpu" else None

    def _build_networks(self, config: DQNConfig) -> None:
        """The online Q-network, drawn from the run's seed, and its target copy (if any)."""
        generator = torch.Generator().manual_seed(self.seed)
        self.online = QNetwork(
            self.network_input_dim(),
            self.num_actions,
            self.reward_dim if self.vector_mode else None,
            config.hidden_sizes,
            config.leaky_relu_slope,
            config.dueling,
            generator=generator,
            init=config.init,
        ).to(self.device)
        self.target = copy.deepcopy(self.online) if config.use_target_network else None
        if self.target is not None:
            self.target.requires_grad_(False)

    def _build_backend(self, config: DQNConfig) -> None:
        """Resolve the gradient-step backend and make its optimiser (numpy's on flat
        parameter arrays, with the hand-written forward and backward, or torch's fused
        Adam)."""
        backend = config.resolved_backend(self.device, self.numpy_backend, type(self).__name__)
        self.backend = backend
        self.optimizer: torch.optim.Optimizer | NumpyAdam
        if backend == "numpy":
            online_flat = FlatParameters(self.online)
            self.online_math = QNetworkMath(self.online, online_flat)
            self.target_flat = None
            self.target_math = None
            if self.target is not None:
                self.target_flat = FlatParameters(self.target)
                self.target_math = QNetworkMath(self.target, self.target_flat)
            self.online_flat = online_flat
            self.optimizer = NumpyAdam(online_flat, config.learning_rate, eps=config.adam_eps)
        else:
            # The fused kernel updates all parameters in one call: a third of the per-update
            # cost of the per-tensor loop for a net this small.
            self.optimizer = torch.optim.Adam(
                self.online.parameters(),
                lr=config.learning_rate,
                eps=config.adam_eps,
                fused=self.device.type in ("cpu", "cuda"),
            )

    def _build_replay(self, config: DQNConfig) -> float | np.ndarray:
        """The replay (prioritized or uniform) and the discount the n-step returns use, one
        per objective where ``objective_gammas`` gives them; returns that discount."""
        capacity = replay_capacity(config.buffer_size, config.batch_size, self.total_steps)
        gamma: float | np.ndarray = config.gamma
        if config.objective_gammas is not None:
            gamma = np.asarray(config.objective_gammas, dtype=np.float64)
            if gamma.shape != (self.reward_dim,):
                raise ValueError(
                    f"objective_gammas has {gamma.size} discounts but the environment's reward "
                    f"has {self.reward_dim} objectives: give one per objective, in the reward's "
                    "order"
                )
        per_objective = np.ndim(gamma) == 1
        if config.prioritized:
            self.replay: ReplayBuffer = PrioritizedReplayBuffer(
                capacity,
                self.obs_shape,
                self.reward_dim,
                config.batch_size,
                alpha=config.priority_alpha,
                eps=config.priority_eps,
                source=config.priority_source,
                loss=config.loss,
                initial=config.priority_initial,
                stratified=config.priority_stratified,
                per_objective_discounts=per_objective,
            )
        else:
            self.replay = ReplayBuffer(
                capacity,
                self.obs_shape,
                self.reward_dim,
                config.batch_size,
                per_objective_discounts=per_objective,
            )
        return gamma

    def share_parameters(
        self,
        online: StackedParameters,
        target: StackedParameters | None,
        row: int,
        exp_avg: np.ndarray,
        exp_avg_sq: np.ndarray,
    ) -> None:
        """Keep this learner's numpy parameters, their gradients and Adam's moments in row
        ``row`` of a population's stacked arrays (``online``, ``target``, and the two moment
        rows), so that its own kernels and the population's read and write one copy."""
        flat = self.online_flat
        flat.use_row(online, row)
        self.online_math = QNetworkMath(self.online, flat)
        self.numpy_q = NumpyQ(self.online)  # acting reads the parameters' new home
        self.optimizer.flat = flat
        self.optimizer.exp_avg, self.optimizer.exp_avg_sq = exp_avg, exp_avg_sq
        if target is not None:
            self.target_flat.use_row(target, row)
            self.target_math = QNetworkMath(self.target, self.target_flat)

    def network_input_dim(self) -> int:
        """Width of the Q-network's input: the flat observation."""
        return self.obs_shape[0]

    # ---------------------------------------------------------------- tensors bound to the batch
    def bind_batch_tensors(self) -> None:
        """Tensors that alias the replay's preallocated batch arrays (copied once on CUDA)."""
        names = ("obs", "actions", "rewards", "next_obs", "discounts", "weights")
        self._batch_tensors = BatchTensors(self.replay.batch, names, self.device)
        self._batch = self._batch_tensors.tensors
        actions = self._batch["actions"]
        if self.vector_mode:
            self._action_index = actions.view(-1, 1, 1).expand(-1, 1, self.reward_dim)
        else:
            self._action_index = actions.view(-1, 1)
        if self.weights is not None:
            self._weights_t = torch.as_tensor(self.weights, device=self.device)

    def _load_batch(self, batch: Batch) -> None:
        self._batch_tensors.load()

    # ------------------------------------------------------------------------------- acting
    @property
    def epsilon(self) -> float:
        """Current exploration rate."""
        return epsilon_at(self.config, self.steps, self.episodes)

    @property
    def beta(self) -> float:
        """Current importance-sampling exponent of prioritized replay (annealed from
        priority_beta_start to priority_beta_end)."""
        start, end = self.config.priority_beta_start, self.config.priority_beta_end
        return start + (end - start) * min(1.0, self.steps / max(1, self.total_steps))

    def q_values(self, obs: np.ndarray) -> np.ndarray:
        """Online Q-values for a batch of observations: [n, A] or [n, A, d]."""
        if self.numpy_q is not None:
            return self.numpy_q(obs)
        with torch.inference_mode():
            tensor = torch.as_tensor(obs, dtype=torch.float32, device=self.device)
            return self.online(tensor).cpu().numpy()

    def greedy_actions(self, obs: np.ndarray) -> np.ndarray:
        """Greedy actions [n] for observations [n, *obs_shape]."""
        return self.greedy_choice(self.q_values(obs))

    def greedy_choice(self, q: np.ndarray) -> np.ndarray:
        """Greedy actions [n] from Q-values [n, A] (argmax) or [n, A, d] (the scalarizer's
        ``best``, in vector mode)."""
        if self.vector_mode:
            return np.asarray(self.scalarizer.best(q), dtype=np.int64)
        return q.argmax(axis=1)

    def act(self, obs: np.ndarray, explore: bool = True) -> np.ndarray:
        """Epsilon-greedy actions [n] for observations [n, *obs_shape]."""
        epsilon = self.epsilon if explore else 0.0
        n = obs.shape[0]
        if n == 1:
            if epsilon > 0.0 and self.rng.random() < epsilon:
                return self.rng.integers(self.num_actions, size=1)
            return self.acting_greedy_actions(obs, explore)
        explore_mask = self.rng.random(n) < epsilon
        random_actions = self.rng.integers(self.num_actions, size=n)
        if explore_mask.all():
            return random_actions
        return np.where(explore_mask, random_actions, self.acting_greedy_actions(obs, explore))

    def acting_greedy_actions(self, obs: np.ndarray, explore: bool) -> np.ndarray:
        """The greedy actions ``act`` falls back on (exploring or not): ``greedy_actions``."""
        return self.greedy_actions(obs)

    def policy(self) -> Callable[[np.ndarray], int]:
        """Greedy policy for one (unbatched) observation, for evaluation and rendering."""

        def act_greedily(obs: np.ndarray) -> int:
            return int(self.greedy_actions(np.asarray(obs, dtype=np.float32)[None])[0])

        return act_greedily

    # ----------------------------------------------------------------------------- learning
    def observe(self, step: VectorStep) -> dict[str, float]:
        """Store one vector step and learn when due; returns ``{"loss": ...}`` (the mean TD
        loss of the gradient steps it took) or an empty dict when none was due.

        ``step.next_obs`` must be each episode's real last observation where it ended (not the
        reset observation of the next episode), and ``terminated``/``truncated`` keep their
        gymnasium meaning: a truncated transition is bootstrapped, a terminated one is not.
        """
        obs, actions, rewards = step.obs, step.actions, step.rewards
        next_obs, truncated = step.next_obs, step.truncated
        terminated = self.terminal_flags(step)
        push = self.nstep.push
        for i in range(obs.shape[0]):
            push(i, obs[i], actions[i], rewards[i], next_obs[i], terminated[i], truncated[i])
        before = self.steps
        self.steps = after = before + obs.shape[0]
        self.episodes += int(np.count_nonzero(np.logical_or(terminated, truncated)))
        config = self.config
        metrics: dict[str, float] = {}
        if after >= config.learning_starts and len(self.replay) >= config.batch_size:
            due = after // config.train_every - before // config.train_every
            if due:
                if config.anneal_learning_rate:
                    rate = linearly_decayed(config.learning_rate, after, self.total_steps)
                    set_learning_rate(self.optimizer, rate)
                total = 0.0
                for _ in range(due * config.gradient_steps):
                    total += self.train_step()
                metrics["loss"] = total / (due * config.gradient_steps)
        if self.target is not None:
            period = config.target_update_every
            if after // period != before // period:
                self.update_target()
        return metrics

    def terminal_flags(self, step: VectorStep) -> np.ndarray:
        """Which of the step's transitions are learned as terminal (not bootstrapped): the
        terminated ones, and the truncated ones too without bootstrap_truncated."""
        if self.config.bootstrap_truncated:
            return step.terminated
        return np.logical_or(step.terminated, step.truncated)

    def progress(self) -> dict[str, float]:
        """For a progress bar: the exploration rate."""
        return {"eps": self.epsilon}

    @torch.no_grad()
    def update_target(self) -> None:
        """Copy (tau = 1) or blend (tau < 1) the online weights into the target network."""
        if self.target is None:
            return
        if self.backend == "numpy":
            target, online = self.target_flat.values, self.online_flat.values
            if self.config.tau >= 1.0:
                np.copyto(target, online)
            else:
                target += np.float32(self.config.tau) * (online - target)
            return
        target_params = list(self.target.parameters())
        online_params = list(self.online.parameters())
        if self.config.tau >= 1.0:
            torch._foreach_copy_(target_params, online_params)
        else:
            torch._foreach_lerp_(target_params, online_params, self.config.tau)

    def _bootstrap_network(self) -> QNetwork:
        return self.target if self.target is not None else self.online

    @torch.no_grad()
    def _targets(self) -> torch.Tensor:
        """TD targets of the bound batch: [B] in scalar mode, [B, d] in vector mode."""
        return self._target_values()

    def _target_values(self) -> torch.Tensor:
        """``_targets`` with autograd as the caller has it: with bootstrap_gradient the loss
        differentiates through the online network's bootstrap too."""
        b = self._batch
        weights = self._weights_t if self.weights is not None else None
        return self._td_targets(
            (b["obs"], b["actions"], b["rewards"], b["next_obs"], b["discounts"]),
            self._bootstrap_network(),
            self.online,
            self._greedy_tensor,
            None if self.vector_mode else (lambda rewards: rewards @ weights),
        )

    def _greedy_tensor(self, q: torch.Tensor) -> torch.Tensor:
        """``greedy_choice`` on tensors: greedy actions [B] of Q-values [B, A] or [B, A, d]."""
        if self.vector_mode:
            return torch_scalarize.best(self.scalarizer, q)
        return q.argmax(dim=1)

    @property
    def _numpy_scalarize(self) -> Callable[[np.ndarray], np.ndarray] | None:
        # Scalar mode's rewards under the linear weights, on numpy arrays; None in vector mode.
        return None if self.vector_mode else (lambda rewards: rewards @ self.weights)

    def _numpy_targets(self, batch: Batch) -> np.ndarray:
        """The same TD targets as ``_targets``, computed by the numpy backend."""
        bootstrap = self.target_math if self.target_math is not None else self.online_math
        return self._td_targets(
            (batch.obs, batch.actions, batch.rewards, batch.next_obs, batch.discounts),
            bootstrap.forward,
            self.online_math.forward,
            self.greedy_choice,
            self._numpy_scalarize,
        )

    def _td_targets(
        self,
        arrays: tuple[Any, Any, Any, Any, Any],
        bootstrap: Callable[[Any], Any],
        online: Callable[[Any], Any],
        greedy: Callable[[Any], Any],
        scalarize: Callable[[Any], Any] | None,
    ) -> Any:
        # The TD targets of (obs, actions, rewards, next_obs, discounts) on either backend:
        # its forward passes, greedy choice and scalarization are the arguments.
        obs, actions, rewards, next_obs, discounts = arrays
        next_q = bootstrap(next_obs)
        use_online = self.config.double_q and self.target is not None
        selector = online(next_obs) if use_online else next_q
        targets = bootstrapped_targets(next_q, selector, rewards, discounts, greedy, scalarize)
        if self.config.action_gap:
            q_here = bootstrap(obs)
            gap = select_actions(q_here, greedy(q_here)) - select_actions(q_here, actions)
            targets = targets - self.config.action_gap * gap
        return targets

    def td_targets(self, batch: Batch) -> np.ndarray:
        """TD targets for a given batch (copied into the learner's batch buffers first)."""
        own = self.replay.batch
        for name in ("indices", "obs", "actions", "rewards", "next_obs", "discounts", "weights"):
            getattr(own, name)[:] = getattr(batch, name)
        if self.backend == "numpy":
            return self._numpy_targets(own)
        self._load_batch(own)
        return self._targets().cpu().numpy()

    def new_priorities(self, td_error: Any, q_taken: Any, targets: Any) -> Any:
        """New replay priorities from a batch's TD errors (``td_targets.replay_priorities``),
        on numpy arrays or torch tensors alike: the weights and the utility come in the
        errors' kind."""
        on_torch = isinstance(td_error, torch.Tensor)
        weights = None
        if self.weights is not None:
            weights = self._weights_t if on_torch else self.weights
        utility = (
            (lambda values: torch_scalarize.utility(self.scalarizer, values))
            if on_torch
            else (lambda values: np.asarray(self.scalarizer.utility(values)))
        )
        return replay_priorities(
            td_error,
            q_taken,
            targets,
            vector_mode=self.vector_mode,
            metric=self.config.priority_metric,
            weights=weights,
            utility=utility,
        )

    def _numpy_train_step(self, batch: Batch) -> float:
        config = self.config
        importance = batch.weights if config.prioritized else None
        step, cache, grad = td_step(
            self.online_math.forward,
            (batch.obs, batch.actions, batch.rewards, batch.next_obs, batch.discounts),
            lambda: self._numpy_targets(batch),
            self.greedy_choice,
            self._numpy_scalarize,
            config.loss,
            importance,
            config.bootstrap_gradient,
        )
        value = float(step.losses)
        if not math.isfinite(value):
            raise NonFiniteLossError(self.steps, self.updates, value)
        self.online_math.backward(cache, grad)
        q_taken, diff, targets = step.q_taken, step.diff, step.targets
        metrics = self.update_metrics
        sample = metrics.sample_due()
        if config.max_grad_norm is not None:
            norm = self.optimizer.clip_grad_norm(config.max_grad_norm)  # the norm before clipping
        elif sample:
            grads = self.online_flat.grads
            norm = float(np.sqrt(np.dot(grads, grads)))
        if sample:
            metrics.sample(norm, float(q_taken.mean()))
        self.optimizer.step()
        self.updates += 1
        self.last_loss = value
        metrics.add_loss(value)
        if config.prioritized:
            priorities = self.new_priorities(-diff, q_taken, targets)
            self.replay.update_priorities(batch.indices, priorities)
        return value

    def take_metrics(self) -> dict[str, float]:
        """Training metrics since the previous call (which they are reset from).

        ``loss``: the mean TD loss of the gradient updates since then (NaN if there were
        none). ``q_mean`` (mean Q(s, a) of the replayed batch, over the objectives too in vector
        mode) and ``grad_norm`` (the gradient's global L2 norm before any clipping): those of
        the first update since then (a sample: one norm per call is cheap, one per update is
        not); NaN if there was none. ``epsilon``: the current exploration rate. ``step`` and
        ``update``: the counters now.
        """
        metrics = {"step": self.steps, "update": self.updates, **self.update_metrics.take()}
        metrics["epsilon"] = self.epsilon
        return metrics

    def train_step(self) -> float:
        """One gradient step on a replayed minibatch; returns the loss."""
        batch = self.replay.sample(self.rng, self.beta)
        if self.backend == "numpy":
            return self._numpy_train_step(batch)
        self._load_batch(batch)
        loss, q_taken, priorities = self._torch_loss()
        return self._torch_update(batch, loss, q_taken, priorities)

    def _torch_loss(self) -> tuple[torch.Tensor, torch.Tensor, Callable[[], torch.Tensor]]:
        """The TD loss of the bound batch, Q(s, a) of its transitions (for the metrics), and
        a function giving their new replay priorities (called only with prioritized replay)."""
        config = self.config
        targets = self._target_values() if config.bootstrap_gradient else self._targets()
        q = self.online(self._batch["obs"])
        q_taken = q.gather(1, self._action_index).squeeze(1)
        loss_fn = F.smooth_l1_loss if config.loss == "huber" else F.mse_loss
        if config.prioritized:
            elementwise = loss_fn(q_taken, targets, reduction="none")
            if self.vector_mode:
                elementwise = elementwise.mean(dim=1)
            loss = (self._batch["weights"] * elementwise).mean()
        else:
            loss = loss_fn(q_taken, targets)

        def priorities() -> torch.Tensor:
            q_detached, target_values = q_taken.detach(), targets.detach()
            return self.new_priorities(target_values - q_detached, q_detached, target_values)

        return loss, q_taken, priorities

    def _torch_update(
        self,
        batch: Batch,
        loss: torch.Tensor,
        q_taken: torch.Tensor,
        priorities: Callable[[], torch.Tensor],
    ) -> float:
        """Check the loss, step the optimiser on it, and keep the metrics and priorities."""
        config = self.config
        value = float(loss.detach())
        if not math.isfinite(value):
            raise NonFiniteLossError(self.steps, self.updates, value)
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        metrics = self.update_metrics
        sample = metrics.sample_due()
        if config.max_grad_norm is not None:
            # The norm before clipping.
            norm = torch.nn.utils.clip_grad_norm_(self.online.parameters(), config.max_grad_norm)
        elif sample:
            grads = [p.grad for p in self.online.parameters() if p.grad is not None]
            norm = torch.nn.utils.get_total_norm(grads)
        if sample:
            metrics.sample(float(norm), float(q_taken.detach().mean()))
        self.optimizer.step()
        self.updates += 1
        self.last_loss = value
        metrics.add_loss(value)
        if config.prioritized:
            with torch.no_grad():
                new_priorities = priorities()
            self.replay.update_priorities(batch.indices, new_priorities.cpu().numpy())
        return value

    # --------------------------------------------------------------------------- checkpoints
    def state_dict(self, include_replay: bool = False) -> dict[str, Any]:
        """Everything needed to act and to continue training (replay only when asked)."""
        state = {
            "format": 1,
            "config": self.config.to_dict(),
            **self.run_settings.to_state(),
            "num_actions": self.num_actions,
            "vector_mode": self.vector_mode,
            "steps": self.steps,
            "episodes": self.episodes,
            "updates": self.updates,
            "epsilon": self.epsilon,
            "rng": self.rng.bit_generator.state,
            "online": {k: v.detach().cpu().clone() for k, v in self.online.state_dict().items()},
            "target": None
            if self.target is None
            else {k: v.detach().cpu().clone() for k, v in self.target.state_dict().items()},
            # A copy: the live state dict aliases the optimiser's moment tensors.
            "optimizer": copy.deepcopy(self.optimizer.state_dict()),
            "backend": self.backend,
            "replay": self.replay.state_dict() if include_replay else None,
            # Partial n-step windows: the last n-1 transitions of each env, not yet in the replay.
            "nstep": self.nstep.state_dict() if include_replay else None,
        }
        return state

    def load_state_dict(self, state: dict[str, Any], continue_episodes: bool = False) -> None:
        """Restore weights, optimiser, counters and random state (and replay, when saved).

        A checkpoint does not hold the environments, so training goes on from fresh resets:
        the saved partial n-step windows then end as truncations (bootstrapped) and go to the
        replay. ``continue_episodes=True`` keeps them open instead, for a caller that goes on
        stepping the very same episodes.
        """
        self.online.load_state_dict(state["online"])
        if self.target is not None and state.get("target") is not None:
            self.target.load_state_dict(state["target"])
        self.optimizer.load_state_dict(state["optimizer"])
        self.steps = int(state["steps"])
        self.episodes = int(state.get("episodes", 0))  # older checkpoints did not count them
        self.updates = int(state["updates"])
        self.rng.bit_generator.state = state["rng"]
        if state.get("replay") is not None:
            self.replay.load_state_dict(state["replay"])
        if state.get("nstep") is not None:
            self.nstep.load_state_dict(state["nstep"])
            if not continue_episodes:
                self.end_episodes()

    @classmethod
    def from_state_dict(
        cls, state: dict[str, Any], device: str = "cpu", continue_episodes: bool = False
    ) -> DQNLearner:
        """Rebuild a learner of this class from ``state_dict``'s output (see ``load_state_dict``);
        :func:`morl.agents.checkpoint.load_agent` picks the class (Envelope's for its config)."""
        config = DQNConfig.from_dict(state["config"])
        learner = cls(config, state["num_actions"], RunSettings.from_state(state, device=device))
        if learner.vector_mode != state["vector_mode"]:
            raise ValueError("its vector_mode does not match its config")
        learner.load_state_dict(state, continue_episodes=continue_episodes)
        return learner

    def end_episodes(self) -> None:
        """Treat every env's current episode as truncated here (e.g. before continuing a
        checkpoint on freshly reset envs): partial n-step windows go to the replay, bootstrapped
        from the last observation each env reached."""
        self.nstep.flush_truncated()
