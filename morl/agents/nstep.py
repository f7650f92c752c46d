"""Multi-step returns: turns each environment's one-step transitions into n-step ones."""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from typing import Any

import numpy as np

# (obs, action, reward vector, bootstrap obs, discount) -> None; the action an int (discrete)
# or an array (continuous); the discount a number, or one per objective (see NStepAccumulator)
TransitionSink = Callable[[np.ndarray, Any, np.ndarray, np.ndarray, Any], object]


def _copied_action(action: Any) -> Any:
    # A discrete action is kept as a plain int, a continuous one as its own copy (the caller
    # may reuse its array).
    return np.array(action, copy=True) if np.ndim(action) else int(action)


class NStepAccumulator:
    """Per-environment sliding window over the last ``n`` steps.

    A transition leaves the window as (s_t, a_t, sum_k gamma^k r_{t+k}, s_{t+m}, discount) with
    m <= n steps. The discount is gamma^m when s_{t+m} may be bootstrapped (a live state, or
    the last state of a truncated episode) and 0 when the episode terminated inside the window:
    truncation is a time limit, not an end of the task, so its value still counts.

    ``gamma`` is one discount, or one per objective ([d], in the reward's order): then each
    objective's return is summed with its own powers and the discount emitted is a [d] array.
    """

    def __init__(
        self, n: int, gamma: float | np.ndarray, num_envs: int, sink: TransitionSink
    ) -> None:
        if n < 1:
            raise ValueError(f"n_step must be >= 1, got {n}")
        self.n = int(n)
        self.gamma = float(gamma) if np.ndim(gamma) == 0 else np.asarray(gamma, np.float64)
        self.sink = sink
        self.windows: list[deque] = [deque() for _ in range(num_envs)]
        # Each env's latest next observation: the bootstrap state if its episode is cut here.
        self.last_next_obs: list[np.ndarray | None] = [None] * num_envs
        # gamma^k for k = 0..n: [n + 1], or [n + 1, d] with a discount per objective
        exponents = np.arange(self.n + 1).reshape(-1, *([1] * np.ndim(self.gamma)))
        self.powers = np.asarray(self.gamma) ** exponents
        # the bootstrap factor past a termination, in the discount's own shape
        self.no_bootstrap = np.zeros_like(self.gamma) if np.ndim(self.gamma) else 0.0

    def push(
        self,
        env_index: int,
        obs: np.ndarray,
        action: Any,
        reward: np.ndarray,
        next_obs: np.ndarray,
        terminated: bool,
        truncated: bool,
    ) -> None:
        """Add one step of environment ``env_index``; emits what became complete."""
        if self.n == 1:
            # The common case needs no window (and no copies).
            self.sink(
                obs, action, reward, next_obs, self.no_bootstrap if terminated else self.gamma
            )
            return
        window = self.windows[env_index]
        window.append(
            (np.array(obs, copy=True), _copied_action(action), np.array(reward, dtype=np.float64))
        )
        if terminated or truncated:
            while window:
                self._emit(window, next_obs, terminated)
            self.last_next_obs[env_index] = None
            return
        if len(window) == self.n:
            self._emit(window, next_obs, False)
        self.last_next_obs[env_index] = np.array(next_obs, copy=True)

    def _emit(self, window: deque, last_obs: np.ndarray, terminated: bool) -> None:
        steps = len(window)
        total = np.zeros_like(window[0][2])
        for k, (_, _, reward) in enumerate(window):
            total += self.powers[k] * reward
        first_obs, first_action, _ = window.popleft()
        discount = self.no_bootstrap if terminated else self.powers[steps]
        self.sink(first_obs, first_action, total.astype(np.float32), last_obs, discount)

    def reset(self) -> None:
        """Drop partial windows (e.g. when the environment is reset from outside)."""
        for window in self.windows:
            window.clear()
        self.last_next_obs = [None] * len(self.windows)

    def flush_truncated(self) -> None:
        """Emit every partial window as if its episode were truncated now (bootstrapped)."""
        for index, window in enumerate(self.windows):
            while window:
                self._emit(window, self.last_next_obs[index], False)
            self.last_next_obs[index] = None

    def state_dict(self) -> dict:
        """The partial windows and last observations, as plain lists and arrays."""
        return {
            "n": self.n,
            "windows": [
                [(o.copy(), _copied_action(a), r.copy()) for o, a, r in w] for w in self.windows
            ],
            "last_next_obs": [None if o is None else o.copy() for o in self.last_next_obs],
        }

    def load_state_dict(self, state: dict) -> None:
        """Restore what ``state_dict`` saved (for the same n and number of envs)."""
        if state["n"] != self.n or len(state["windows"]) != len(self.windows):
            raise ValueError(
                f"n-step state is for n={state['n']} with {len(state['windows'])} envs; "
                f"this accumulator has n={self.n} with {len(self.windows)} envs"
            )
        self.windows = [
            deque((o.copy(), _copied_action(a), r.copy()) for o, a, r in w)
            for w in state["windows"]
        ]
        self.last_next_obs = [None if o is None else o.copy() for o in state["last_next_obs"]]
