"""The one protocol every algorithm implements, and the vector step it observes.

The training loop knows nothing else of an agent: it asks for actions on a batch of
observations, hands back the vector step those actions produced, and reads the metrics an
update returns. Checkpoints go through ``state_dict`` / ``load_state_dict``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np


@dataclass
class VectorStep:
    """One step of ``n`` envs, as arrays of leading size ``n``.

    ``next_obs`` is each episode's true last observation where it ended (not the first
    observation of the next one). ``terminated`` and ``truncated`` keep their gymnasium meaning:
    a truncated transition is bootstrapped, a terminated one is not.
    """

    obs: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray  # [n, reward_dim]
    next_obs: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray


@dataclass(frozen=True)
class Supports:
    """What an algorithm can train with: its action spaces, and which scalarizers.

    ``non_linear``: whether scalarizers that are not linear (Chebyshev, lexicographic) work;
    ``without_utility``: whether orderings without a utility (lexicographic) work. The config's
    ``scalarizer_problem`` gives the exact reason for any one scalarizer.
    """

    action_spaces: tuple[type, ...]
    non_linear: bool
    without_utility: bool
    note: str  # in words, for listings and messages


def set_run_settings(
    agent: Any,
    obs_shape: tuple[int, ...],
    reward_dim: int,
    scalarizer: Any,
    total_steps: int,
    num_envs: int,
    seed: int,
    device: str,
) -> None:
    """Store what every agent is built with (see ``morl.agents.registry.make_agent``) on
    ``agent``, and refuse a CUDA device that torch does not see."""
    import torch

    agent.obs_shape = tuple(int(s) for s in obs_shape)
    agent.reward_dim = int(reward_dim)
    agent.scalarizer = scalarizer
    agent.total_steps = int(total_steps)
    agent.num_envs = int(num_envs)
    agent.seed = int(seed)
    agent.device = torch.device(device)
    if agent.device.type == "cuda" and not torch.cuda.is_available():
        raise ValueError("device 'cuda' was asked for, but torch sees no CUDA device")


def linear_weights(scalarizer: Any, reward_dim: int) -> np.ndarray:
    """A linear scalarizer's weights as float64 [reward_dim]; a ValueError if their count is
    not the reward's."""
    weights = np.asarray(scalarizer.weights, dtype=np.float64)
    if weights.shape != (int(reward_dim),):
        raise ValueError(
            f"scalarizer weights {weights.tolist()} do not match the reward's "
            f"{reward_dim} objectives"
        )
    return weights


@runtime_checkable
class Agent(Protocol):
    """What the collector, evaluation, checkpoints and studies need of an algorithm."""

    supports: Supports  # a class attribute
    steps: int  # environment transitions observed so far, over all envs
    updates: int  # learning updates so far (gradient steps, or rollouts)

    def act(self, obs: np.ndarray, explore: bool = True) -> np.ndarray:
        """Actions for a batch of observations ([n, *obs_shape])."""
        ...

    def observe(self, step: VectorStep) -> dict[str, float]:
        """Take in the step that the last ``act`` produced; returns the metrics of any update
        it caused (an empty dict when none was due)."""
        ...

    def policy(self) -> Callable[[np.ndarray], Any]:
        """The greedy policy for one unbatched observation (evaluation and rendering)."""
        ...

    def take_metrics(self) -> dict[str, float]:
        """The training metrics since the previous call, with ``step`` and ``update``."""
        ...

    def progress(self) -> dict[str, float]:
        """A few numbers worth showing on a progress bar (e.g. epsilon or entropy)."""
        ...

    def state_dict(self) -> dict[str, Any]:
        """Everything needed to continue: weights, optimiser, counters, random state."""
        ...

    def load_state_dict(self, state: dict[str, Any], continue_episodes: bool = False) -> None:
        """Restore ``state_dict``'s output; ``continue_episodes`` keeps partial rollouts or
        n-step windows for the same, still running episodes."""
        ...


class NonFiniteLossError(RuntimeError):
    """The TD loss became NaN or infinite; the weights were left as they were before that step."""

    def __init__(self, step: int, update: int, value: float) -> None:
        self.step = step
        self.update = update
        self.value = value
        super().__init__(
            f"non-finite TD loss ({value}) at environment step {step} (gradient step {update}); "
            "the weights were not updated with it. Lower learning_rate, set max_grad_norm, or "
            "check the rewards for NaN/inf."
        )
