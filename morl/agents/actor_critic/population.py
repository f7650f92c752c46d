"""A population of on-policy learners (A2C, PPO, the course report's variants) that differ only
in scalarizer weights and seed, trained as one.

Each member is a full ``OnPolicyLearner`` on the numpy backend: its own rollout, random stream,
counters, ``act``, ``policy`` and ``state_dict``, so each writes the checkpoint of the solo run it
stands for. What the population changes is where the members' parameters, gradients and
optimiser moments live: rows of stacked [K, P] arrays (``morl.agents.stacked``), so that acting
is one stacked forward pass and every gradient step one batched call of the solo kernel
(``actor_critic_gradient``, which takes a leading member axis) and one optimiser step for all
K members. The members step in lockstep (same config, same number of envs), so their rollouts
fill and their updates fall due together.

The parts that are cheap per member stay per member, in the solo code: sampling actions from
the policy's output, storing the rollout, its advantages (one critic pass per rollout) and each
epoch's minibatch order. A member whose loss turns NaN or infinite is marked failed: its
parameters and moments keep their last good values, it takes no further steps, and the others
go on.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from morl.agents.actor_critic.learner import (
    OnPolicyLearner,
    loss_terms,
    minibatch_layout,
    numpy_optimizer,
)
from morl.agents.actor_critic.numpy_policy import NumpyActorCritic, actor_critic_gradient
from morl.agents.numpy_optim import set_learning_rate
from morl.agents.protocol import VectorStep
from morl.agents.stacked import Population, StackedParameters, numpy_backend_problem

# Settings that must be equal across members for them to step together.
_SHARED_SETTINGS = ("obs_shape", "reward_dim", "num_envs", "total_steps", "vector_mode", "discrete")


def population_problem(config: Any, device: str) -> str | None:
    """Why runs of the on-policy ``config`` cannot train as one population, or None."""
    problem = numpy_backend_problem(
        config,
        device,
        "the actor-critic population steps the numpy kernels (allowed: backend numpy or "
        "auto, on the CPU)",
    )
    if problem is not None:
        return problem
    if config.advantage == "full_return":
        return (
            "full-return updates fall due at the end of each member's own episodes; the members "
            "of a population update together (allowed: advantage gae or n_step)"
        )
    if config.target_kl is not None:
        return (
            "target_kl ends each member's epochs at its own time; the members of a population "
            "take their gradient steps together (allowed: target_kl null)"
        )
    return None


class OnPolicyPopulation(Population):
    """K ``OnPolicyLearner``s of one config whose acting and gradient steps run batched."""

    shared_settings = _SHARED_SETTINGS
    config_problem = staticmethod(population_problem)

    def __init__(self, members: list[OnPolicyLearner]) -> None:
        super().__init__(members)
        first = members[0]
        self.parameters = StackedParameters([member.network for member in members])
        self.math = NumpyActorCritic(first.network, self.parameters.views())
        self.optimizer = numpy_optimizer(self.config, self.parameters)
        for k, member in enumerate(members):
            # The member's own acting, checkpoints and optimiser state read its row.
            member._flat.use_row(self.parameters, k)
            member._numpy = NumpyActorCritic(member.network, member._flat.views())
            member.optimizer.flat = member._flat
            for name in self.optimizer.moments:
                setattr(member.optimizer, name, getattr(self.optimizer, name)[k])

    # ----------------------------------------------------------------------------- acting
    def act(self, obs: np.ndarray, explore: bool = True) -> np.ndarray:
        """Every member's actions for its own observations [K, n, *obs_shape] -> [K, n, ...],
        each drawn from its own generator as its solo ``act`` would (rows of failed members
        are zeros: their runs have ended)."""
        obs = np.asarray(obs, dtype=np.float32)
        first = self.members[0]
        if not explore:
            return np.stack(
                [member.act(obs[k], explore=False) for k, member in enumerate(self.members)]
            )
        heads, values = self.math.head_and_value(obs)
        dtype = np.int64 if first.discrete else np.float32
        actions = np.zeros((*obs.shape[:2], *first._action_shape), dtype=dtype)
        for k in self.active:
            actions[k] = self.members[k].sample(heads[k], values[k])
        return actions

    # ----------------------------------------------------------------------------- learning
    def observe(self, steps: list[VectorStep]) -> list[dict[str, float]]:
        """Store each member's vector step and, when the rollouts are full, update every
        member at once; returns each member's metrics (as ``OnPolicyLearner.observe``)."""
        active = self.active
        for k in active:
            self.members[k].store(steps[k])
        self.steps += self.members[0].num_envs
        metrics: list[dict[str, float]] = [{} for _ in self.members]
        if active and self.members[active[0]].update_due():
            for k, update in self._update(active).items():
                self.members[k].record_update(update)
                metrics[k] = update
        return metrics

    def _update(self, active: list[int]) -> dict[int, dict[str, float]]:
        """``OnPolicyLearner.update`` for every active member: the same epochs and
        minibatches, each gradient step one stacked call."""
        members, config = self.members, self.config
        rollouts = {k: members[k].rollout_arrays() for k in active}
        template = rollouts[active[0]]
        batch = template["obs"].shape[0]
        # Failed members' rows stay zero: their gradients are computed and thrown away.
        data = {
            key: np.zeros((len(members), *value.shape), dtype=value.dtype)
            for key, value in template.items()
        }
        for k, rollout in rollouts.items():
            for key, value in rollout.items():
                data[key][k] = value
        rate = members[active[0]].annealed_learning_rate(batch)
        if rate is not None:
            set_learning_rate(self.optimizer, rate)
            for k in active:
                set_learning_rate(members[k].optimizer, rate)
        minibatches, size = minibatch_layout(config, batch)
        rows = np.arange(len(members))[:, None]
        index = np.zeros((len(members), size), dtype=np.int64)
        totals: dict[int, dict[str, float]] = {k: {} for k in active}
        count = 0
        for _ in range(config.epochs):
            # Each member draws its epoch's order from its own generator, as its solo run does.
            orders = (
                {k: members[k].rng.permutation(batch) for k in self.active}
                if minibatches > 1
                else {}
            )
            for start in range(0, size * minibatches, size):
                if minibatches > 1:
                    for k, order in orders.items():
                        index[k] = order[start : start + size]
                    minibatch = {key: value[rows, index] for key, value in data.items()}
                else:
                    minibatch = data
                for k, metrics in self._gradient_step(minibatch).items():
                    for key, value in metrics.items():
                        totals[k][key] = totals[k].get(key, 0.0) + value
                count += 1
        return {k: members[k].end_update(totals[k], count) for k in self.active}

    def _gradient_step(self, minibatch: dict[str, np.ndarray]) -> dict[int, dict[str, float]]:
        """One gradient step of every active member on its rows of ``minibatch``; returns the
        metrics of the members that took it (a member whose loss is not finite fails)."""
        members, config = self.members, self.config
        # A member's NaN is its own failure, reported once as such below.
        with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
            parts = actor_critic_gradient(self.math, loss_terms(minibatch, config))
        self.mark_non_finite(parts["loss"])
        active = self.active
        norms = {}
        for k in active:  # the norms before clipping, as the solo learner records them
            if config.max_grad_norm is not None:
                norms[k] = members[k].optimizer.clip_grad_norm(config.max_grad_norm)
            else:
                grads = members[k]._flat.grads
                norms[k] = float(np.sqrt(np.dot(grads, grads)))
        frozen = list(self.failed)
        arrays = [
            self.parameters.values,
            *(getattr(self.optimizer, m) for m in self.optimizer.moments),
        ]
        if frozen:  # failed members keep their parameters and moments as they were
            saved = [array[frozen].copy() for array in arrays]
        self.optimizer.step()
        if frozen:
            for array, kept in zip(arrays, saved, strict=True):
                array[frozen] = kept
        for k in active:
            members[k].optimizer.step_count = self.optimizer.step_count
        return {
            k: {**{key: float(value[k]) for key, value in parts.items()}, "grad_norm": norms[k]}
            for k in active
        }
