"""GPI-LS (Alegre, Bazzan, Roijers, Nowé and da Silva, AAMAS 2023): the ``gpi_ls`` option of
the DQN core, a multi-policy method.

Like Envelope it learns one network Q(s, w) over the observation and the linear weights w
(concatenated), with a value vector per action. What it adds is *which* weights it learns, and
how it acts:

- **Generalized policy improvement (GPI).** With a set of weights ``M = (w_1 .. w_k)`` learned
  so far, the action under any weights w is the best of all their policies valued under w:
  ``argmax_a max_i  w . Q(s, a, w_i)``. This is never worse than any one of them (Barreto et
  al., 2017), so the set's policy for a weight nobody trained at is already good.
- **Linear support.** Training goes in rounds of ``steps_per_weight`` transitions. Before a
  round, each weight of the previous round is valued by the GPI policy (``gpi_eval_episodes``
  greedy episodes, discounted by gamma) and offered to a partial convex coverage set
  (``morl.agents.dqn.linear_support``). The round then learns the corner weight of that set where
  the GPI policy gains most over it, beside the set's own weights and the next
  ``gpi_corner_weights`` corners; each episode acts under one of them, drawn at its start
  (the first under the proposed weight). The first rounds take the simplex's corners.
- **The update.** Each gradient step replays a batch under the weights the envs are acting
  under, and (once the set holds more than one weight) the same batch again under weights drawn
  from it. The target under w is DQN's, ``r + gamma^n Q_target(s', a*, w)`` with
  ``a* = argmax_a w . Q_select(s', a, w)`` (Q_select the target network, or the online one
  with ``double_q``), and a transition's replay priority is ``|w . (y - Q(s, a, w))|`` under
  the acting weights.

Where this differs from morl-baselines' ``GPILS`` (its ``gpi_pd.py``, with ``dyna`` and
``gpi_pd`` off), the ``gpi_ls`` preset says so beside each setting.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F
from gymnasium import spaces

from morl.agents.dqn.envelope import EnvelopeLearner
from morl.agents.dqn.linear_support import LinearSupport, unique_weights
from morl.agents.protocol import Supports, VectorStep

# A policy over a batch: observations [n, *obs] and one weight vector per row [n, d] -> actions.
WeightedGreedy = Callable[[np.ndarray, np.ndarray], np.ndarray]
# Measures a policy: (policy, weights [k, d]) -> its mean discounted vector return per weight.
PolicyValues = Callable[[WeightedGreedy, np.ndarray], np.ndarray]


def gpi_actions(q: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Generalized policy improvement over k policies: ``q[j, i, a]`` is the value vector
    ``Q(s_j, a, w_i)`` of policy i, ``[n, k, A, d]``; ``weights [n, d]`` the weights each row acts
    under. Returns ``argmax_a max_i w_j . q[j, i, a]`` per row, ``[n]``; ties go to the lowest
    policy, then the lowest action."""
    rows, _, actions, _ = q.shape
    scores = np.einsum("nkad,nd->nka", q, weights).reshape(rows, -1)
    return scores.argmax(axis=1) % actions


class GPILSLearner(EnvelopeLearner):
    """The DQN core with ``gpi_ls=True``: a weight-conditioned Q(s, w), trained on the weights
    that linear support proposes, acting by GPI over them (see the module docstring)."""

    supports = Supports(
        action_spaces=(spaces.Discrete,),
        non_linear=False,
        without_utility=False,
        note="linear scalarizers: one run learns a set of linear preferences and acts by GPI "
        "over them; the run's weights are its default one",
    )
    method = "gpi_ls"
    selects_weights = True  # the training loop calls begin_round when round_due

    def __init__(self, config: Any, *args: Any, **kwargs: Any) -> None:
        super().__init__(config, *args, **kwargs)
        self.linear_support = LinearSupport(self.reward_dim)
        self.support = np.zeros((0, self.reward_dim), dtype=np.float32)  # M: GPI's policies
        self.rounds = 0  # rounds begun
        budget = config.weight_budget
        self.weight_budget = budget or max(1, self.total_steps // config.steps_per_weight)

    # ------------------------------------------------------------------------------- acting
    def support_q(self, obs: np.ndarray, support: np.ndarray) -> np.ndarray:
        """``Q(s_j, a, w_i)`` of each observation under each weight of ``support``:
        ``[n, k, A, d]``."""
        return self._support_q(obs, self._preference(support, len(support)))

    def _support_q(self, obs: np.ndarray, simplex_support: np.ndarray) -> np.ndarray:
        # support_q for weights already on the simplex: the acting path checks them once.
        obs = np.asarray(obs, dtype=np.float32)
        count = len(simplex_support)
        rows = np.repeat(obs, count, axis=0)
        inputs = np.concatenate([rows, np.tile(simplex_support, (obs.shape[0], 1))], axis=1)
        q = super(EnvelopeLearner, self).q_values(inputs)
        return q.reshape(obs.shape[0], count, self.num_actions, self.reward_dim)

    def gpi_greedy(self, support: np.ndarray) -> WeightedGreedy:
        """The GPI policy over ``support``'s policies (its own weights' greedy policy while
        ``support`` is empty)."""
        if len(support):
            support = self._preference(support, len(support))

        def act(obs: np.ndarray, weights: np.ndarray) -> np.ndarray:
            preference = self._preference(weights, np.shape(obs)[0])
            if len(support) == 0:
                return super(GPILSLearner, self).greedy_actions(obs, preference)
            return gpi_actions(self._support_q(obs, support), preference)

        return act

    def greedy_actions(self, obs: np.ndarray, weights: Any = None) -> np.ndarray:
        """The GPI action under ``weights`` (one vector or one per observation; default: the
        run's own) over the policies of the current weight set."""
        return self.gpi_greedy(self.support)(np.asarray(obs, dtype=np.float32), weights)

    def observe(self, step: VectorStep) -> dict[str, float]:
        """As the DQN core's; an env whose episode ended acts next under a weight of the set."""
        metrics = super(EnvelopeLearner, self).observe(step)
        ended = np.flatnonzero(np.logical_or(step.terminated, step.truncated))
        if ended.size:
            self.acting_weights[ended] = self._drawn_from_support(ended.size)
        return metrics

    def _drawn_from_support(self, count: int) -> np.ndarray:
        if len(self.support) == 0:
            return np.broadcast_to(self.default_weights, (count, self.reward_dim))
        return self.support[self.rng.integers(len(self.support), size=count)]

    def progress(self) -> dict[str, float]:
        """For a progress bar: the exploration rate and the round."""
        return {"eps": self.epsilon, "round": float(self.rounds)}

    # ------------------------------------------------------------------------ weight rounds
    def round_due(self) -> bool:
        """Whether the next round should begin now (before the next step)."""
        if self.linear_support.ended or self.rounds >= self.weight_budget:
            return False
        return self.steps >= self.rounds * self.config.steps_per_weight

    def begin_round(self, values: PolicyValues) -> np.ndarray | None:
        """Value the last round's weights, let linear support propose the next weight, and
        train on it from now on; returns it (None when no corner weight is left, and the
        current set trains on). ``values`` measures a policy under weights (see
        ``PolicyValues``)."""
        support = self.linear_support
        if self.rounds > 0:
            found = values(self.gpi_greedy(self.support), self.support)
            for value, weight in zip(found, self.support, strict=True):
                support.add_solution(value, weight)
        coverage = support.support.astype(np.float32)

        def gpi_values(corners: np.ndarray) -> np.ndarray:
            return values(self.gpi_greedy(coverage), corners)

        weight = support.next_weight(gpi_values, self.rng)
        if weight is None:
            return None
        trained = [coverage, support.queued(self.config.gpi_corner_weights), weight[None]]
        self.support = unique_weights(np.vstack(trained)).astype(np.float32)
        # Every env's next steps act under the proposed weight, as the round's first episode.
        self.acting_weights[...] = weight.astype(np.float32)
        self.rounds += 1
        return weight

    # ----------------------------------------------------------------------------- learning
    def _torch_loss(self) -> tuple[torch.Tensor, torch.Tensor, Callable[[], torch.Tensor]]:
        config = self.config
        b = self._batch
        batch = b["obs"].shape[0]
        own = self.acting_weights[np.arange(batch) % self.num_envs]
        copies = 2 if len(self.support) > 1 else 1
        if copies == 2:
            own = np.concatenate([own, self._drawn_from_support(batch)])
        weights = torch.as_tensor(own, device=self.device)
        repeat = (copies, 1)
        obs, next_obs = b["obs"].repeat(*repeat), b["next_obs"].repeat(*repeat)
        rewards, discounts = b["rewards"].repeat(*repeat), b["discounts"].repeat(copies)
        actions = b["actions"].repeat(copies)
        rows = torch.arange(batch * copies, device=self.device)
        with torch.no_grad():
            next_inputs = torch.cat([next_obs, weights], dim=1)
            value_q = self._bootstrap_network()(next_inputs)  # [R, A, d]
            select_q = value_q
            if config.double_q and self.target is not None:
                select_q = self.online(next_inputs)
            best = torch.einsum("rad,rd->ra", select_q, weights).argmax(dim=1)
            targets = rewards + discounts[:, None] * value_q[rows, best]
        q_taken = self.online(torch.cat([obs, weights], dim=1))[rows, actions]
        loss_fn = F.smooth_l1_loss if config.loss == "huber" else F.mse_loss
        terms = loss_fn(q_taken, targets, reduction="none").mean(dim=1)
        if config.prioritized:
            terms = b["weights"].repeat(copies) * terms
        loss = terms.mean()

        def priorities() -> torch.Tensor:
            error = ((targets - q_taken.detach()) * weights).sum(dim=1)
            return error[:batch].abs()

        return loss, q_taken, priorities

    # --------------------------------------------------------------------------- checkpoints
    def state_dict(self, include_replay: bool = False) -> dict[str, Any]:
        """Envelope's state, the weight set, the round and linear support's state."""
        state = super().state_dict(include_replay)
        state["gpi_ls"] = {
            "support": self.support.tolist(),
            "rounds": self.rounds,
            "linear_support": self.linear_support.state_dict(),
        }
        return state

    def load_state_dict(self, state: dict[str, Any], continue_episodes: bool = False) -> None:
        """As Envelope's, with the weight set and the rounds; fresh episodes act under weights
        drawn from the set."""
        saved = state["gpi_ls"]
        self.support = np.asarray(saved["support"], dtype=np.float32).reshape(-1, self.reward_dim)
        self.rounds = int(saved["rounds"])
        self.linear_support.load_state_dict(saved["linear_support"])
        super().load_state_dict(state, continue_episodes)
        if not continue_episodes:
            self.acting_weights = self._drawn_from_support(self.num_envs).copy()
