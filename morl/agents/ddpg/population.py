"""A population of DDPG/TD3 learners that differ only in scalarizer weights and seed, trained
as one.

Each member is a full ``DDPGLearner`` on the numpy backend: its own replay, n-step windows,
exploration noise, random stream, counters, ``act``, ``policy`` and ``state_dict``, so each
writes the checkpoint of the solo run it stands for. What the population changes is where the
members' actors, critics, targets and Adam moments live: rows of stacked [K, P] arrays
(``morl.agents.stacked``), so that acting is one stacked forward pass of the actors and every
gradient step one call of the solo kernels (``critic_gradient``, ``actor_gradient``, which take
a leading member axis), one Adam step per network and one Polyak step for all K members. The
members step in lockstep (same config, same number of envs), so their gradient steps fall due
together.

The parts that are cheap per member stay per member, in the solo code: exploration noise,
storing transitions, sampling each minibatch and TD3's smoothing draws. A member whose loss
turns NaN or infinite is marked failed: its networks and moments keep the values they had, it
takes no further steps, and the others go on.
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import numpy as np

from morl.agents.ddpg.config import NUMPY_AUTO_MAX_WIDTH
from morl.agents.ddpg.learner import (
    DDPGLearner,
    NumpyMaths,
    actor_gradient,
    critic_gradient,
    polyak_step,
)
from morl.agents.ddpg.numpy_ddpg import NumpyActorMath, NumpyCriticMath
from morl.agents.numpy_optim import NumpyAdam, set_learning_rate
from morl.agents.protocol import VectorStep
from morl.agents.replay import Batch
from morl.agents.stacked import Population, StackedParameters, numpy_backend_problem

# Settings that must be equal across members for them to step together.
_SHARED_SETTINGS = (
    "obs_shape",
    "action_dim",
    "reward_dim",
    "num_envs",
    "total_steps",
    "vector_mode",
)
_BATCH_FIELDS = ("indices", "obs", "actions", "rewards", "next_obs", "discounts", "weights")


def population_problem(config: Any, device: str) -> str | None:
    """Why runs of the DDPG-family ``config`` cannot train as one population, or None."""
    return numpy_backend_problem(
        config,
        device,
        "the DDPG population steps the numpy kernels, which the config's backend does not "
        f"take here (allowed: backend numpy, or auto with networks of at most "
        f"{NUMPY_AUTO_MAX_WIDTH} units, on the CPU)",
    )


class DDPGPopulation(Population):
    """K ``DDPGLearner``s of one config whose acting and gradient steps run batched."""

    shared_settings = _SHARED_SETTINGS
    config_problem = staticmethod(population_problem)

    def __init__(self, members: list[DDPGLearner]) -> None:
        super().__init__(members)
        first = members[0]
        config = self.config
        # The actors, critics and their targets of every member, in DDPGLearner._flats' order.
        self.stacks = [
            StackedParameters([m.actor for m in members]),
            StackedParameters([m.critic for m in members]),
            StackedParameters([m.actor_target for m in members]),
            StackedParameters([m.critic_target for m in members]),
        ]
        actor, critic, actor_target, critic_target = (stack.views() for stack in self.stacks)
        self.maths = NumpyMaths(
            NumpyActorMath(first.actor, actor),
            NumpyCriticMath(first.critic, critic),
            NumpyActorMath(first.actor_target, actor_target),
            NumpyCriticMath(first.critic_target, critic_target),
        )
        self.actor_optimizer = NumpyAdam(
            self.stacks[0], config.actor_learning_rate, eps=config.adam_eps
        )
        self.critic_optimizer = NumpyAdam(
            self.stacks[1],
            config.critic_learning_rate,
            eps=config.adam_eps,
            weight_decay=config.critic_weight_decay,
        )
        self.weights = np.stack([member._weights32 for member in members])
        # The sampled minibatches of all members, as [K, B, ...]; each member's replay
        # samples into its row.
        template = first.replay.batch
        self.batch = SimpleNamespace(
            **{
                name: np.zeros(
                    (len(members), *getattr(template, name).shape), getattr(template, name).dtype
                )
                for name in _BATCH_FIELDS
            }
        )
        self.batch.weights[...] = 1.0  # uniform replay: every importance weight 1
        for k, member in enumerate(members):
            self._share_rows(member, k)
            member.replay.batch = Batch(
                **{name: getattr(self.batch, name)[k] for name in _BATCH_FIELDS}
            )
        self._frozen: dict[int, list[np.ndarray]] = {}

    def _share_rows(self, member: DDPGLearner, k: int) -> None:
        """Keep member ``k``'s networks, gradients and Adam moments in row ``k`` of the stacks,
        so that its own acting and checkpoints read the population's values."""
        for flat, stack in zip(member._flats, self.stacks, strict=True):
            flat.use_row(stack, k)
        member.bind_numpy_maths()
        member._bind_actors(member.config)  # the numpy actors view the moved parameters
        actor_flat, critic_flat = member._flats[:2]
        for own, stacked, flat in (
            (member.actor_optimizer, self.actor_optimizer, actor_flat),
            (member.critic_optimizer, self.critic_optimizer, critic_flat),
        ):
            own.flat = flat
            for name in stacked.moments:
                setattr(own, name, getattr(stacked, name)[k])

    # ----------------------------------------------------------------------------- acting
    def act(self, obs: np.ndarray, explore: bool = True) -> np.ndarray:
        """Every member's actions for its own observations [K, n, obs_dim] -> [K, n, A], each
        with its own exploration noise as its solo ``act`` draws it (rows of failed members
        are zeros: their runs have ended)."""
        obs = np.asarray(obs, dtype=np.float32)
        members = self.members
        if not explore:
            return np.stack([member.act(obs[k], explore=False) for k, member in enumerate(members)])
        first = members[0]
        count, n = obs.shape[0], obs.shape[1]
        warming_up = self.steps < self.config.learning_starts
        actor_actions = None if warming_up else self.maths.actor.forward(obs)
        actions = np.zeros((count, n, first.action_dim), dtype=np.float32)
        for k in self.active:
            actions[k] = members[k].explore(None if warming_up else actor_actions[k], n)
        return actions

    # ----------------------------------------------------------------------------- learning
    def observe(self, steps: list[VectorStep]) -> list[dict[str, float]]:
        """Store each member's vector step and take the gradient steps due, batched; returns
        each member's metrics (as ``DDPGLearner.observe``)."""
        members, active = self.members, self.active
        before = self.steps
        for k in active:
            members[k].store(steps[k])
        self.steps = before + members[0].num_envs
        metrics: list[dict[str, float]] = [{} for _ in members]
        if not active:
            return metrics
        due = members[active[0]].due_gradient_steps(before)  # equal for every member
        if not due:
            return metrics
        if self.config.anneal_learning_rate:
            for k in active:
                members[k]._anneal_learning_rates()
            leader = members[active[0]]
            set_learning_rate(self.actor_optimizer, leader.actor_optimizer.lr)
            set_learning_rate(self.critic_optimizer, leader.critic_optimizer.lr)
        totals = np.zeros(len(members))
        for _ in range(due):
            totals += self.train_step()
        for k in self.active:
            metrics[k] = {"critic_loss": float(totals[k] / due)}
        return metrics

    def train_step(self) -> np.ndarray:
        """One critic step (and, when due, an actor step and a Polyak step) of every active
        member on its own replayed minibatch; returns the critic losses [K] (0 for failed
        members)."""
        members, config = self.members, self.config
        for k in self.active:
            members[k].replay.sample(members[k].rng)
        draws = None
        if config.target_policy_noise > 0:
            draws = np.zeros((len(members), *self.batch.actions.shape[1:]), dtype=np.float32)
            for k in self.active:
                draws[k] = members[k].target_noise_draws()
        # A member's NaN is its own failure, reported once as such below.
        with np.errstate(invalid="ignore", over="ignore"):
            losses, q = critic_gradient(self.maths, self.batch, self.weights, draws, config)
        self._fail_non_finite(losses)
        self._step(self.critic_optimizer, [members[k].critic_optimizer for k in self.active])
        for k in self.active:
            members[k].record_critic_step(float(losses[k]), q[k])
        active = self.active
        if active and members[active[0]].updates % config.policy_delay == 0:
            with np.errstate(invalid="ignore", over="ignore"):
                actor_losses = actor_gradient(
                    self.maths, self.batch.obs, self.weights, self.members[0].vector_mode
                )
            self._fail_non_finite(actor_losses)
            self._step(self.actor_optimizer, [members[k].actor_optimizer for k in self.active])
            for k in self.active:
                members[k].record_actor_step(float(actor_losses[k]))
            polyak_step(self.stacks, np.float32(config.tau))
            self._restore_frozen()
        values = np.asarray(losses, dtype=np.float64).copy()
        values[list(self.failed)] = 0.0
        return values

    def _fail_non_finite(self, losses: np.ndarray) -> None:
        """Mark the active members whose loss is not finite as failed, keeping their values."""
        for k in self.mark_non_finite(losses):
            self._frozen[k] = [array[k].copy() for array in self._state_arrays()]

    def _step(self, optimizer: NumpyAdam, own: list[NumpyAdam]) -> None:
        """Clip each active member's gradient (its own optimiser's rule, on its row), step
        the stacked Adam, and keep the failed members as they were."""
        if self.config.max_grad_norm is not None:
            for member_optimizer in own:
                member_optimizer.clip_grad_norm(self.config.max_grad_norm)
        optimizer.step()
        self._restore_frozen()
        for member_optimizer in own:
            member_optimizer.step_count = optimizer.step_count

    def _state_arrays(self) -> list[np.ndarray]:
        # Every stacked array a step changes: the four networks and both Adams' moments.
        arrays = [stack.values for stack in self.stacks]
        for optimizer in (self.actor_optimizer, self.critic_optimizer):
            arrays.extend(getattr(optimizer, name) for name in optimizer.moments)
        return arrays

    def _restore_frozen(self) -> None:
        for k, kept in self._frozen.items():
            for array, row in zip(self._state_arrays(), kept, strict=True):
                array[k] = row
