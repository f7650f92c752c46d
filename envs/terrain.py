"""The lander's moon surface: a random polyline of 11 chunks with a flat landing pad.

Geometry and random draws follow Gymnasium's LunarLander-v3, so the same generator state gives
the same surface as Gymnasium's lander does.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from morl.envs.constants import CHUNKS, VIEWPORT_H_M, VIEWPORT_W_M

# The chunks' x coordinates (m): the same for every surface.
_CHUNK_X = tuple(VIEWPORT_W_M / (CHUNKS - 1) * i for i in range(CHUNKS))


@dataclass(frozen=True)
class Terrain:
    """A surface polyline in metres, with the pad between ``pad_x1`` and ``pad_x2``."""

    x: np.ndarray  # chunk x coordinates, shape (CHUNKS,)
    y: np.ndarray  # smoothed heights, shape (CHUNKS,)
    pad_x1: float
    pad_x2: float
    pad_y: float  # the reference height of the observation (the pad's nominal height)

    @property
    def segments(self) -> list[tuple[tuple[float, float], tuple[float, float]]]:
        """Consecutive polyline points as ((x1, y1), (x2, y2)) pairs."""
        points = list(zip(self.x.tolist(), self.y.tolist(), strict=True))
        return list(zip(points[:-1], points[1:], strict=True))

    def height_at(self, x: np.ndarray | float) -> np.ndarray | float:
        """Surface height under ``x`` (linear between chunk points)."""
        return np.interp(x, self.x, self.y)


def generate_terrain(rng: np.random.Generator) -> Terrain:
    """Draw a fresh surface: ``CHUNKS + 1`` uniform heights, a flat pad, then smoothing.

    Consumes exactly the draws Gymnasium's lander makes for its terrain, in the same order.
    """
    heights = rng.uniform(0.0, VIEWPORT_H_M / 2.0, size=(CHUNKS + 1,)).tolist()
    middle = CHUNKS // 2
    pad_y = VIEWPORT_H_M / 4.0
    heights[middle - 2 : middle + 3] = [pad_y] * 5
    # Gymnasium smooths with 0.33 (not 1/3) and lets index -1 wrap to the last height; the
    # pad therefore lies at 0.99 * pad_y, a fact the observation's y offset inherits. (Python
    # floats: the same IEEE sums as numpy's, at a fraction of the cost for 11 values.)
    smooth_y = [0.33 * (heights[i - 1] + heights[i] + heights[i + 1]) for i in range(CHUNKS)]
    return Terrain(
        x=np.array(_CHUNK_X),
        y=np.array(smooth_y),
        pad_x1=_CHUNK_X[middle - 1],
        pad_x2=_CHUNK_X[middle + 1],
        pad_y=pad_y,
    )
