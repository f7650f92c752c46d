"""Named linear weightings of the morl lunar lander's objectives.

The lander's reward vector is ``(landing, leg_first, shaping, fuel)``:

- ``gymnasium``: ``w = (1, 0, 1, 1)``, Gymnasium's LunarLander reward (up to its final-step rule:
  Gymnasium replaces the whole last reward by +-100, here the terms add);
- ``thesis``: ``w = (5, 50, 1, 1)``, the thesis's modified lander: +-500 for landing and +-50 for
  the leg that touches first.
"""

from __future__ import annotations

from .linear import Linear

__all__ = ["GYMNASIUM_WEIGHTS", "LANDER_OBJECTIVES", "THESIS_WEIGHTS", "gymnasium", "thesis"]

LANDER_OBJECTIVES: tuple[str, ...] = ("landing", "leg_first", "shaping", "fuel")
"""The lander's objective names, in the order of its reward vector."""

GYMNASIUM_WEIGHTS: tuple[float, ...] = (1.0, 0.0, 1.0, 1.0)
"""``w`` of the ``gymnasium`` preset."""

THESIS_WEIGHTS: tuple[float, ...] = (5.0, 50.0, 1.0, 1.0)
"""``w`` of the ``thesis`` preset."""


def gymnasium() -> Linear:
    """Gymnasium's lander reward: ``u(v) = v_landing + v_shaping + v_fuel``, ``w = (1, 0, 1, 1)``."""
    return Linear.preset("gymnasium", GYMNASIUM_WEIGHTS, LANDER_OBJECTIVES)


def thesis() -> Linear:
    """The thesis's reward: ``u(v) = 5 v_landing + 50 v_leg_first + v_shaping + v_fuel``."""
    return Linear.preset("thesis", THESIS_WEIGHTS, LANDER_OBJECTIVES)
