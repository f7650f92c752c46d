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

from morl import scalarizers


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


@dataclass(frozen=True)
class RunSettings:
    """What every agent is built with beside its config and its action space: the observation
    shape, the reward's width, the scalarizer, the run's length in env steps, its parallel
    envs, its seed and its device. ``morl.agents.registry.make_agent`` makes one from an env's
    spaces; a checkpoint keeps it (``to_state``) and rebuilds it (``from_state``)."""

    obs_shape: tuple[int, ...]
    reward_dim: int
    scalarizer: Any
    total_steps: int
    num_envs: int = 1
    seed: int = 0
    device: str = "cpu"

    def __post_init__(self) -> None:
        object.__setattr__(self, "obs_shape", tuple(int(s) for s in self.obs_shape))
        for name in ("reward_dim", "total_steps", "num_envs", "seed"):
            object.__setattr__(self, name, int(getattr(self, name)))
        object.__setattr__(self, "device", str(self.device))

    def apply(self, agent: Any) -> None:
        """Store the settings on ``agent`` as its attributes (``agent.obs_shape``, ...,
        ``agent.device`` as a ``torch.device``), and refuse a CUDA device torch does not see."""
        import torch  # light modules import this one; torch loads with the first agent

        agent.run_settings = self
        agent.obs_shape = self.obs_shape
        agent.reward_dim = self.reward_dim
        agent.scalarizer = self.scalarizer
        agent.total_steps = self.total_steps
        agent.num_envs = self.num_envs
        agent.seed = self.seed
        agent.device = torch.device(self.device)
        if agent.device.type == "cuda" and not torch.cuda.is_available():
            raise ValueError("device 'cuda' was asked for, but torch sees no CUDA device")

    def to_state(self) -> dict[str, Any]:
        """The settings as a checkpoint keeps them (JSON-able; the device is not kept: a
        checkpoint loads onto the device it is asked for)."""
        to_config = getattr(self.scalarizer, "to_config", None)
        return {
            "obs_shape": list(self.obs_shape),
            "reward_dim": self.reward_dim,
            "scalarizer": to_config() if to_config is not None else None,
            "total_steps": self.total_steps,
            "num_envs": self.num_envs,
            "seed": self.seed,
        }

    @classmethod
    def from_state(cls, state: dict[str, Any], device: str = "cpu") -> RunSettings:
        """The settings of a checkpoint's state dict (``to_state``'s keys), on ``device``."""
        return cls(
            obs_shape=tuple(state["obs_shape"]),
            reward_dim=state["reward_dim"],
            scalarizer=scalarizers.from_config(state["scalarizer"]),
            total_steps=state["total_steps"],
            num_envs=state["num_envs"],
            seed=state["seed"],
            device=device,
        )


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
