"""Equally spaced weight vectors on the simplex: the layout every multi-policy front and every
expected utility is computed under.

The layout is pymoo's Riesz s-energy reference directions, seeded as morl-baselines seeds them.
The energy method optimises the layout, which takes seconds even for five points in 2-D, and
every ``morl pareto`` or ``morl study`` process would pay that again: so each layout is kept on
disk once computed, in ``$MORL_CACHE_DIR`` (default ``$XDG_CACHE_HOME/morl``, else
``~/.cache/morl``), keyed by pymoo's release, since the layout depends on it. A cached file
that does not read back as a valid layout is recomputed and replaced, never used.
"""

from __future__ import annotations

import functools
import os
import tempfile
from importlib import metadata
from pathlib import Path

import numpy as np

# The seed of the energy method's layout of the weights, morl-baselines' own. The layout also
# depends on pymoo's release: from 0.6.1.6 on it differs from the 0.6.1.5 that morl-baselines'
# venv needs (up to 0.002 apart in 2-D, 0.05 in 3-D, 0.11 in 4-D, measured with
# benchmarks/indicator_agreement.py's recorded weights), so the benchmarks against it evaluate
# both sides under its weights.
WEIGHT_LAYOUT_SEED = 42
CACHE_DIR_VARIABLE = "MORL_CACHE_DIR"


def equally_spaced_weights(num_objectives: int, count: int) -> np.ndarray:
    """``count`` weight vectors spread evenly over the ``num_objectives``-simplex (pymoo's
    Riesz s-energy reference directions, seeded), float64 ``[count, d]``, each summing to 1."""
    if num_objectives < 1 or count < 1:
        raise ValueError(
            f"equally_spaced_weights({num_objectives}, {count}): expected num_objectives >= 1 "
            "and count >= 1"
        )
    if num_objectives == 1:
        return np.ones((count, 1))
    if count == 1:
        return np.full((1, num_objectives), 1.0 / num_objectives)
    return _energy_directions(num_objectives, count).copy()


def cache_dir() -> Path:
    """Where computed layouts are kept: ``$MORL_CACHE_DIR``, else ``$XDG_CACHE_HOME/morl``,
    else ``~/.cache/morl``."""
    if os.environ.get(CACHE_DIR_VARIABLE):
        return Path(os.environ[CACHE_DIR_VARIABLE])
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "morl"


def layout_file(num_objectives: int, count: int) -> Path:
    """The cache file of one layout, named by everything the layout depends on."""
    pymoo = metadata.version("pymoo")
    name = f"energy-d{num_objectives}-n{count}-seed{WEIGHT_LAYOUT_SEED}-pymoo{pymoo}.npy"
    return cache_dir() / "weights" / name


def is_layout(weights: object, num_objectives: int, count: int) -> bool:
    """Whether ``weights`` is a ``[count, num_objectives]`` array of non-negative finite rows
    that each sum to 1."""
    return (
        isinstance(weights, np.ndarray)
        and weights.dtype == np.float64
        and weights.shape == (count, num_objectives)
        and bool(np.isfinite(weights).all())
        and bool((weights >= 0.0).all())
        and bool(np.allclose(weights.sum(axis=1), 1.0, rtol=0.0, atol=1e-12))
    )


@functools.lru_cache(maxsize=32)
def _energy_directions(num_objectives: int, count: int) -> np.ndarray:
    path = layout_file(num_objectives, count)
    try:
        cached = np.load(path, allow_pickle=False)
    except (OSError, ValueError, EOFError):
        cached = None
    if is_layout(cached, num_objectives, count):
        return cached
    weights = _compute_energy_directions(num_objectives, count)
    _store(path, weights)
    return weights


def _compute_energy_directions(num_objectives: int, count: int) -> np.ndarray:
    from pymoo.util.ref_dirs import get_reference_directions  # pymoo loads in about a second

    weights = get_reference_directions("energy", num_objectives, count, seed=WEIGHT_LAYOUT_SEED)
    weights = np.clip(np.asarray(weights, dtype=np.float64), 0.0, None)
    return weights / weights.sum(axis=1, keepdims=True)


def _store(path: Path, weights: np.ndarray) -> None:
    # Written whole to a temporary file and renamed, so a reader never sees half a file; a
    # cache that cannot be written (a read-only home) only costs the next process the compute.
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        descriptor, temporary = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
    except OSError:
        return
    try:
        with os.fdopen(descriptor, "wb") as handle:
            np.save(handle, weights, allow_pickle=False)
        os.replace(temporary, path)
    except OSError:
        Path(temporary).unlink(missing_ok=True)
