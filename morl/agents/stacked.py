"""K networks of one layout as stacked arrays, stepped together: what every family's
population training shares.

K members of a weight sweep share the architecture and every hyperparameter, so their
parameters stack into one [K, P] float32 array. ``StackedParameters`` makes each member's torch
parameters views of its row (so each member's ``state_dict`` and checkpoint are a solo run's),
and ``FlatParameters.use_row`` moves a member's flat parameters there too. Each family's solo
kernel (the DQN family's ``QNetworkMath``, the actor-critic's ``NumpyActorCritic``) runs the
forward and backward pass of all K networks on ``views`` with batched matmuls, and the numpy
optimisers run on the [K, P] arrays as they are (``StackedAdam`` adds the per-member state
dicts). Every member's result is bit-identical to its solo run's (tests hold them to it): it
gets the same arithmetic on its own slice.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

from morl.agents.numpy_optim import NumpyAdam, _torch_layout
from morl.agents.protocol import NonFiniteLossError


def _layout(module: torch.nn.Module) -> list[tuple[str, tuple[int, ...]]]:
    return [(name, tuple(p.shape)) for name, p in module.named_parameters()]


class StackedParameters:
    """The parameters of K modules of one layout as rows of ``values`` [K, P] (and ``grads``).

    Each member's torch parameters become views of its row; ``stacked(i)`` is parameter i of
    every member, [K, *shape], a view of the same memory.
    """

    def __init__(self, modules: list[torch.nn.Module]) -> None:
        if not modules:
            raise ValueError("a population needs at least one member")
        layout = _layout(modules[0])
        for index, module in enumerate(modules[1:], start=1):
            if _layout(module) != layout:
                raise ValueError(
                    f"population member {index} has another network layout than member 0: "
                    "members share the architecture"
                )
        sizes = [int(np.prod(shape)) for _, shape in layout]
        self.members = len(modules)
        self.shapes = [shape for _, shape in layout]
        self.offsets = np.concatenate(([0], np.cumsum(sizes))).astype(int)
        total = int(self.offsets[-1])
        self.values = np.zeros((self.members, total), dtype=np.float32)
        self.grads = np.zeros_like(self.values)
        with torch.no_grad():
            for k, module in enumerate(modules):
                for i, p in enumerate(module.parameters()):
                    if p.device.type != "cpu" or p.dtype != torch.float32:
                        raise ValueError("stacked parameters need float32 parameters on the CPU")
                    view = self.row_view(self.values, k, i)
                    view[...] = p.detach().numpy()
                    p.data = torch.from_numpy(view)

    def row_view(self, array: np.ndarray, member: int, index: int) -> np.ndarray:
        """Parameter ``index`` of ``member`` in ``array`` ([K, P]), in its own shape."""
        start, end = self.offsets[index], self.offsets[index + 1]
        return array[member, start:end].reshape(self.shapes[index])

    def stacked(self, array: np.ndarray, index: int) -> np.ndarray:
        """Parameter ``index`` of every member in ``array`` ([K, P]): [K, *shape]."""
        start, end = self.offsets[index], self.offsets[index + 1]
        return array[:, start:end].reshape(self.members, *self.shapes[index])

    def views(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """Each parameter of every member as (values, gradient) arrays [K, *shape], in the
        module's order: what ``q_network_math.QNetworkMath`` runs K networks on."""
        return [
            (self.stacked(self.values, i), self.stacked(self.grads, i))
            for i in range(len(self.shapes))
        ]


class StackedAdam(NumpyAdam):
    """``NumpyAdam`` on [K, P] arrays: every member's own Adam, in one pass.

    The members share the step count (they update in lockstep); ``member_state_dict(k)`` is
    member k's optimiser state in torch.optim.Adam's layout, as its solo run would write it.
    The stack as a whole has no torch state (``state_dict`` refuses): it is saved per member.
    """

    def __init__(
        self, stacked: StackedParameters, lr: float, betas=(0.9, 0.999), eps: float = 1e-8
    ) -> None:
        # NumpyAdam's arithmetic on the stacked values and gradients, [K, P] each.
        super().__init__(stacked, lr, betas, eps)
        self.stacked = stacked

    def state_dict(self) -> dict[str, Any]:
        """Refused: a population's optimiser state is each member's (``member_state_dict``)."""
        raise TypeError("a population's Adam is saved per member: member_state_dict(k)")

    def load_state_dict(self, state_dict: dict[str, Any]) -> None:
        """Refused, as ``state_dict``: each member's optimiser loads its own state."""
        raise TypeError("a population's Adam is loaded per member, by each member's optimiser")

    def member_state_dict(self, member: int) -> dict[str, Any]:
        """Member ``member``'s state in torch.optim.Adam's format (as ``NumpyAdam`` writes)."""

        class _Row:  # the member's parameters, as _torch_layout reads them
            value_views = [
                self.stacked.row_view(self.stacked.values, member, i)
                for i in range(len(self.stacked.shapes))
            ]

        moments = {"exp_avg": self.exp_avg[member], "exp_avg_sq": self.exp_avg_sq[member]}
        return _torch_layout(_Row, self.step_count, moments, self.torch_group())


class Population:
    """What every family's population shares: K fresh learners of one config that step in
    lockstep, the members that failed, and the checks that they can step together.

    ``shared_settings`` names the learner attributes every member must have equal (the
    config is always compared); a family's population sets it and builds its stacks on top.
    """

    shared_settings: tuple[str, ...] = ()

    @staticmethod
    def config_problem(config: Any, device: str) -> str | None:
        """Why learners of ``config`` on ``device`` cannot step as this population, or None
        (a family's population names its own rules here)."""
        return None

    def __init__(self, members: list[Any]) -> None:
        if not members:
            raise ValueError("a population needs at least one member")
        first = members[0]
        for index, member in enumerate(members):
            if member.backend != first.backend or member.device != first.device:
                raise ValueError(
                    f"population member {index} runs on backend {member.backend!r} "
                    f"({member.device}), member 0 on {first.backend!r} ({first.device})"
                )
            if member.config != first.config:
                raise ValueError(
                    f"population member {index} has another config than member 0: "
                    "members share every hyperparameter"
                )
            for name in self.shared_settings:
                if getattr(member, name) != getattr(first, name):
                    raise ValueError(f"population member {index} differs from member 0 in {name}")
            if member.steps or member.updates:
                raise ValueError("population members must be fresh learners (no steps taken)")
        problem = self.config_problem(first.config, str(first.device))
        if problem is not None:
            raise ValueError(f"these learners cannot train as one population: {problem}")
        self.members = members
        self.config = first.config
        self.steps = 0  # environment transitions of each member (they step in lockstep)
        # Members that stopped (a NaN loss, or an error of their run): frozen from then on.
        self.failed: dict[int, Exception] = {}

    @property
    def active(self) -> list[int]:
        """The members still training (not failed)."""
        return [k for k in range(len(self.members)) if k not in self.failed]

    def mark_non_finite(self, losses: np.ndarray) -> list[int]:
        """Fail the active members whose loss ([K]) is not finite, each with the
        ``NonFiniteLossError`` its solo run would raise; returns the members failed now."""
        failed_now = []
        for k in self.active:
            if not np.isfinite(losses[k]):
                member = self.members[k]
                self.failed[k] = NonFiniteLossError(member.steps, member.updates, float(losses[k]))
                failed_now.append(k)
        return failed_now

    def greedy_actions(self, obs: np.ndarray, members: list[int]) -> np.ndarray:
        """The greedy actions of ``members`` for one observation each ([len(members),
        *obs_shape]), as each member's own ``policy`` chooses them."""
        return np.stack(
            [self.members[k].act(obs[i : i + 1], explore=False)[0] for i, k in enumerate(members)]
        )

    def state_dicts(self, include_replay: bool = False) -> list[dict[str, Any]]:
        """Each member's solo ``state_dict`` (its checkpoint as a solo run)."""
        return [member.state_dict(include_replay) for member in self.members]


def numpy_backend_problem(config: Any, device: str, refusal: str) -> str | None:
    """None where ``config`` on ``device`` steps the numpy kernels a population runs, else
    ``refusal`` (or why the config's numpy backend cannot run on ``device``)."""
    try:
        backend = config.resolved_backend(torch.device(device))
    except ValueError as error:  # a numpy backend asked for on a device numpy cannot run on
        return str(error)
    return None if backend == "numpy" else refusal
