"""A population of DQN-family learners that differ only in scalarizer and seed, trained as one.

Each member is a full ``DQNLearner`` (numpy backend): its own replay, n-step windows,
random stream, counters, ``act``, ``policy`` and ``state_dict``, so each writes the checkpoint
of the solo run it stands for. What the population changes is where the members' parameters,
gradients, Adam moments and sampled batches live: rows of stacked [K, ...] arrays
(``morl.agents.stacked``), so that one batched forward, backward and Adam step updates
all K members at once. The members step in lockstep (same config, same number of envs), so their
gradient steps fall due together.

The parts that are cheap per member stay per member, in the solo code: storing transitions,
gathering the sampled rows, the scalarizer's ``best`` in vector mode (so any scalarizer
batches) and target updates. Prioritized replay is the exception: its sum tree is searched and
updated once per tree level, which costs about as much for K members stacked as for one, so
the members' trees are one stack (``StackedPrioritizedReplay``), each member drawing the
indices and importance weights its solo run would. A member whose loss turns NaN or infinite
is marked failed: its parameters keep their last good values, it takes no further steps, and
the others go on.
"""

from __future__ import annotations

from collections.abc import Callable
from types import SimpleNamespace
from typing import Any, NamedTuple

import numpy as np
import torch
import torch.nn.functional as F

from morl import torch_scalarize
from morl.agents.dqn.learner import DQNLearner, epsilon_at
from morl.agents.dqn.networks import QNetwork
from morl.agents.dqn.prioritized import StackedPrioritizedReplay
from morl.agents.dqn.q_network_math import QNetworkMath
from morl.agents.dqn.td_loss import td_step
from morl.agents.dqn.td_targets import bootstrapped_targets
from morl.agents.numpy_optim import linearly_decayed, set_learning_rate
from morl.agents.protocol import VectorStep
from morl.agents.replay import Batch, BatchTensors
from morl.agents.stacked import Population, StackedAdam, StackedParameters


class _StepDetails(NamedTuple):
    """What a batched gradient step knows about each member k, asked for only when needed."""

    grad_norm: Callable[[int], float]
    q_mean: Callable[[int], float]
    priorities: Callable[[int], np.ndarray]


# Settings that must be equal across members for them to step together.
_SHARED_SETTINGS = (
    "obs_shape",
    "num_actions",
    "reward_dim",
    "num_envs",
    "total_steps",
    "vector_mode",
)


def population_problem(config: Any, device: str) -> str | None:
    """Why runs of the DQN-family ``config`` cannot train as one population, or None: the
    population kernels implement the plain Q-network and Q-learning targets, one exploration
    rate by steps, and BasicDQN's residual gradient on the numpy path only."""
    if config.dueling:
        return "the population kernels do not implement the dueling head"
    if config.epsilon_schedule == "per_episode":
        return (
            "the members of a population share one exploration rate, by steps; the per_episode "
            "schedule differs per member"
        )
    if config.weight_conditioned:
        return (
            f"the population kernels do not implement {config.multi_policy_method}'s "
            "weight-conditioned network"
        )
    if config.bootstrap_gradient and config.backend == "torch":
        return (
            "the population's torch kernels do not implement bootstrap_gradient's residual "
            "gradient (its numpy kernels do: backend numpy or auto)"
        )
    if config.action_gap:
        return "the population kernels do not implement advantage learning (action_gap)"
    return None


class PopulationLearner(Population):
    """K ``DQNLearner``s of one config (numpy or torch backend) whose acting and
    gradient steps run batched."""

    shared_settings = _SHARED_SETTINGS

    def __init__(self, members: list[DQNLearner]) -> None:
        super().__init__(members)
        first = members[0]
        if type(first.online) is not QNetwork or first.online.value_head is not None:
            # The stacked torch kernel (population_torch) has no dueling head.
            raise ValueError(
                "populations train the plain QNetwork, not the dueling head (allowed: "
                "dueling=false)"
            )
        if first.backend == "torch" and first.config.bootstrap_gradient:
            raise ValueError(
                "the population's torch kernels do not implement bootstrap_gradient's residual "
                "gradient (allowed: backend numpy or auto on the CPU)"
            )
        self.num_actions = first.num_actions
        self.backend = first.backend
        self.vector_mode = first.vector_mode
        count = len(members)
        if self.backend == "numpy":
            self.online = StackedParameters([m.online for m in members])
            self.online_math = QNetworkMath(first.online, self.online)
            self.optimizer = StackedAdam(
                self.online, first.config.learning_rate, eps=first.config.adam_eps
            )
            self.target = None
            if first.target is not None:
                self.target = StackedParameters([m.target for m in members])
                self.target_math = QNetworkMath(first.target, self.target)
            for k, member in enumerate(members):
                member.share_parameters(
                    self.online,
                    self.target,
                    k,
                    self.optimizer.exp_avg[k],
                    self.optimizer.exp_avg_sq[k],
                )
        else:
            self._setup_torch(members)
        # The sampled minibatches of all members, as [K, B, ...]; each member's replay gathers
        # into its row.
        template = first.replay.batch
        self.batch = {
            name: np.zeros((count, *getattr(template, name).shape), getattr(template, name).dtype)
            for name in ("indices", "obs", "actions", "rewards", "next_obs", "discounts", "weights")
        }
        self.batch["weights"][...] = 1.0
        for k, member in enumerate(members):
            member.replay.batch = Batch(**{name: array[k] for name, array in self.batch.items()})
            if self.backend == "torch":
                member.bind_batch_tensors()  # its own tensors follow its replay's batch
        # Prioritized replay: the members' sum trees as one stack, sampled and updated at once.
        self.stacked_replay = None
        if first.config.prioritized:
            self.stacked_replay = StackedPrioritizedReplay([m.replay for m in members])
        if self.backend == "torch":
            names = ("obs", "actions", "rewards", "next_obs", "discounts", "weights")
            self._batch_tensors = BatchTensors(SimpleNamespace(**self.batch), names, first.device)
            if first.weights is not None:
                weights = np.stack([m.weights for m in members])
                self._torch_weights = torch.as_tensor(weights, device=first.device)

    def _setup_torch(self, members: list[DQNLearner]) -> None:
        """The torch path: stacked leaf tensors, one Adam over them (see population_torch)."""
        from morl.agents.dqn.population_torch import StackedTorchQ

        config = self.config
        self.torch_online = StackedTorchQ([m.online for m in members], requires_grad=True)
        self.torch_target = None
        if members[0].target is not None:
            self.torch_target = StackedTorchQ([m.target for m in members], requires_grad=False)
        self.torch_optimizer = torch.optim.Adam(
            self.torch_online.params,
            lr=config.learning_rate,
            eps=config.adam_eps,
            fused=members[0].device.type in ("cpu", "cuda"),
        )
        self._members_bound = False

    # ----------------------------------------------------------------------------- acting
    def act(self, obs: np.ndarray, explore: bool = True) -> np.ndarray:
        """Every member's actions for its own observations [K, n, *obs_shape] -> [K, n].

        Each member draws from its own generator exactly as its solo ``act`` would; the greedy
        Q-values of all members come from one stacked forward pass (rows of failed members are
        left as they are: their runs have ended).
        """
        members = self.members
        count, n = obs.shape[0], obs.shape[1]
        epsilon = epsilon_at(self.config, self.steps) if explore else 0.0
        actions = np.zeros((count, n), dtype=np.int64)
        random_actions: list[np.ndarray | None] = [None] * count
        explore_masks: list[np.ndarray | None] = [None] * count
        needs_greedy = False
        for k in self.active:
            rng = members[k].rng
            if n == 1:
                if epsilon > 0.0 and rng.random() < epsilon:
                    actions[k] = rng.integers(self.num_actions, size=1)
                else:
                    needs_greedy = True
                    explore_masks[k] = np.zeros(1, dtype=bool)
                continue
            mask = rng.random(n) < epsilon
            random_actions[k] = rng.integers(self.num_actions, size=n)
            if mask.all():
                actions[k] = random_actions[k]
            else:
                needs_greedy = True
                explore_masks[k] = mask
        if not needs_greedy:
            return actions
        q = self._greedy_q(obs)
        for k, mask in enumerate(explore_masks):
            if mask is None:
                continue
            greedy = self.members[k].greedy_choice(q[k])
            actions[k] = greedy if n == 1 else np.where(mask, random_actions[k], greedy)
        return actions

    def greedy_actions(self, obs: np.ndarray, members: list[int]) -> np.ndarray:
        """The greedy actions [len(members)] of ``members`` for one observation each
        ([len(members), *obs_shape]), as each member's own ``greedy_actions`` would choose."""
        rows = np.zeros((len(self.members), 1, *obs.shape[1:]), dtype=np.float32)
        rows[members, 0] = obs
        q = self._greedy_q(rows)
        return np.array([self.members[k].greedy_choice(q[k])[0] for k in members], dtype=np.int64)

    def _greedy_q(self, obs: np.ndarray) -> np.ndarray:
        """Every member's online Q-values for its observations [K, n, ...], in numpy."""
        if self.backend == "numpy":
            return self.online_math.forward(obs.astype(np.float32, copy=False))
        with torch.inference_mode():
            tensor = torch.as_tensor(obs, dtype=torch.float32, device=self.members[0].device)
            return self.torch_online.forward(tensor).cpu().numpy()

    # ----------------------------------------------------------------------------- learning
    def observe(self, steps: list[VectorStep]) -> list[dict[str, float]]:
        """Store each member's vector step and take the gradient steps due, batched; returns
        each member's metrics (as ``DQNLearner.observe``; empty for a failed one)."""
        first = self.members[0]
        config = self.config
        before = self.steps
        active = self.active
        for k in active:
            member = self.members[k]
            step = steps[k]
            push = member.nstep.push
            terminated = member.terminal_flags(step)
            for i in range(step.obs.shape[0]):
                push(
                    i,
                    step.obs[i],
                    step.actions[i],
                    step.rewards[i],
                    step.next_obs[i],
                    terminated[i],
                    step.truncated[i],
                )
            member.steps = before + step.obs.shape[0]
            member.episodes += int(np.count_nonzero(np.logical_or(step.terminated, step.truncated)))
        self.steps = after = before + first.num_envs
        metrics: list[dict[str, float]] = [{} for _ in self.members]
        if not active:
            return metrics
        stored = len(self.members[active[0]].replay)  # equal for every member still training
        if after >= config.learning_starts and stored >= config.batch_size:
            due = (after // config.train_every - before // config.train_every) * (
                config.gradient_steps
            )
            if due:
                if config.anneal_learning_rate:
                    optimizer = self.optimizer if self.backend == "numpy" else self.torch_optimizer
                    rate = linearly_decayed(config.learning_rate, after, first.total_steps)
                    set_learning_rate(optimizer, rate)
                totals = np.zeros(len(self.members))
                for _ in range(due):
                    totals += self.train_step()
                for k in self.active:
                    metrics[k]["loss"] = float(totals[k] / due)
        if first.target is not None:
            period = config.target_update_every
            if after // period != before // period:
                for k in self.active:
                    self.members[k].update_target()
        return metrics

    def train_step(self) -> np.ndarray:
        """One gradient step of every active member on its own replayed minibatch; returns the
        losses [K] (0 for failed members)."""
        members = self.members
        active = self.active
        if self.stacked_replay is not None:
            rngs = [members[k].rng for k in active]
            self.stacked_replay.sample(active, rngs, members[active[0]].beta)
        else:
            for k in active:
                members[k].replay.sample(members[k].rng, members[k].beta)
        if self.backend == "numpy":
            values, step = self._numpy_gradient_step()
        else:
            values, step = self._torch_gradient_step()
        for k in self.active:
            member = members[k]
            member.updates += 1
            member.last_loss = float(values[k])
            member.update_metrics.add_loss(float(values[k]))
            if member.update_metrics.sample_due():
                member.update_metrics.sample(step.grad_norm(k), step.q_mean(k))
        if self.stacked_replay is not None and self.active:
            active = self.active  # without the members this step failed
            errors = np.stack([step.priorities(k) for k in active])
            self.stacked_replay.update_priorities(active, self.batch["indices"][active], errors)
        values[list(self.failed)] = 0.0
        return values

    def _numpy_gradient_step(self) -> tuple[np.ndarray, _StepDetails]:
        config = self.config
        members = self.members
        batch = self.batch
        names = ("obs", "actions", "rewards", "next_obs", "discounts")
        step, cache, grad = td_step(
            self.online_math.forward,
            tuple(batch[name] for name in names),
            self._targets,
            self._greedy,
            None if self.vector_mode else self._scalarized,
            config.loss,
            batch["weights"] if config.prioritized else None,
            config.bootstrap_gradient,
        )
        values, q_taken, diff, targets = step.losses, step.q_taken, step.diff, step.targets
        self.mark_non_finite(values)
        active = self.active
        grad[list(self.failed)] = 0.0
        self.online_math.backward(cache, grad)
        frozen = list(self.failed)
        if frozen:  # failed members keep their parameters and moments as they were
            saved = [a[frozen].copy() for a in self._optimizer_arrays()]
        norms = {}
        if config.max_grad_norm is not None:
            for k in active:  # the norms before clipping, as the solo learner records them
                norms[k] = members[k].optimizer.clip_grad_norm(config.max_grad_norm)
        self.optimizer.step()
        if frozen:
            for array, kept in zip(self._optimizer_arrays(), saved, strict=True):
                array[frozen] = kept
        for k in active:
            members[k].optimizer.step_count = self.optimizer.step_count

        def grad_norm(k: int) -> float:
            if k in norms:
                return norms[k]
            grads = members[k].online_flat.grads
            return float(np.sqrt(np.dot(grads, grads)))

        return values, _StepDetails(
            grad_norm=grad_norm,
            q_mean=lambda k: float(q_taken[k].mean()),
            priorities=lambda k: members[k].new_priorities(-diff[k], q_taken[k], targets[k]),
        )

    def _torch_gradient_step(self) -> tuple[np.ndarray, _StepDetails]:
        from morl.agents.dqn.population_torch import clip_member_grads, member_norms

        config, members = self.config, self.members
        tensors = self._batch_tensors
        tensors.load()
        b = tensors.tensors
        targets = self._torch_targets()
        q = self.torch_online.forward(b["obs"])
        count, batch_size = q.shape[0], q.shape[1]
        index = b["actions"].view(count, batch_size, 1)
        if self.vector_mode:
            index = index.unsqueeze(-1).expand(-1, -1, 1, q.shape[-1])
        q_taken = q.gather(2, index).squeeze(2)
        loss_fn = F.smooth_l1_loss if config.loss == "huber" else F.mse_loss
        elementwise = loss_fn(q_taken, targets, reduction="none")
        if config.prioritized:
            if self.vector_mode:
                elementwise = elementwise.mean(dim=2)
            elementwise = b["weights"] * elementwise
        losses = elementwise.reshape(count, -1).mean(dim=1)
        values = losses.detach().cpu().numpy().astype(np.float64)
        self.mark_non_finite(values)
        active = self.active
        params = self.torch_online.params
        for parameter in params:
            parameter.grad = None
        if active:
            losses[active].sum().backward()
        grads = [p.grad if p.grad is not None else torch.zeros_like(p) for p in params]
        for parameter, grad in zip(params, grads, strict=True):
            parameter.grad = grad
        frozen = list(self.failed)
        for grad in grads:
            grad[frozen] = 0.0
        if config.max_grad_norm is not None:
            norms = clip_member_grads(grads, config.max_grad_norm)
        else:
            norms = member_norms(grads)
        saved = None
        if frozen and self.torch_optimizer.state:
            saved = [t[frozen].clone() for t in self._torch_state_tensors()]
        self.torch_optimizer.step()
        if saved is not None:
            with torch.no_grad():
                for tensor, kept in zip(self._torch_state_tensors(), saved, strict=True):
                    tensor[frozen] = kept
        self._bind_member_optimizers()
        norms_host = norms.detach().cpu().numpy()
        q_host = q_taken.detach()

        def priorities(k: int) -> np.ndarray:
            member = members[k]
            with torch.no_grad():
                error = targets[k] - q_host[k]
                return member.new_priorities(error, q_host[k], targets[k]).cpu().numpy()

        return values, _StepDetails(
            grad_norm=lambda k: float(norms_host[k]),
            q_mean=lambda k: float(q_host[k].mean()),
            priorities=priorities,
        )

    @torch.no_grad()
    def _torch_targets(self) -> torch.Tensor:
        """Every member's TD targets [K, B] or [K, B, d] on the torch path."""
        b = self._batch_tensors.tensors
        bootstrap = self.torch_target if self.torch_target is not None else self.torch_online
        next_q = bootstrap.forward(b["next_obs"])
        if self.config.double_q and self.torch_target is not None:
            selector = self.torch_online.forward(b["next_obs"])
        else:
            selector = next_q

        def greedy(q: torch.Tensor) -> torch.Tensor:
            if not self.vector_mode:
                return q.argmax(dim=-1)
            return torch.stack(
                [torch_scalarize.best(m.scalarizer, q[k]) for k, m in enumerate(self.members)]
            )

        def scalarize(rewards: torch.Tensor) -> torch.Tensor:
            # The linear scalarizers of all members as one [K, d] weight matrix.
            return torch.bmm(rewards, self._torch_weights.unsqueeze(-1)).squeeze(-1)

        return bootstrapped_targets(
            next_q,
            selector,
            b["rewards"],
            b["discounts"],
            greedy,
            None if self.vector_mode else scalarize,
        )

    def _torch_state_tensors(self) -> list[torch.Tensor]:
        out = []
        for parameter in self.torch_online.params:
            state = self.torch_optimizer.state[parameter]
            out.extend([parameter.data, state["exp_avg"], state["exp_avg_sq"]])
        return out

    def _bind_member_optimizers(self) -> None:
        """Give each member's own torch optimiser views of its slices of the stacked Adam's
        state, once that state exists, so that its ``state_dict`` (its checkpoint) is the one
        its solo run would write."""
        if self._members_bound:
            return
        self._members_bound = True
        for i, stacked in enumerate(self.torch_online.params):
            state = self.torch_optimizer.state[stacked]
            for k, member in enumerate(self.members):
                parameter = list(member.online.parameters())[i]
                member.optimizer.state[parameter] = {
                    "step": state["step"],
                    "exp_avg": state["exp_avg"][k],
                    "exp_avg_sq": state["exp_avg_sq"][k],
                }

    def _optimizer_arrays(self) -> tuple[np.ndarray, ...]:
        # The numpy path's parameters and Adam moments, [K, P] each.
        return (self.online.values, self.optimizer.exp_avg, self.optimizer.exp_avg_sq)

    def _targets(self) -> np.ndarray:
        """Every member's TD targets [K, B] or [K, B, d], as ``DQNLearner`` computes."""
        batch = self.batch
        bootstrap = self.target_math if self.target is not None else self.online_math
        next_q = bootstrap.forward(batch["next_obs"])
        if self.config.double_q and self.target is not None:
            selector = self.online_math.forward(batch["next_obs"])
        else:
            selector = next_q
        return bootstrapped_targets(
            next_q,
            selector,
            batch["rewards"],
            batch["discounts"],
            self._greedy,
            None if self.vector_mode else self._scalarized,
        )

    # The scalarizer's parts per member, in the solo code's exact arithmetic.
    def _greedy(self, q: np.ndarray) -> np.ndarray:
        if not self.vector_mode:
            return q.argmax(axis=-1)
        return np.stack([m.greedy_choice(q[k]) for k, m in enumerate(self.members)])

    def _scalarized(self, rewards: np.ndarray) -> np.ndarray:
        return np.stack([rewards[k] @ m.weights for k, m in enumerate(self.members)])
