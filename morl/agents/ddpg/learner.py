"""The one off-policy learner for continuous actions: DDPG, with TD3's refinements as options.

Per transition (after ``learning_starts`` steps of uniformly random actions), every
``train_every`` transitions, ``gradient_steps`` times:

1. sample a minibatch from the replay (the DQN family's buffer, storing continuous actions);
2. critic targets y = r + discount * Q'(s', a'), with a' = mu'(s') from the target actor;
   - ``target_policy_noise``: a' gets clipped Gaussian noise (TD3's target smoothing);
   - ``twin_critics``: two critics, and the smaller of their two target values (clipped double
     Q); discount is gamma for a live or truncated next state and 0 for a terminal one
     (``n_step`` > 1: r sums n discounted rewards, s' is n steps on and discount is gamma^n);
3. one Adam step on the critics' squared error (summed over the critics);
4. every ``policy_delay`` critic steps: one Adam step of the actor on -Q1(s, mu(s)), then a
   Polyak step of the target actor and critics (TD3's delayed updates).

The actor's tanh output lives in [-1, 1]; the env gets it scaled to its Box bounds, so noise,
replay and critics all work in that normalised space.

Multi-objective rewards: in scalar mode the critic learns the linearly scalarized return. In
vector mode every critic has one output per objective, the actor maximises w . Q1, and with twin
critics each transition's target is the vector of the critic whose w . Q' is smaller. Both need
a linear scalarizer (see ``DDPGConfig.scalarizer_problem``).
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np
import torch
from gymnasium import spaces

from morl.agents.ddpg.config import DDPGConfig
from morl.agents.ddpg.networks import CriticEnsemble, DeterministicActor, NumpyActor
from morl.agents.ddpg.numpy_ddpg import NumpyActorMath, NumpyCriticMath, numpy_critic_targets
from morl.agents.exploration import make_noise
from morl.agents.nstep import NStepAccumulator
from morl.agents.numpy_optim import FlatParameters, NumpyAdam, linearly_decayed, set_learning_rate
from morl.agents.protocol import (
    NonFiniteLossError,
    RunSettings,
    Supports,
    VectorStep,
    linear_weights,
)
from morl.agents.replay import BatchTensors, ReplayBuffer, replay_capacity
from morl.agents.update_metrics import MetricMeans

_METRIC_NAMES = ("critic_loss", "actor_loss", "q_mean")


def critic_targets(
    rewards: torch.Tensor,
    discounts: torch.Tensor,
    next_q: torch.Tensor,
    weights: torch.Tensor | None = None,
) -> torch.Tensor:
    """TD targets [B, d] = rewards [B, d] + discounts [B] * the chosen next value.

    ``next_q`` [E, B, d] are the target critics' values of (s', a'). With one critic that value
    is taken; with several, per transition the critic of the smallest value (d = 1) or of the
    smallest w . Q' (d > 1, ``weights`` [d]): its whole vector is taken, so the objectives of one
    target come from one critic.
    """
    if next_q.shape[0] == 1:
        chosen = next_q[0]
    elif next_q.shape[2] == 1:
        chosen = next_q.amin(dim=0)
    else:
        if weights is None:
            raise ValueError("several vector-valued critics need the scalarizer's weights")
        lowest = (next_q @ weights).argmin(dim=0)  # [B]
        index = lowest.view(1, -1, 1).expand(1, -1, next_q.shape[2])
        chosen = next_q.gather(0, index).squeeze(0)
    return rewards + discounts.unsqueeze(1) * chosen


def smoothed_target_actions(actions: Any, draws: Any, std: float, clip: float) -> Any:
    """TD3's target policy smoothing: clip(actions + clip(std * draws, -clip, clip), -1, 1),
    for numpy arrays or tensors; ``draws`` are standard normal."""
    return (actions + (draws * std).clip(-clip, clip)).clip(-1.0, 1.0)


class NumpyMaths(NamedTuple):
    """The numpy passes of a learner's four networks (or a population's stacked ones)."""

    actor: NumpyActorMath
    critic: NumpyCriticMath
    actor_target: NumpyActorMath
    critic_target: NumpyCriticMath


def critic_gradient(
    maths: NumpyMaths,
    batch: Any,
    weights: np.ndarray,
    draws: np.ndarray | None,
    config: DDPGConfig,
) -> tuple[np.ndarray, np.ndarray]:
    """Fill the critics' flat gradient with d loss / d parameters of their summed squared
    errors on a replayed ``batch`` (obs, actions, rewards, next_obs, discounts), the targets
    from the target actor (smoothed with ``draws``, TD3) and target critics; returns the loss
    and the Q-values [E, B, value_dim]. With a leading member axis on the parameters and the
    batch (``weights`` [K, d], ``draws`` [K, B, A]), one loss per member [K]."""
    if config.vector_mode:
        rewards = batch.rewards
    else:
        rewards = (batch.rewards @ weights[..., :, None])[..., 0][..., None]
    next_actions = maths.actor_target.forward(batch.next_obs)
    if draws is not None:
        next_actions = smoothed_target_actions(
            next_actions,
            draws,
            np.float32(config.target_policy_noise),
            np.float32(config.target_noise_clip),
        )
    next_q = maths.critic_target.forward(batch.next_obs, next_actions)
    targets = numpy_critic_targets(rewards, batch.discounts, next_q, weights)
    cache: list = []
    q = maths.critic.forward(batch.obs, batch.actions, cache=cache)
    diff = q - targets[..., None, :, :]  # the same targets for every critic
    loss = np.square(diff).mean(axis=(-2, -1)).sum(axis=-1)
    diff *= np.float32(2.0 / (diff.shape[-2] * diff.shape[-1]))
    maths.critic.backward(cache, diff)
    return loss, q


def actor_gradient(
    maths: NumpyMaths, obs: np.ndarray, weights: np.ndarray, vector_mode: bool
) -> np.ndarray:
    """Fill the actor's flat gradient with d loss / d parameters of -mean Q1(s, mu(s)), or of
    -mean w . Q1 in ``vector_mode`` (the critic's weights get none); returns the loss (one
    per member with a member axis, ``weights`` [K, d])."""
    actor_cache: list = []
    actions = maths.actor.forward(obs, actor_cache)
    critic_cache: list = []
    q1 = maths.critic.forward(obs, actions, first_only=True, cache=critic_cache)[..., 0, :, :]
    if vector_mode:
        scalar_q = (q1 @ weights[..., :, None])[..., 0]
        per_sample = weights
    else:
        scalar_q = q1[..., 0]
        per_sample = np.ones((*weights.shape[:-1], 1), dtype=np.float32)
    loss = -scalar_q.mean(axis=-1)
    batch = obs.shape[-2]
    grad_q = np.broadcast_to(
        (-per_sample / np.float32(batch))[..., None, None, :], (*q1.shape[:-2], 1, *q1.shape[-2:])
    )
    grad_actions = maths.critic.backward(critic_cache, grad_q, weight_grads=False)
    maths.actor.backward(actor_cache, grad_actions)
    return loss


def polyak_step(flats: list[Any], tau: np.float32) -> None:
    """Move the target actor and critics (``flats[2]``, ``flats[3]``) towards the online ones
    (``flats[0]``, ``flats[1]``) by ``tau``: flat parameters, or a population's stacked ones."""
    for target, online in ((2, 0), (3, 1)):
        target_values, online_values = flats[target].values, flats[online].values
        target_values += tau * (online_values - target_values)


@torch.no_grad()
def polyak_update(target: list[torch.Tensor], online: list[torch.Tensor], tau: float) -> None:
    """target <- tau * online + (1 - tau) * target, in place, for every pair of tensors."""
    torch._foreach_lerp_(target, online, tau)


class DDPGLearner:
    """DDPG/TD3 agent over ``num_envs`` envs with a one-dimensional, bounded Box action space."""

    supports = Supports(
        action_spaces=(spaces.Box,),
        non_linear=False,
        without_utility=False,
        note="linear scalarizers (the actor maximises w . Q)",
    )

    def __init__(
        self,
        config: DDPGConfig,
        action_space: spaces.Space,
        run: RunSettings,
    ) -> None:
        self.config = config
        run.apply(self)
        scalarizer = run.scalarizer
        low, high = self._check_spaces(action_space)
        problem = config.scalarizer_problem(scalarizer)
        if problem is not None:
            raise ValueError(problem)
        self.action_space = action_space
        self.action_dim = int(action_space.shape[0])
        self._low32 = action_space.low.astype(np.float32)
        self._high32 = action_space.high.astype(np.float32)
        self._scale = (high - low) / 2.0
        self._bias = (high + low) / 2.0
        self.weights = linear_weights(scalarizer, self.reward_dim)
        self.vector_mode = bool(config.vector_mode)
        value_dim = self.reward_dim if self.vector_mode else 1

        torch.set_num_threads(config.torch_threads)
        self._build_networks(config, value_dim)
        self._build_optimizers(config)
        self._bind_actors(config)

        self.rng = np.random.default_rng(self.seed)
        self.noise = make_noise(config, self.num_envs, self.action_dim)
        capacity = replay_capacity(config.buffer_size, config.batch_size, self.total_steps)
        self.replay = ReplayBuffer(
            capacity,
            self.obs_shape,
            self.reward_dim,
            config.batch_size,
            action_shape=(self.action_dim,),
            action_dtype=np.float32,
        )
        self.nstep = NStepAccumulator(config.n_step, config.gamma, self.num_envs, self.replay.add)
        self.bind_batch_tensors()
        self.steps = 0
        self.updates = 0  # critic gradient steps
        self.actor_updates = 0
        self._pending: np.ndarray | None = None  # the normalised actions of the last act()
        self._metrics = MetricMeans(_METRIC_NAMES)
        self._last_critic_loss = float("nan")

    def _check_spaces(self, action_space: spaces.Space) -> tuple[np.ndarray, np.ndarray]:
        """Refuse observations that are not flat and action spaces that are not a bounded 1-D
        Box; return the action bounds as float64."""
        if len(self.obs_shape) != 1:
            raise ValueError(
                f"the MLP actor and critic need flat observations, got {self.obs_shape}"
            )
        if not isinstance(action_space, spaces.Box) or len(action_space.shape) != 1:
            raise ValueError(
                f"DDPG/TD3 agents act in a one-dimensional Box action space, not {action_space} "
                "(for Discrete actions use a DQN-family or actor-critic preset)"
            )
        low = np.asarray(action_space.low, dtype=np.float64)
        high = np.asarray(action_space.high, dtype=np.float64)
        if not (np.isfinite(low).all() and np.isfinite(high).all() and (high > low).all()):
            raise ValueError(
                f"DDPG/TD3 scale the actor's tanh output to the action bounds, which must be "
                f"finite with low < high; got low={low.tolist()}, high={high.tolist()}"
            )
        return low, high

    def _build_networks(self, config: DDPGConfig, value_dim: int) -> None:
        """The actor, the critic ensemble and their targets, drawn from the run's seed."""
        generator = torch.Generator().manual_seed(self.seed)
        obs_dim = self.obs_shape[0]
        self.actor = DeterministicActor(
            obs_dim,
            self.action_dim,
            config.actor_hidden_sizes,
            config.final_layer_init,
            generator=generator,
        ).to(self.device)
        self.critic = CriticEnsemble(
            2 if config.twin_critics else 1,
            obs_dim,
            self.action_dim,
            value_dim,
            config.critic_hidden_sizes,
            config.critic_action_layer,
            config.final_layer_init,
            generator=generator,
        ).to(self.device)
        self.actor_target = copy.deepcopy(self.actor).requires_grad_(False)
        self.critic_target = copy.deepcopy(self.critic).requires_grad_(False)

    def _build_optimizers(self, config: DDPGConfig) -> None:
        """The backend's Adams: numpy ones on flat parameter arrays, or torch's fused ones."""
        self.backend = config.resolved_backend(self.device)
        self.actor_optimizer: torch.optim.Optimizer | NumpyAdam
        self.critic_optimizer: torch.optim.Optimizer | NumpyAdam
        if self.backend == "numpy":
            # Each network's parameters become views of one flat array, which numpy updates in
            # place: the Polyak step is then one expression per network.
            self._flats = [
                FlatParameters(module)
                for module in (self.actor, self.critic, self.actor_target, self.critic_target)
            ]
            self.bind_numpy_maths()
            actor_flat, critic_flat = self._flats[:2]
            self.actor_optimizer = NumpyAdam(
                actor_flat, config.actor_learning_rate, eps=config.adam_eps
            )
            self.critic_optimizer = NumpyAdam(
                critic_flat,
                config.critic_learning_rate,
                eps=config.adam_eps,
                weight_decay=config.critic_weight_decay,
            )
            self._weights32 = self.weights.astype(np.float32)
        else:
            fused = self.device.type in ("cpu", "cuda")
            self.actor_optimizer = torch.optim.Adam(
                self.actor.parameters(),
                lr=config.actor_learning_rate,
                eps=config.adam_eps,
                fused=fused,
            )
            self.critic_optimizer = torch.optim.Adam(
                self.critic.parameters(),
                lr=config.critic_learning_rate,
                eps=config.adam_eps,
                weight_decay=config.critic_weight_decay,
                fused=fused,
            )

    def bind_numpy_maths(self) -> None:
        """The numpy passes of the four networks, on their flat parameters (wherever those
        live: a population moves them into its stacks)."""
        actor_flat, critic_flat, actor_target_flat, critic_target_flat = self._flats
        self._actor_math = NumpyActorMath(self.actor, actor_flat.views())
        self._critic_math = NumpyCriticMath(self.critic, critic_flat.views())
        self._actor_target_math = NumpyActorMath(self.actor_target, actor_target_flat.views())
        self._critic_target_math = NumpyCriticMath(self.critic_target, critic_target_flat.views())

    def _bind_actors(self, config: DDPGConfig) -> None:
        """The parameter lists the updates step, and the numpy actors that act on the CPU."""
        self._actor_params = list(self.actor.parameters())
        self._critic_params = list(self.critic.parameters())
        self._target_params = [*self.actor_target.parameters(), *self.critic_target.parameters()]
        self._online_params = [*self._actor_params, *self._critic_params]
        self.numpy_actor = NumpyActor(self.actor) if self.device.type == "cpu" else None
        self.greedy_actor = self.actor if config.greedy_actor == "online" else self.actor_target
        if self.device.type != "cpu":
            self.numpy_greedy_actor = None
        elif self.greedy_actor is self.actor:
            self.numpy_greedy_actor = self.numpy_actor
        else:
            # Views of the target's parameters, which the Polyak steps update in place.
            self.numpy_greedy_actor = NumpyActor(self.actor_target)

    def bind_batch_tensors(self) -> None:
        """Tensors of the replay's preallocated batch arrays (``BatchTensors``) and the
        scalarizer's weights, on the learner's device."""
        names = ("obs", "actions", "rewards", "next_obs", "discounts")
        self._batch_tensors = BatchTensors(self.replay.batch, names, self.device)
        self._batch = self._batch_tensors.tensors
        self._weights_t = torch.tensor(self.weights, dtype=torch.float32, device=self.device)

    # ----------------------------------------------------------------------------- acting
    def to_env_actions(self, normalised: np.ndarray) -> np.ndarray:
        """Actions in [-1, 1] scaled to the Box's bounds (clipped, so never outside it)."""
        scaled = self._bias + self._scale * np.asarray(normalised, dtype=np.float64)
        return np.clip(scaled.astype(np.float32), self._low32, self._high32)

    def from_env_actions(self, actions: np.ndarray) -> np.ndarray:
        """The inverse of ``to_env_actions``, clipped to [-1, 1]."""
        normalised = (np.asarray(actions, dtype=np.float64) - self._bias) / self._scale
        return np.clip(normalised, -1.0, 1.0).astype(np.float32)

    def actor_actions(self, obs: np.ndarray, greedy: bool = False) -> np.ndarray:
        """The online actor's actions in [-1, 1] for observations [n, obs_dim]; with
        ``greedy``, those of the actor that ``greedy_actor`` names."""
        obs = np.asarray(obs, dtype=np.float32)
        numpy_actor = self.numpy_greedy_actor if greedy else self.numpy_actor
        if numpy_actor is not None:
            return numpy_actor(obs)
        with torch.inference_mode():
            tensor = torch.as_tensor(obs, device=self.device)
            return (self.greedy_actor if greedy else self.actor)(tensor).cpu().numpy()

    def act(self, obs: np.ndarray, explore: bool = True) -> np.ndarray:
        """Actions for observations [n, obs_dim], in the env's bounds: uniformly random before
        ``learning_starts``, then the online actor's plus exploration noise (``explore``), or
        the greedy actor's alone (``greedy_actor``: the online or the target actor)."""
        n = np.asarray(obs).shape[0]
        if not explore:
            return self.to_env_actions(self.actor_actions(obs, greedy=True))
        warming_up = self.steps < self.config.learning_starts
        return self.explore(None if warming_up else self.actor_actions(obs), n)

    def explore(self, actor_actions: np.ndarray | None, n: int) -> np.ndarray:
        """The env actions of ``n`` exploring steps: the actor's actions ([n, action_dim] in
        [-1, 1]) plus exploration noise, or uniformly random ones where ``actor_actions`` is
        None (before ``learning_starts``); keeps what ``observe`` stores. A population calls
        it with each member's rows of its stacked forward pass."""
        if actor_actions is None:
            normalised = self.rng.uniform(-1.0, 1.0, size=(n, self.action_dim))
        else:
            normalised = actor_actions + self.noise.sample(self.rng, n)
        normalised = np.clip(normalised, -1.0, 1.0).astype(np.float32)
        self._pending = normalised
        return self.to_env_actions(normalised)

    def policy(self) -> Callable[[np.ndarray], np.ndarray]:
        """The deterministic policy for one (unbatched) observation."""

        def act_greedily(obs: np.ndarray) -> np.ndarray:
            return self.act(np.asarray(obs, dtype=np.float32)[None], explore=False)[0]

        return act_greedily

    # ----------------------------------------------------------------------------- learning
    def observe(self, step: VectorStep) -> dict[str, float]:
        """Store one vector step and learn when due; returns the mean critic loss of the
        gradient steps taken (``{"critic_loss": ...}``) or an empty dict when none was due.

        The actions stored are the normalised ones of the last ``act``; a step that no ``act``
        produced (e.g. logged data) has its env actions mapped back to [-1, 1].
        """
        before = self.steps
        self.store(step)
        due = self.due_gradient_steps(before)
        if not due:
            return {}
        if self.config.anneal_learning_rate:
            self._anneal_learning_rates()
        total = 0.0
        for _ in range(due):
            total += self.train_step()
        return {"critic_loss": total / due}

    def store(self, step: VectorStep) -> None:
        """Add one vector step's transitions to the replay (through the n-step windows)."""
        actions = self._pending
        self._pending = None
        if actions is None or actions.shape[0] != step.obs.shape[0]:
            actions = self.from_env_actions(step.actions)
        terminated = np.asarray(step.terminated, dtype=bool)
        truncated = np.asarray(step.truncated, dtype=bool)
        push = self.nstep.push
        for i in range(step.obs.shape[0]):
            push(
                i,
                step.obs[i],
                actions[i],
                step.rewards[i],
                step.next_obs[i],
                bool(terminated[i]),
                bool(truncated[i]),
            )
        self.noise.reset(terminated | truncated)
        self.steps += step.obs.shape[0]

    def due_gradient_steps(self, before: int) -> int:
        """How many gradient steps are due now that the step count went from ``before`` to
        ``steps``: none during the warm-up or while the replay holds less than a batch."""
        config, after = self.config, self.steps
        if after < config.learning_starts or len(self.replay) < config.batch_size:
            return 0
        return (after // config.train_every - before // config.train_every) * config.gradient_steps

    def _anneal_learning_rates(self) -> None:
        config, steps, total = self.config, self.steps, self.total_steps
        actor_rate = linearly_decayed(config.actor_learning_rate, steps, total)
        set_learning_rate(self.actor_optimizer, actor_rate)
        set_learning_rate(
            self.critic_optimizer, linearly_decayed(config.critic_learning_rate, steps, total)
        )

    def train_step(self) -> float:
        """One critic gradient step (and, when due, an actor step and a target update) on a
        replayed minibatch; returns the critic loss."""
        config = self.config
        self.replay.sample(self.rng)
        if self.backend == "numpy":
            return self._numpy_train_step()
        self._batch_tensors.load()
        batch = self._batch
        obs, actions = batch["obs"], batch["actions"]
        rewards = batch["rewards"] if self.vector_mode else (batch["rewards"] @ self._weights_t)
        if not self.vector_mode:
            rewards = rewards.unsqueeze(1)
        with torch.no_grad():
            next_actions = self.actor_target(batch["next_obs"])
            if config.target_policy_noise > 0:
                drawn = self.rng.standard_normal(tuple(next_actions.shape), dtype=np.float32)
                next_actions = smoothed_target_actions(
                    next_actions,
                    torch.from_numpy(drawn).to(self.device),
                    config.target_policy_noise,
                    config.target_noise_clip,
                )
            next_q = self.critic_target(batch["next_obs"], next_actions)
            targets = critic_targets(rewards, batch["discounts"], next_q, self._weights_t)
        q = self.critic(obs, actions)
        # The critics' mean squared errors, summed over the critics (as TD3 sums its two).
        critic_loss = (q - targets).square().mean(dim=(1, 2)).sum()
        value = float(critic_loss.detach())
        if not np.isfinite(value):
            raise NonFiniteLossError(self.steps, self.updates, value)
        self.critic_optimizer.zero_grad(set_to_none=True)
        critic_loss.backward()
        if config.max_grad_norm is not None:
            torch.nn.utils.clip_grad_norm_(self._critic_params, config.max_grad_norm)
        self.critic_optimizer.step()
        self.updates += 1
        self._last_critic_loss = value
        self._metrics.add("critic_loss", value)
        if self._metrics.count("q_mean") == 0:
            self._metrics.add("q_mean", float(q.detach()[0].mean()))
        if self.updates % config.policy_delay == 0:
            self._actor_step(obs)
            polyak_update(self._target_params, self._online_params, config.tau)
        return value

    def _numpy_train_step(self) -> float:
        """``train_step``'s arithmetic in numpy (``morl.agents.ddpg.numpy_ddpg``), through
        the kernels a population shares (``critic_gradient``, ``actor_gradient``)."""
        config = self.config
        draws = self.target_noise_draws()
        batch, weights = self.replay.batch, self._weights32
        values, q = critic_gradient(self.numpy_maths(), batch, weights, draws, config)
        value = float(values)
        if not np.isfinite(value):
            raise NonFiniteLossError(self.steps, self.updates, value)
        if config.max_grad_norm is not None:
            self.critic_optimizer.clip_grad_norm(config.max_grad_norm)
        self.critic_optimizer.step()
        self.record_critic_step(value, q)
        if self.updates % config.policy_delay == 0:
            loss = actor_gradient(self.numpy_maths(), batch.obs, weights, self.vector_mode)
            actor_value = float(loss)
            if not np.isfinite(actor_value):
                raise NonFiniteLossError(self.steps, self.updates, actor_value)
            if config.max_grad_norm is not None:
                self.actor_optimizer.clip_grad_norm(config.max_grad_norm)
            self.actor_optimizer.step()
            self.record_actor_step(actor_value)
            polyak_step(self._flats, np.float32(config.tau))
        return value

    def numpy_maths(self) -> NumpyMaths:
        """The numpy forward and backward passes of the four networks."""
        return NumpyMaths(
            self._actor_math, self._critic_math, self._actor_target_math, self._critic_target_math
        )

    def target_noise_draws(self) -> np.ndarray | None:
        """This step's standard normal draws for TD3's target smoothing, [batch, action_dim]
        from the learner's generator, or None without it."""
        if self.config.target_policy_noise <= 0:
            return None
        shape = (self.replay.batch.obs.shape[0], self.action_dim)
        return self.rng.standard_normal(shape, dtype=np.float32)

    def record_critic_step(self, value: float, q: np.ndarray) -> None:
        """Count a critic gradient step of loss ``value`` whose Q-values were ``q``
        [E, B, value_dim] into the updates and metrics."""
        self.updates += 1
        self._last_critic_loss = value
        self._metrics.add("critic_loss", value)
        if self._metrics.count("q_mean") == 0:
            self._metrics.add("q_mean", float(q[0].mean()))

    def record_actor_step(self, value: float) -> None:
        """Count an actor gradient step of loss ``value``."""
        self.actor_updates += 1
        self._metrics.add("actor_loss", value)

    def _actor_step(self, obs: torch.Tensor) -> None:
        # The critic's weights get no gradient from the actor's loss: switching them off skips
        # the weight-gradient matmuls, a third of the backward pass through the critic.
        for parameter in self._critic_params:
            parameter.requires_grad_(False)
        try:
            q = self.critic(obs, self.actor(obs), first_only=True)[0]
            scalar_q = q @ self._weights_t if self.vector_mode else q[:, 0]
            actor_loss = -scalar_q.mean()
            value = float(actor_loss.detach())
            if not np.isfinite(value):
                raise NonFiniteLossError(self.steps, self.updates, value)
            self.actor_optimizer.zero_grad(set_to_none=True)
            actor_loss.backward()
        finally:
            for parameter in self._critic_params:
                parameter.requires_grad_(True)
        if self.config.max_grad_norm is not None:
            torch.nn.utils.clip_grad_norm_(self._actor_params, self.config.max_grad_norm)
        self.actor_optimizer.step()
        self.actor_updates += 1
        self._metrics.add("actor_loss", value)

    def take_metrics(self) -> dict[str, float]:
        """Means since the previous call (which resets them): ``critic_loss`` and
        ``actor_loss`` over the updates, ``q_mean`` (mean Q1 of a replayed batch) of the first
        update; NaN where there was none. With ``step`` and ``update`` (critic steps)."""
        return {"step": self.steps, "update": self.updates, **self._metrics.take()}

    def progress(self) -> dict[str, float]:
        """For a progress bar: the last critic loss."""
        return {"critic_loss": self._last_critic_loss}

    # ----------------------------------------------------------------------------- state
    def state_dict(self, include_replay: bool = False) -> dict[str, Any]:
        """Everything needed to act and to continue training exactly (replay when asked)."""

        def copied(module: torch.nn.Module) -> dict[str, torch.Tensor]:
            return {k: v.detach().cpu().clone() for k, v in module.state_dict().items()}

        return {
            "config": self.config.to_dict(),
            **self.run_settings.to_state(),
            "action_space": {
                "low": self.action_space.low.astype(float).tolist(),
                "high": self.action_space.high.astype(float).tolist(),
            },
            "steps": self.steps,
            "updates": self.updates,
            "actor_updates": self.actor_updates,
            "rng": self.rng.bit_generator.state,
            "actor": copied(self.actor),
            "critic": copied(self.critic),
            "actor_target": copied(self.actor_target),
            "critic_target": copied(self.critic_target),
            # Copies: a live optimiser state dict aliases its moment tensors.
            "actor_optimizer": copy.deepcopy(self.actor_optimizer.state_dict()),
            "critic_optimizer": copy.deepcopy(self.critic_optimizer.state_dict()),
            "noise": self.noise.state_dict(),
            "replay": self.replay.state_dict() if include_replay else None,
            "nstep": self.nstep.state_dict() if include_replay else None,
        }

    def load_state_dict(self, state: dict[str, Any], continue_episodes: bool = False) -> None:
        """Restore ``state_dict``'s output. The exploration noise's state is kept only with
        ``continue_episodes`` (the same episodes go on); fresh episodes start it at 0."""
        self.actor.load_state_dict(state["actor"])
        self.critic.load_state_dict(state["critic"])
        self.actor_target.load_state_dict(state["actor_target"])
        self.critic_target.load_state_dict(state["critic_target"])
        self.actor_optimizer.load_state_dict(state["actor_optimizer"])
        self.critic_optimizer.load_state_dict(state["critic_optimizer"])
        self.rng.bit_generator.state = state["rng"]
        self.steps = int(state["steps"])
        self.updates = int(state["updates"])
        self.actor_updates = int(state["actor_updates"])
        if state.get("replay") is not None:
            self.replay.load_state_dict(state["replay"])
        if continue_episodes and state.get("noise"):
            self.noise.load_state_dict(state["noise"])
        if state.get("nstep") is not None:
            self.nstep.load_state_dict(state["nstep"])
            if not continue_episodes:
                # The envs start afresh: the saved partial windows end here as truncations.
                self.nstep.flush_truncated()

    @classmethod
    def from_state_dict(
        cls, state: dict[str, Any], device: str = "cpu", continue_episodes: bool = False
    ) -> DDPGLearner:
        """Rebuild a learner from ``state_dict``'s output (see ``load_state_dict``)."""
        low = np.asarray(state["action_space"]["low"], dtype=np.float32)
        high = np.asarray(state["action_space"]["high"], dtype=np.float32)
        learner = cls(
            DDPGConfig.from_dict(state["config"]),
            spaces.Box(low, high, dtype=np.float32),
            RunSettings.from_state(state, device=device),
        )
        learner.load_state_dict(state, continue_episodes=continue_episodes)
        return learner
