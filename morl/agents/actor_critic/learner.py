"""The one on-policy actor-critic learner; A2C, PPO and the course report's variants are options.

Each update uses one rollout of ``n_steps`` steps from each of ``num_envs`` envs:

1. advantages, by ``advantage``: GAE(lambda) (A2C is lambda = 1, one-step TD lambda = 0), an
   n-step bootstrapped return, or the full Monte-Carlo return to the episode's end;
2. ``epochs`` passes of ``minibatches`` minibatches, each one gradient step on
   ``policy_loss + value_coef * value_loss - entropy_coef * entropy``, where the policy loss is
   the plain policy gradient or, with ``clip_range``, PPO's clipped surrogate.

Multi-objective rewards: in scalar mode the critic learns the linearly scalarized return; in
vector mode it has one value head per objective, the advantages are computed per objective, and
the policy follows w . A. Both need a linear scalarizer (see ``OnPolicyConfig``).

A truncated episode bootstraps from the value of its true last observation, which is why every
step stores ``next_obs``: the critic values all of them in one batch at update time.
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F
from gymnasium import spaces

from morl.agents.actor_critic.advantages import gae, n_step_returns
from morl.agents.actor_critic.config import OnPolicyConfig
from morl.agents.actor_critic.networks import ActorCriticNetwork
from morl.agents.actor_critic.numpy_policy import LossTerms, NumpyActorCritic, actor_critic_gradient
from morl.agents.numpy_optim import (
    FlatParameters,
    NumpyAdam,
    NumpyRMSprop,
    linearly_decayed,
    set_learning_rate,
)
from morl.agents.protocol import (
    NonFiniteLossError,
    RunSettings,
    Supports,
    VectorStep,
    linear_weights,
)
from morl.agents.update_metrics import MetricMeans

_METRIC_NAMES = (
    "loss",
    "policy_loss",
    "value_loss",
    "entropy",
    "approx_kl",
    "clip_fraction",
    "grad_norm",
    "learning_rate",
)


class OnPolicyLearner:
    """Actor-critic agent over ``num_envs`` envs: ``act`` on [n, *obs_shape], then ``observe``
    the matching [n, ...] arrays of the vector step that those actions produced."""

    supports = Supports(
        action_spaces=(spaces.Discrete, spaces.Box),
        non_linear=False,
        without_utility=False,
        note="linear scalarizers (the policy follows w . A)",
    )

    def __init__(
        self,
        config: OnPolicyConfig,
        action_space: spaces.Space,
        run: RunSettings,
    ) -> None:
        self.config = config
        run.apply(self)
        scalarizer = run.scalarizer
        if len(self.obs_shape) != 1:
            raise ValueError(f"the MLP actor-critic needs flat observations, got {self.obs_shape}")
        self.action_space = action_space
        problem = config.scalarizer_problem(scalarizer)
        if problem is not None:
            raise ValueError(problem)
        problem = config.num_envs_problem(self.num_envs)
        if problem is not None:
            raise ValueError(problem)
        self.weights = linear_weights(scalarizer, self.reward_dim)
        self.vector_mode = bool(config.vector_mode)
        action_kwargs = self._action_layout(action_space)

        torch.set_num_threads(config.torch_threads)
        self.network = ActorCriticNetwork(
            self.obs_shape[0],
            value_dim=self.reward_dim if self.vector_mode else 1,
            actor_hidden_sizes=config.actor_hidden_sizes,
            critic_hidden_sizes=config.critic_hidden_sizes,
            shared_trunk=config.shared_trunk,
            activation=config.activation,
            init=config.init,
            log_std_init=config.log_std_init,
            generator=torch.Generator().manual_seed(self.seed),
            **action_kwargs,
        ).to(self.device)
        self._build_backend(config)
        self.rng = np.random.default_rng(self.seed)
        self.steps = 0
        self.updates = 0
        self._allocate(config.n_steps)
        self._pending: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self._metrics = MetricMeans()
        self._last_metrics: dict[str, float] = {}

    def _action_layout(self, action_space: spaces.Space) -> dict[str, int]:
        """The policy head's keyword for ``action_space`` (``num_actions`` or ``action_dim``),
        with the action's shape and bounds kept for acting; refuses other spaces."""
        if isinstance(action_space, spaces.Discrete):
            self.discrete = True
            action_kwargs: dict[str, int] = {"num_actions": int(action_space.n)}
            self._action_shape: tuple[int, ...] = ()
        elif isinstance(action_space, spaces.Box) and len(action_space.shape) == 1:
            self.discrete = False
            action_kwargs = {"action_dim": int(action_space.shape[0])}
            self._action_shape = tuple(action_space.shape)
            self._low = action_space.low.astype(np.float32)
            self._high = action_space.high.astype(np.float32)
        else:
            raise ValueError(
                f"action space {action_space} is not supported by on-policy agents "
                "(allowed: Discrete, or a one-dimensional Box)"
            )
        return action_kwargs

    def _build_backend(self, config: OnPolicyConfig) -> None:
        """Resolve the gradient-step backend and make its optimiser (Adam or RMSprop, numpy's
        on the flat parameter array or torch's)."""
        backend = config.resolved_backend(self.device)
        self.backend = backend
        # On the CPU the parameters live in one flat array that numpy reads and writes in
        # place: acting (once per vector step, on a few observations) and, with the numpy
        # backend, the gradient steps avoid torch's per-operator overhead.
        self._numpy: NumpyActorCritic | None = None
        if self.device.type == "cpu":
            self._flat = FlatParameters(self.network)
            self._numpy = NumpyActorCritic(self.network, self._flat.views())
        self.optimizer: Any
        if backend == "numpy":
            self.optimizer = numpy_optimizer(config, self._flat)
        elif config.optimizer == "adam":
            # The fused kernel updates every parameter in one call, a fraction of the cost of
            # the per-tensor loop for networks this small.
            self.optimizer = torch.optim.Adam(
                self.network.parameters(),
                lr=config.learning_rate,
                eps=config.adam_eps,
                fused=True,
            )
        else:
            self.optimizer = torch.optim.RMSprop(
                self.network.parameters(),
                lr=config.learning_rate,
                alpha=config.rmsprop_alpha,
                eps=config.rmsprop_eps,
            )

    # ----------------------------------------------------------------------------- storage
    def _allocate(self, capacity: int) -> None:
        n, value_dim = self.num_envs, self.reward_dim if self.vector_mode else 1
        self._capacity = capacity
        self._length = 0
        self._obs = np.zeros((capacity, n, *self.obs_shape), dtype=np.float32)
        self._next_obs = np.zeros_like(self._obs)
        action_dtype = np.int64 if self.discrete else np.float32
        self._actions = np.zeros((capacity, n, *self._action_shape), dtype=action_dtype)
        self._log_probs = np.zeros((capacity, n), dtype=np.float32)
        self._values = np.zeros((capacity, n, value_dim), dtype=np.float32)
        self._rewards = np.zeros((capacity, n, value_dim), dtype=np.float64)
        self._terminated = np.zeros((capacity, n), dtype=bool)
        self._truncated = np.zeros((capacity, n), dtype=bool)

    def _grow(self) -> None:
        # Only full-return rollouts outgrow n_steps: they run to the episode's end.
        old = {k: getattr(self, k) for k in self._rollout_fields()}
        length = self._length
        self._allocate(2 * self._capacity)
        for name, array in old.items():
            getattr(self, name)[:length] = array[:length]
        self._length = length

    @staticmethod
    def _rollout_fields() -> tuple[str, ...]:
        return (
            "_obs",
            "_next_obs",
            "_actions",
            "_log_probs",
            "_values",
            "_rewards",
            "_terminated",
            "_truncated",
        )

    # ----------------------------------------------------------------------------- acting
    def _tensor(self, array: np.ndarray) -> torch.Tensor:
        return torch.as_tensor(array, dtype=torch.float32, device=self.device)

    def act(self, obs: np.ndarray, explore: bool = True) -> np.ndarray:
        """Actions for a batch of observations: sampled from the policy, or its mode.

        Continuous actions are sampled unclipped (that is what the log-probability is of) and
        clipped to the action space only in what is returned for the env.
        """
        obs = np.asarray(obs, dtype=np.float32)
        if not explore:  # the policy's mode; the critic is not needed
            if self._numpy is not None:
                mode = self._numpy.head(obs)
            else:
                with torch.inference_mode():
                    trunk = self.network.actor_trunk(self._tensor(obs))
                    mode = self.network.policy_head(trunk).cpu().numpy()
            return mode.argmax(axis=1) if self.discrete else np.clip(mode, self._low, self._high)
        if self._numpy is not None:
            head32, values = self._numpy.head_and_value(obs)
        else:
            with torch.inference_mode():
                obs_t = self._tensor(obs)
                head32 = self.network.policy_head(self.network.actor_trunk(obs_t)).cpu().numpy()
                values = self.network.value(obs_t).cpu().numpy()
        return self.sample(head32, values)

    def sample(self, head32: np.ndarray, values: np.ndarray) -> np.ndarray:
        """Draw actions from the policy head's output for n observations ([n, A] logits or
        Gaussian means, and their values [n, value_dim]), and keep what ``observe`` stores.
        A population calls it with each member's rows of its stacked forward pass."""
        head = head32.astype(np.float64)
        count = head.shape[0]
        if self.discrete:
            logits = head - head.max(axis=1, keepdims=True)
            probs = np.exp(logits)
            total = probs.sum(axis=1, keepdims=True)
            probs /= total
            draws = self.rng.random((count, 1))
            # Inverse-CDF sampling; the clip guards against a cumulative sum just below 1.
            raw = (probs.cumsum(axis=1) < draws).sum(axis=1).clip(max=probs.shape[1] - 1)
            log_probs = logits[np.arange(count), raw] - np.log(total[:, 0])
            env_actions = raw
        else:
            log_std = self.network.log_std.detach().cpu().numpy().astype(np.float64)
            noise = self.rng.standard_normal(head.shape)
            raw = head + np.exp(log_std) * noise
            log_probs = (-0.5 * noise**2 - log_std - 0.5 * np.log(2 * np.pi)).sum(axis=1)
            env_actions = np.clip(raw, self._low, self._high).astype(np.float32)
        self._pending = (raw, log_probs, values)
        return env_actions

    def policy(self) -> Callable[[np.ndarray], Any]:
        """The greedy policy for one (unbatched) observation, for evaluation and rendering."""

        def act_greedily(obs: np.ndarray) -> Any:
            action = self.act(np.asarray(obs, dtype=np.float32)[None], explore=False)[0]
            return int(action) if self.discrete else action

        return act_greedily

    # ----------------------------------------------------------------------------- learning
    def observe(self, step: VectorStep) -> dict[str, float]:
        """Store the vector step that the last ``act`` produced; update when a rollout is full.

        ``step.next_obs`` must be each episode's true last observation where it ended. Returns
        the update's metrics, or an empty dict when no update was due.
        """
        self.store(step)
        if self.update_due():
            metrics = self.update()
            self.record_update(metrics)
            return metrics
        return {}

    def store(self, step: VectorStep) -> None:
        """Add the vector step that the last ``act`` produced to the rollout."""
        if self._pending is None:
            raise RuntimeError("observe() needs the act() call whose actions made this step")
        raw, log_probs, values = self._pending
        self._pending = None
        if self._length == self._capacity:
            self._grow()
        t = self._length
        self._obs[t] = step.obs
        self._next_obs[t] = step.next_obs
        self._actions[t] = raw
        self._log_probs[t] = log_probs
        self._values[t] = values
        rewards = np.asarray(step.rewards, dtype=np.float64)
        self._rewards[t] = rewards if self.vector_mode else (rewards @ self.weights)[:, None]
        # Without bootstrap_truncated a time limit ends the returns as a termination does.
        self._terminated[t] = (
            step.terminated
            if self.config.bootstrap_truncated
            else np.logical_or(step.terminated, step.truncated)
        )
        self._truncated[t] = step.truncated
        self._length += 1
        self.steps += self.num_envs

    def record_update(self, metrics: dict[str, float]) -> None:
        """Count an update's metrics into the means ``take_metrics`` reports."""
        self._metrics.add_all(metrics)
        self._last_metrics = metrics

    def take_metrics(self) -> dict[str, float]:
        """The mean of each update metric since the previous call (which resets them), with
        the ``step`` and ``update`` counters now; NaN where no update happened."""
        return {"step": self.steps, "update": self.updates, **self._metrics.take(_METRIC_NAMES)}

    def progress(self) -> dict[str, float]:
        """For a progress bar: the policy's entropy at the last update."""
        return {"entropy": self._last_metrics.get("entropy", float("nan"))}

    def update_due(self) -> bool:
        """Whether the rollout is complete: ``n_steps`` steps, or (full returns) the first
        env's episode over."""
        if self.config.advantage != "full_return":
            return self._length == self.config.n_steps
        t = self._length - 1
        episode_over = bool(self._terminated[t, 0] or self._truncated[t, 0])
        return episode_over and self._length >= self.config.n_steps

    def _advantages(self) -> tuple[np.ndarray, np.ndarray]:
        """(advantages, critic targets) of the stored rollout, per value head."""
        length, config = self._length, self.config
        with torch.inference_mode():
            flat_next = self._tensor(self._next_obs[:length].reshape(-1, *self.obs_shape))
            next_values = self.network.value(flat_next).cpu().numpy()
        next_values = next_values.reshape(self._values[:length].shape)
        rewards, values = self._rewards[:length], self._values[:length]
        terminated, truncated = self._terminated[:length], self._truncated[:length]
        if config.advantage == "n_step":
            returns = n_step_returns(
                rewards, next_values, terminated, truncated, config.gamma, config.return_steps
            )
            return returns - values, returns
        lam = 1.0 if config.advantage == "full_return" else config.gae_lambda
        return gae(rewards, values, next_values, terminated, truncated, config.gamma, lam)

    def update(self) -> dict[str, float]:
        """Learn from the stored rollout and start a new one; returns the update's metrics."""
        config = self.config
        arrays = self.rollout_arrays()
        batch = arrays["obs"].shape[0]
        if self.backend == "numpy":
            step: Callable[[dict], dict[str, float]] = self._numpy_gradient_step
            data: dict[str, Any] = arrays
        else:
            step = self._gradient_step
            data = {
                key: torch.as_tensor(
                    value, dtype=None if key == "actions" else torch.float32, device=self.device
                )
                for key, value in arrays.items()
            }
        rate = self.annealed_learning_rate(batch)
        if rate is not None:
            set_learning_rate(self.optimizer, rate)
        minibatches, size = minibatch_layout(config, batch)
        totals: dict[str, float] = {}
        count = 0
        for _ in range(config.epochs):
            order = self.rng.permutation(batch) if minibatches > 1 else None
            for start in range(0, size * minibatches, size):
                if order is None:
                    minibatch = data
                else:
                    index = order[start : start + size]
                    if self.backend != "numpy":
                        index = torch.as_tensor(index, device=self.device)
                    minibatch = {k: v[index] for k, v in data.items()}
                metrics = step(minibatch)
                for key, value in metrics.items():
                    totals[key] = totals.get(key, 0.0) + value
                count += 1
            if config.target_kl is not None and metrics["approx_kl"] > config.target_kl:
                break
        return self.end_update(totals, count)

    def rollout_arrays(self) -> dict[str, np.ndarray]:
        """The stored rollout as one batch of [n_steps * num_envs, ...] numpy arrays: obs,
        actions, log_probs, values, scalar advantages and critic targets."""
        advantages, returns = self._advantages()
        length = self._length
        batch = length * self.num_envs
        scalar_advantages = (
            advantages @ self.weights if self.vector_mode else advantages[..., 0]
        ).reshape(batch)
        return {
            "obs": self._obs[:length].reshape(batch, *self.obs_shape),
            "actions": self._actions[:length].reshape(batch, *self._action_shape),
            "log_probs": self._log_probs[:length].reshape(batch),
            "values": self._values[:length].reshape(batch, -1),
            "advantages": scalar_advantages.astype(np.float32),
            "returns": returns.reshape(batch, -1).astype(np.float32),
        }

    def annealed_learning_rate(self, batch: int) -> float | None:
        """This update's learning rate with ``anneal_learning_rate``, else None."""
        config = self.config
        if not config.anneal_learning_rate:
            return None
        if config.advantage == "full_return":
            # An update per episode, of any length: from the steps before this episode's.
            return linearly_decayed(config.learning_rate, self.steps - batch, self.total_steps)
        updates_in_run = max(1, self.total_steps // (config.n_steps * self.num_envs))
        return linearly_decayed(config.learning_rate, self.updates, updates_in_run)

    def end_update(self, totals: dict[str, float], count: int) -> dict[str, float]:
        """Close an update of ``count`` gradient steps whose metrics summed to ``totals``:
        count it, empty the rollout, and return the metrics' means."""
        self.updates += 1
        self._length = 0
        if self._capacity != self.config.n_steps:
            self._allocate(self.config.n_steps)
        out = {key: value / count for key, value in totals.items()}
        out["learning_rate"] = self._learning_rate()
        return out

    def _learning_rate(self) -> float:
        if self.backend == "numpy":
            return float(self.optimizer.lr)
        return float(self.optimizer.param_groups[0]["lr"])

    def _numpy_gradient_step(self, mb: dict[str, np.ndarray]) -> dict[str, float]:
        """The torch step's arithmetic in numpy (morl.agents.actor_critic.numpy_policy)."""
        config = self.config
        parts = actor_critic_gradient(self._numpy, loss_terms(mb, config))
        metrics = {key: float(value) for key, value in parts.items()}
        if not np.isfinite(metrics["loss"]):
            raise NonFiniteLossError(self.steps, self.updates, metrics["loss"])
        if config.max_grad_norm is not None:
            grad_norm = self.optimizer.clip_grad_norm(config.max_grad_norm)
        else:
            grads = self._flat.grads
            grad_norm = float(np.sqrt(np.dot(grads, grads)))
        self.optimizer.step()
        metrics["grad_norm"] = grad_norm
        return metrics

    def _gradient_step(self, mb: dict[str, torch.Tensor]) -> dict[str, float]:
        config = self.config
        loss, parts = actor_critic_loss(self.network, mb, config)
        if not torch.isfinite(loss):
            raise NonFiniteLossError(self.steps, self.updates, float(loss))
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        parameters = list(self.network.parameters())
        if config.max_grad_norm is not None:
            grad_norm = torch.nn.utils.clip_grad_norm_(parameters, config.max_grad_norm)
        else:
            grad_norm = torch.nn.utils.get_total_norm([p.grad for p in parameters])
        self.optimizer.step()
        return {**parts, "grad_norm": float(grad_norm)}

    # ----------------------------------------------------------------------------- state
    def state_dict(self, include_replay: bool = False) -> dict[str, Any]:
        """Everything needed to rebuild the agent and continue exactly: weights, optimiser,
        counters, random state and the rollout collected so far (as tensors and plain types).
        ``include_replay`` is for the protocol's sake: an on-policy agent has no replay, and
        its partial rollout is always kept."""
        length = self._length
        space = self.action_space
        if self.discrete:
            action_space: dict[str, Any] = {"kind": "discrete", "n": int(space.n)}
        else:
            action_space = {
                "kind": "box",
                "low": space.low.astype(float).tolist(),
                "high": space.high.astype(float).tolist(),
            }
        # Copies: torch hands out live tensors, which training would go on changing (and an
        # optimiser loading them would share its moments with this one).
        return {
            "config": self.config.to_dict(),
            **self.run_settings.to_state(),
            "action_space": action_space,
            "network": copy.deepcopy(self.network.state_dict()),
            "optimizer": copy.deepcopy(self.optimizer.state_dict()),
            "rng": self.rng.bit_generator.state,
            "steps": self.steps,
            "updates": self.updates,
            "rollout": {
                name: torch.from_numpy(getattr(self, name)[:length].copy())
                for name in self._rollout_fields()
            },
        }

    @classmethod
    def from_state_dict(
        cls, state: dict[str, Any], device: str = "cpu", continue_episodes: bool = False
    ) -> OnPolicyLearner:
        """Rebuild an agent from ``state_dict``'s output (see ``load_state_dict``)."""
        described = state["action_space"]
        if described["kind"] == "discrete":
            action_space: spaces.Space = spaces.Discrete(int(described["n"]))
        else:
            low = np.asarray(described["low"], dtype=np.float32)
            high = np.asarray(described["high"], dtype=np.float32)
            action_space = spaces.Box(low, high, dtype=np.float32)
        learner = cls(
            OnPolicyConfig.from_dict(state["config"]),
            action_space,
            RunSettings.from_state(state, device=device),
        )
        learner.load_state_dict(state, continue_episodes=continue_episodes)
        return learner

    def load_state_dict(self, state: dict[str, Any], continue_episodes: bool = False) -> None:
        """Restore ``state_dict``'s output. The partial rollout is kept only with
        ``continue_episodes`` (the same episodes go on); on fresh envs it is dropped."""
        self.network.load_state_dict(state["network"])
        self.optimizer.load_state_dict(state["optimizer"])
        self.rng.bit_generator.state = state["rng"]
        self.steps = int(state["steps"])
        self.updates = int(state["updates"])
        self._allocate(self.config.n_steps)
        if continue_episodes:
            rollout = state["rollout"]
            length = int(rollout["_obs"].shape[0])
            while self._capacity < length:
                self._grow()
            for name in self._rollout_fields():
                getattr(self, name)[:length] = rollout[name].numpy()
            self._length = length


def numpy_optimizer(config: OnPolicyConfig, flat: Any) -> NumpyAdam | NumpyRMSprop:
    """The config's optimiser (Adam or RMSprop) in numpy, on ``flat``'s parameters: a
    learner's ``FlatParameters``, or a population's ``StackedParameters``."""
    if config.optimizer == "adam":
        return NumpyAdam(flat, config.learning_rate, eps=config.adam_eps)
    return NumpyRMSprop(
        flat, config.learning_rate, alpha=config.rmsprop_alpha, eps=config.rmsprop_eps
    )


def minibatch_layout(config: OnPolicyConfig, batch: int) -> tuple[int, int]:
    """(minibatches, minibatch size) of an update over ``batch`` samples: whole-episode
    rollouts can be shorter than ``minibatches``, and then take one sample each."""
    minibatches = min(config.minibatches, batch)
    return minibatches, max(1, batch // minibatches)


def loss_terms(mb: dict[str, np.ndarray], config: OnPolicyConfig) -> LossTerms:
    """A minibatch (``update``'s arrays, with any leading member axis) and the config's loss
    options, as ``actor_critic_gradient`` takes them."""
    return LossTerms(
        obs=mb["obs"],
        actions=mb["actions"],
        old_log_probs=mb["log_probs"],
        old_values=mb["values"],
        advantages=mb["advantages"],
        returns=mb["returns"],
        clip_range=config.clip_range,
        clip_range_value=config.clip_range_value,
        normalize_advantage=config.normalize_advantage,
        value_coef=config.value_coef,
        entropy_coef=config.entropy_coef,
    )


def clipped_surrogate_loss(
    ratio: torch.Tensor, advantages: torch.Tensor, clip_range: float
) -> torch.Tensor:
    """PPO's loss: the mean of -min(ratio * A, clip(ratio, 1 - eps, 1 + eps) * A)."""
    unclipped = ratio * advantages
    clipped = ratio.clamp(1.0 - clip_range, 1.0 + clip_range) * advantages
    return -torch.minimum(unclipped, clipped).mean()


def actor_critic_loss(
    network: ActorCriticNetwork, mb: dict[str, torch.Tensor], config: OnPolicyConfig
) -> tuple[torch.Tensor, dict[str, float]]:
    """``policy_loss + value_coef * value_loss - entropy_coef * entropy`` on a minibatch (the
    autograd reference of ``morl.agents.actor_critic.numpy_policy.actor_critic_gradient``), and its parts.

    The policy loss is the plain policy gradient -mean(A log pi), or PPO's clipped surrogate
    with ``clip_range``; the value loss is the mean squared error of the (optionally clipped)
    values; the advantages are standardised per minibatch with ``normalize_advantage``.
    """
    log_probs, entropies = network.log_prob_and_entropy(mb["obs"], mb["actions"])
    entropy = entropies.mean()
    advantages = mb["advantages"]
    if config.normalize_advantage and advantages.numel() > 1:
        advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
    log_ratio = log_probs - mb["log_probs"]
    ratio = log_ratio.exp()
    if config.clip_range is None:
        policy_loss = -(advantages * log_probs).mean()
    else:
        policy_loss = clipped_surrogate_loss(ratio, advantages, config.clip_range)
    values = network.value(mb["obs"])
    if config.clip_range_value is not None:
        values = mb["values"] + (values - mb["values"]).clamp(
            -config.clip_range_value, config.clip_range_value
        )
    value_loss = F.mse_loss(values, mb["returns"])
    loss = policy_loss + config.value_coef * value_loss - config.entropy_coef * entropy
    with torch.no_grad():
        approx_kl = ((ratio - 1) - log_ratio).mean()
        clip_fraction = (
            ((ratio - 1).abs() > config.clip_range).float().mean().item()
            if config.clip_range is not None
            else 0.0
        )
    return loss, {
        "loss": loss.item(),
        "policy_loss": policy_loss.item(),
        "value_loss": value_loss.item(),
        "entropy": entropy.item(),
        "approx_kl": approx_kl.item(),
        "clip_fraction": clip_fraction,
    }
