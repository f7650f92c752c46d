"""Seeds derived from a run's seed, one independent stream per purpose.

A run with seed ``s`` needs several seeds: one per training env, one per evaluation episode.
Offsets such as ``s + k`` make neighbouring runs share them (run 0's second episode is run 1's
first), so the seeds here come from ``numpy.random.SeedSequence`` keyed by ``(s, purpose)``:
different runs and different purposes get unrelated 32-bit values (two of them coincide only by
chance, about once in 2**32 pairs).
"""

from __future__ import annotations

import zlib

import numpy as np

TRAINING = "training"
EVALUATION = "evaluation"
WEIGHT_SELECTION = "weight-selection"  # GPI-LS's rounds: its policies valued at weights
EVALUATION_ACTIONS = "evaluation-actions"  # the random reference policy's actions


def derive_seeds(seed: int, purpose: str, count: int) -> list[int]:
    """``count`` seeds in [0, 2**32) for ``purpose`` (e.g. ``"evaluation"``) of run ``seed``.

    The same arguments always give the same list; a different seed or purpose gives an
    unrelated one.
    """
    if count < 0:
        raise ValueError(f"count must be >= 0, got {count}")
    if int(seed) < 0:
        raise ValueError(f"seed must be >= 0, got {seed}")
    # crc32 is a stable hash of the purpose (Python's hash() is salted per process).
    sequence = np.random.SeedSequence([int(seed), zlib.crc32(purpose.encode())])
    return [int(value) for value in sequence.generate_state(count, dtype=np.uint32)]
