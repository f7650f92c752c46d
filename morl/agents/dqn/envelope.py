"""Envelope Q-learning (Yang, Sun and Narasimhan, NeurIPS 2019): the ``envelope`` option of the
DQN core, a multi-policy method.

One network Q(s, w) takes the observation and the linear weights w (concatenated) and gives a
value vector per action, ``[A, d]``. Its greedy policy under w is ``argmax_a w . Q(s, a, w)``,
so one run holds a policy for every w on the simplex, and a front is one run, not one run per
weight.

Each gradient step draws weights ``W = (w_1 .. w_N)`` uniformly from the simplex
(``envelope_weights`` of them) and learns every replayed transition (s, a, r, s') under every
one of them. The envelope target under w takes the best action *and* the best of the drawn
weights for w's own preference:

    (a*, w*) = argmax over a, w' in W of  w . Q_select(s', a, w')
    y(w) = r + gamma^n * Q_target(s', a*, w*)        (no bootstrap where terminated)

where Q_select is the target network, or the online one with ``double_q``. The loss is the
homotopy of the vector loss and the scalar one on w's own utility,

    L = (1 - lambda) * mean loss(Q(s, a, w) - y(w)) + lambda * mean |w . (Q(s, a, w) - y(w))|

with ``loss`` Huber or squared error (the config's) and lambda annealed linearly from
``homotopy_start`` to ``homotopy_end``. A replayed transition's priority is the mean over W
of ``|w . (y(w) - Q(s, a, w))|``.

Acting: each env draws its weights from the simplex at every episode start and acts
epsilon-greedily under them; the run's linear scalarizer is the default preference (greedy
evaluation during training, ``policy()``, render). ``policy(weights)`` gives any other.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F
from gymnasium import spaces

from morl.agents.dqn.learner import DQNLearner
from morl.agents.protocol import Supports, VectorStep


def simplex_weights(rng: np.random.Generator, count: int, dim: int) -> np.ndarray:
    """``count`` weight vectors drawn uniformly from the ``dim``-simplex (Dirichlet(1, .., 1)),
    float32 ``[count, dim]``."""
    return rng.dirichlet(np.ones(dim), size=count).astype(np.float32)


def envelope_targets(
    select_q: torch.Tensor,
    value_q: torch.Tensor,
    rewards: torch.Tensor,
    discounts: torch.Tensor,
    weights: torch.Tensor,
) -> torch.Tensor:
    """The envelope targets ``y[j, k]`` of transitions j under the drawn weights ``w_k``.

    ``select_q`` and ``value_q``: ``Q(s'_j, a, w_l)`` for every next observation j, drawn
    weight l and action a, ``[B, N, A, d]``, from the network that picks ``(a*, w*)`` and the
    one that values it; ``rewards [B, d]``; ``discounts [B]`` (gamma^n, 0 where terminated);
    ``weights [N, d]``. Returns ``[B, N, d]``. Ties go to the lowest weight index, then the
    lowest action.
    """
    batch, count, actions, dim = select_q.shape
    # scores[j, k, l, a] = w_k . Q(s'_j, a, w_l)
    scores = torch.einsum("blad,kd->bkla", select_q, weights).reshape(batch, count, -1)
    best = scores.argmax(dim=2)  # [B, N]: the flat index l * A + a of (w*, a*) for each w_k
    values = value_q.reshape(batch, 1, count * actions, dim).expand(-1, count, -1, -1)
    chosen = values.gather(2, best[:, :, None, None].expand(-1, -1, 1, dim)).squeeze(2)
    return rewards[:, None, :] + discounts[:, None, None] * chosen


class EnvelopeLearner(DQNLearner):
    """The DQN core with ``envelope=True``: a weight-conditioned Q(s, w) for every linear
    preference (see the module docstring)."""

    supports = Supports(
        action_spaces=(spaces.Discrete,),
        non_linear=False,
        without_utility=False,
        note="linear scalarizers: one run learns every linear preference; the run's weights "
        "are its default one",
    )
    numpy_backend = False
    multi_policy = True  # policy(weights) gives a policy for any linear weights

    method = "envelope"  # the config flag that selects this class

    def __init__(self, config: Any, *args: Any, **kwargs: Any) -> None:
        if config.multi_policy_method != self.method:
            raise ValueError(f"{type(self).__name__} needs {self.method}=True in its config")
        super().__init__(config, *args, **kwargs)
        total = float(self.weights.sum())
        self.default_weights = (self.weights / total).astype(np.float32)
        self.acting_weights = simplex_weights(self.rng, self.num_envs, self.reward_dim)

    def network_input_dim(self) -> int:
        """The observation and the weights, concatenated."""
        return self.obs_shape[0] + self.reward_dim

    # ------------------------------------------------------------------------------- acting
    def _preference(self, weights: Any, count: int) -> np.ndarray:
        """``weights`` (one vector, or one per row) as float32 ``[count, d]``, on the simplex."""
        if weights is None:
            return np.broadcast_to(self.default_weights, (count, self.reward_dim))
        values = np.asarray(weights, dtype=np.float32)
        if values.shape[-1:] != (self.reward_dim,) or values.ndim > 2:
            raise ValueError(
                f"weights of shape {values.shape}: expected [{self.reward_dim}] or "
                f"[n, {self.reward_dim}], one per objective"
            )
        totals = values.sum(axis=-1, keepdims=True)
        if not np.isfinite(values).all() or (values < 0).any() or (totals <= 0).any():
            raise ValueError(
                f"weights {values.tolist()}: expected finite numbers >= 0 with a positive sum"
            )
        # The network learned on the simplex, so weights are compared there.
        return np.broadcast_to(values / totals, (count, self.reward_dim))

    def q_values(self, obs: np.ndarray, weights: Any = None) -> np.ndarray:
        """Q(s, a, w) for a batch of observations: ``[n, A, d]``; ``weights`` one vector or
        one per observation (default: the run's own)."""
        obs = np.asarray(obs, dtype=np.float32)
        preference = self._preference(weights, obs.shape[0])
        return super().q_values(np.concatenate([obs, preference], axis=1))

    def greedy_actions(self, obs: np.ndarray, weights: Any = None) -> np.ndarray:
        """``argmax_a w . Q(s, a, w)`` for each observation (ties to the lowest action)."""
        obs = np.asarray(obs, dtype=np.float32)
        preference = self._preference(weights, obs.shape[0])
        q = self.q_values(obs, preference)
        return np.einsum("nad,nd->na", q, preference).argmax(axis=1)

    def acting_greedy_actions(self, obs: np.ndarray, explore: bool) -> np.ndarray:
        """Exploring, each env acts under the weights of its episode; else the run's own."""
        return self.greedy_actions(obs, self.acting_weights if explore else None)

    def policy(self, weights: Any = None) -> Callable[[np.ndarray], int]:
        """The greedy policy under ``weights`` (default: the run's own) for one observation."""
        preference = self._preference(weights, 1).copy()

        def act_greedily(obs: np.ndarray) -> int:
            return int(self.greedy_actions(np.asarray(obs, dtype=np.float32)[None], preference)[0])

        return act_greedily

    def observe(self, step: VectorStep) -> dict[str, float]:
        """As the DQN core's; an env whose episode ended draws new acting weights."""
        metrics = super().observe(step)
        ended = np.flatnonzero(np.logical_or(step.terminated, step.truncated))
        if ended.size:
            self.acting_weights[ended] = simplex_weights(self.rng, ended.size, self.reward_dim)
        return metrics

    # ----------------------------------------------------------------------------- learning
    @property
    def homotopy(self) -> float:
        """Lambda now: the weight of the scalar loss against the vector loss."""
        config = self.config
        horizon = config.homotopy_steps or max(1, self.total_steps)
        fraction = min(1.0, self.steps / horizon)
        return config.homotopy_start + (config.homotopy_end - config.homotopy_start) * fraction

    def _conditioned(self, obs: torch.Tensor, weights: torch.Tensor) -> torch.Tensor:
        """Rows ``j * N + k``: observation j with weights k, ``[B * N, obs + d]``."""
        count = weights.shape[0]
        return torch.cat(
            [obs.repeat_interleave(count, dim=0), weights.repeat(obs.shape[0], 1)], dim=1
        )

    @torch.no_grad()
    def _envelope_targets(self, weights: torch.Tensor) -> torch.Tensor:
        b = self._batch
        batch, count = b["next_obs"].shape[0], weights.shape[0]
        conditioned = self._conditioned(b["next_obs"], weights)
        shape = (batch, count, self.num_actions, self.reward_dim)
        value_q = self._bootstrap_network()(conditioned).view(shape)
        select_q = value_q
        if self.config.double_q and self.target is not None:
            select_q = self.online(conditioned).view(shape)
        return envelope_targets(select_q, value_q, b["rewards"], b["discounts"], weights)

    def _torch_loss(self) -> tuple[torch.Tensor, torch.Tensor, Callable[[], torch.Tensor]]:
        config = self.config
        b = self._batch
        drawn = simplex_weights(self.rng, config.envelope_weights, self.reward_dim)
        weights = torch.as_tensor(drawn, device=self.device)
        count = weights.shape[0]
        targets = self._envelope_targets(weights)  # [B, N, d]
        q = self.online(self._conditioned(b["obs"], weights))  # [B * N, A, d]
        actions = b["actions"].repeat_interleave(count)
        q_taken = q[torch.arange(q.shape[0], device=self.device), actions]
        q_taken = q_taken.view(targets.shape)
        loss_fn = F.smooth_l1_loss if config.loss == "huber" else F.mse_loss
        vector_terms = loss_fn(q_taken, targets, reduction="none").mean(dim=2)  # [B, N]
        scalar_error = ((targets - q_taken) * weights).sum(dim=2)  # [B, N]
        homotopy = self.homotopy
        terms = (1.0 - homotopy) * vector_terms + homotopy * scalar_error.abs()
        if config.prioritized:
            terms = b["weights"][:, None] * terms
        loss = terms.mean()

        def priorities() -> torch.Tensor:
            return scalar_error.detach().abs().mean(dim=1)

        return loss, q_taken, priorities

    def td_targets(self, batch: Any) -> np.ndarray:
        """Not defined without weights: see ``envelope_targets``."""
        raise NotImplementedError(
            "an envelope learner's targets depend on the drawn weights; use "
            "morl.agents.dqn.envelope.envelope_targets"
        )

    # --------------------------------------------------------------------------- checkpoints
    def state_dict(self, include_replay: bool = False) -> dict[str, Any]:
        """The DQN core's state and the weights each env is acting under."""
        state = super().state_dict(include_replay)
        state["acting_weights"] = self.acting_weights.tolist()
        return state

    def load_state_dict(self, state: dict[str, Any], continue_episodes: bool = False) -> None:
        """As the DQN core's; the acting weights come back with ``continue_episodes`` (fresh
        episodes draw their own)."""
        super().load_state_dict(state, continue_episodes)
        saved = state.get("acting_weights")
        if continue_episodes and saved is not None:
            self.acting_weights[...] = np.asarray(saved, dtype=np.float32)
        else:
            # Fresh episodes, fresh weights, from the restored random state (the ones drawn at
            # construction were the run's first).
            self.acting_weights = simplex_weights(self.rng, self.num_envs, self.reward_dim)
