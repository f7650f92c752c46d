"""Scalarizers: turn vectors of objective values into preferences. Numpy only.

A scalarizer with ``d`` objectives has ``best(q)``, the preferred action of value vectors
``q[..., A, d]``, and, where it exists, a utility ``utility(v)`` of ``v[..., d]``:

- ``linear(weights)``: ``u(v) = sum_i w_i v_i``; presets ``gymnasium`` ``w = (1, 0, 1, 1)`` and
  ``thesis`` ``w = (5, 50, 1, 1)`` over the lander's ``(landing, leg_first, shaping, fuel)``;
- ``chebyshev(weights, reference, augmentation=rho)``: ``u(v) = -(max_i d_i + rho sum_i d_i)``,
  ``d_i = w_i |v_i - z_i|`` (``rho = 0``: the plain weighted Chebyshev utility);
- ``lexicographic(order, thresholds)``: thresholded lexicographic ordering, ``best`` only.

Another project uses one on its own arrays in five lines:

    >>> import numpy as np
    >>> from morl import scalarizers
    >>> tlo = scalarizers.get("lexicographic", order=[1, 0], thresholds={1: 0.5})
    >>> q = np.array([[0.9, 0.2], [0.1, 0.7]])  # 2 actions x 2 objectives
    >>> int(tlo.best(q))  # action 1: its objective 1 meets the threshold, action 0's does not
    1

A scalarizer called on values is its utility: ``s(v)`` is ``s.utility(v)``.

``get``, ``available``, ``from_config`` and ``parse`` find scalarizers by name, including
third-party ones from the entry-point group ``morl.scalarizers``; ``get`` takes a name with
keyword parameters or a whole spec such as ``"linear:[1,0,1,1]"``, as the CLI does; ``simplex_grid``,
``dirichlet_weights`` and ``axis_sweep`` make weights for sweeps. Torch versions of ``utility``
and ``best`` are in ``morl.torch_scalarize``; a gymnasium wrapper in ``morl.envs.wrappers``.
"""

from .base import NoUtilityError, Scalarizer
from .chebyshev import Chebyshev
from .lexicographic import Lexicographic
from .linear import Linear
from .presets import GYMNASIUM_WEIGHTS, LANDER_OBJECTIVES, THESIS_WEIGHTS, gymnasium, thesis
from .registry import (
    ENTRY_POINT_GROUP,
    UnknownScalarizerError,
    available,
    from_config,
    get,
    parse,
    parse_spec,
    refresh,
    register,
    unregister,
)
from .weights import axis_sweep, dirichlet_weights, simplex_grid

__all__ = [
    "ENTRY_POINT_GROUP",
    "GYMNASIUM_WEIGHTS",
    "LANDER_OBJECTIVES",
    "THESIS_WEIGHTS",
    "Chebyshev",
    "Lexicographic",
    "Linear",
    "NoUtilityError",
    "Scalarizer",
    "UnknownScalarizerError",
    "available",
    "axis_sweep",
    "dirichlet_weights",
    "from_config",
    "get",
    "gymnasium",
    "parse",
    "parse_spec",
    "refresh",
    "register",
    "simplex_grid",
    "thesis",
    "unregister",
]
