"""Frames of the lander, drawn with numpy alone (no display library is needed for "rgb_array").

The picture follows Gymnasium's lander: a dark sky over a light moon, yellow flags at the pad's
ends, the purple lander with its legs, and engine flames as short-lived particles. Particles are
decoration: they are tracked only while an env renders, and never touch the physics.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from morl.envs import constants as C

if TYPE_CHECKING:
    from morl.envs.lunar_lander import MOLunarLander

SKY = (0, 0, 0)
MOON = (255, 255, 255)
HULL_FILL = (128, 102, 230)
HULL_EDGE = (77, 77, 128)
FLAG_POLE = (255, 255, 255)
FLAG = (204, 204, 0)
FLAG_POLE_PX = 50

_PARTICLE_DECAY = 0.15  # life lost per frame
_MAX_PARTICLES = 64  # a particle lives at most 7 frames; two engines emit one each per step
_PARTICLE_MASS = {
    True: 3.5 * math.pi * (2 / C.SCALE) ** 2,
    False: 0.7 * math.pi * (2 / C.SCALE) ** 2,
}


def _to_pixels(points: np.ndarray) -> np.ndarray:
    """World metres (x right, y up) to image pixels (column, row from the top)."""
    pixels = np.empty_like(points, dtype=np.float64)
    pixels[..., 0] = points[..., 0] * C.SCALE
    pixels[..., 1] = C.VIEWPORT_H - points[..., 1] * C.SCALE
    return pixels


def fill_convex_polygon(
    image: np.ndarray, vertices: np.ndarray, color: tuple[int, int, int]
) -> None:
    """Fill a convex polygon given in pixel coordinates (either winding) into ``image``."""
    height, width = image.shape[:2]
    x0 = max(int(np.floor(vertices[:, 0].min())), 0)
    x1 = min(int(np.ceil(vertices[:, 0].max())) + 1, width)
    y0 = max(int(np.floor(vertices[:, 1].min())), 0)
    y1 = min(int(np.ceil(vertices[:, 1].max())) + 1, height)
    if x0 >= x1 or y0 >= y1:
        return
    cols = np.arange(x0, x1) + 0.5
    rows = np.arange(y0, y1)[:, None] + 0.5
    edges = np.roll(vertices, -1, axis=0) - vertices
    cross = edges[:, 0, None, None] * (rows - vertices[:, 1, None, None]) - edges[
        :, 1, None, None
    ] * (cols - vertices[:, 0, None, None])
    inside = np.all(cross >= 0, axis=0) | np.all(cross <= 0, axis=0)
    image[y0:y1, x0:x1][inside] = color


def draw_polyline(
    image: np.ndarray, vertices: np.ndarray, color: tuple[int, int, int], closed: bool = True
) -> None:
    """Draw one-pixel lines through pixel-coordinate ``vertices``."""
    height, width = image.shape[:2]
    points = np.vstack([vertices, vertices[:1]]) if closed else vertices
    for start, end in zip(points[:-1], points[1:], strict=True):
        count = int(max(abs(end[0] - start[0]), abs(end[1] - start[1]))) + 2
        t = np.linspace(0.0, 1.0, count)[:, None]
        samples = np.floor(start + (end - start) * t).astype(np.int64)
        keep = (
            (samples[:, 0] >= 0)
            & (samples[:, 0] < width)
            & (samples[:, 1] >= 0)
            & (samples[:, 1] < height)
        )
        image[samples[keep, 1], samples[keep, 0]] = color


def fill_disc(
    image: np.ndarray, center: tuple[float, float], radius: float, color: tuple[int, int, int]
) -> None:
    """Fill a disc of ``radius`` pixels around ``center`` (pixel coordinates)."""
    height, width = image.shape[:2]
    cx, cy = center
    x0, x1 = max(int(cx - radius), 0), min(int(cx + radius) + 2, width)
    y0, y1 = max(int(cy - radius), 0), min(int(cy + radius) + 2, height)
    if x0 >= x1 or y0 >= y1:
        return
    cols = np.arange(x0, x1) + 0.5 - cx
    rows = np.arange(y0, y1)[:, None] + 0.5 - cy
    image[y0:y1, x0:x1][cols * cols + rows * rows <= radius * radius] = color


def _body_polygon(body: Any, shape: Any) -> np.ndarray:
    """A pymunk polygon's vertices in world metres."""
    local = np.array([tuple(v) for v in shape.get_vertices()], dtype=np.float64)
    cos, sin = math.cos(body.angle), math.sin(body.angle)
    world = np.empty_like(local)
    world[:, 0] = body.position.x + cos * local[:, 0] - sin * local[:, 1]
    world[:, 1] = body.position.y + sin * local[:, 0] + cos * local[:, 1]
    return world


class LanderRenderer:
    """Draws frames of a :class:`MOLunarLander` and, for "human", shows them in a window."""

    def __init__(self) -> None:
        self._particles: list[list[float]] = []  # x, y, vx, vy, life (metres, m/s)
        self._window: Any = None
        self._clock: Any = None
        self._terrain_key: int | None = None
        self._background: np.ndarray | None = None

    def __getstate__(self) -> dict[str, Any]:
        """The flames, for a snapshot of the env; a window or cached background is not copied
        (a copy opens its own window when it shows a frame)."""
        state = self.__dict__.copy()
        state.update(_window=None, _clock=None, _terrain_key=None, _background=None)
        return state

    def reset(self) -> None:
        """Forget the flames of the previous episode."""
        self._particles.clear()

    def emit(
        self, x: float, y: float, impulse_x: float, impulse_y: float, throttle: float, main: bool
    ) -> None:
        """Add a flame particle thrown out by an engine impulse at (x, y)."""
        mass = _PARTICLE_MASS[main]
        self._particles.append([x, y, impulse_x / mass, impulse_y / mass, throttle])
        if len(self._particles) > _MAX_PARTICLES:  # frames are not being drawn; keep the newest
            del self._particles[: len(self._particles) - _MAX_PARTICLES]

    def _advance_particles(self) -> None:
        alive = []
        for particle in self._particles:
            particle[4] -= _PARTICLE_DECAY
            if particle[4] < 0.0:
                continue
            particle[2] *= 0.9  # exhaust slows quickly; no physics is needed for decoration
            particle[3] = particle[3] * 0.9 + C.GRAVITY * C.DT
            particle[0] += particle[2] * C.DT
            particle[1] += particle[3] * C.DT
            alive.append(particle)
        self._particles = alive

    def _draw_background(self, env: MOLunarLander) -> np.ndarray:
        terrain = env.terrain
        assert terrain is not None
        if self._terrain_key != id(terrain) or self._background is None:
            image = np.empty((C.VIEWPORT_H, C.VIEWPORT_W, 3), dtype=np.uint8)
            image[:] = SKY
            columns = (np.arange(C.VIEWPORT_W) + 0.5) / C.SCALE
            surface_rows = C.VIEWPORT_H - np.asarray(terrain.height_at(columns)) * C.SCALE
            rows = np.arange(C.VIEWPORT_H)[:, None] + 0.5
            image[rows >= surface_rows[None, :]] = MOON
            for flag_x in (terrain.pad_x1, terrain.pad_x2):
                x = flag_x * C.SCALE
                base = C.VIEWPORT_H - terrain.pad_y * C.SCALE
                top = base - FLAG_POLE_PX
                draw_polyline(image, np.array([[x, base], [x, top]]), FLAG_POLE, closed=False)
                fill_convex_polygon(
                    image, np.array([[x, top], [x, top + 10], [x + 25, top + 5]]), FLAG
                )
            self._background = image
            self._terrain_key = id(terrain)
        return self._background.copy()

    def draw(self, env: MOLunarLander) -> np.ndarray:
        """The current frame, shape (400, 600, 3), dtype uint8."""
        image = self._draw_background(env)
        self._advance_particles()
        for x, y, _, _, life in self._particles:
            color = (
                int(255 * max(0.2, min(1.0, 0.15 + life))),
                int(255 * max(0.2, 0.5 * life)),
                int(255 * max(0.2, 0.5 * life)),
            )
            center = _to_pixels(np.array([x, y]))
            fill_disc(image, (center[0], center[1]), 2.0, color)
        bodies = (env.lander, *env.legs)
        for body in bodies:
            for shape in body.shapes:
                polygon = _to_pixels(_body_polygon(body, shape))
                fill_convex_polygon(image, polygon, HULL_FILL)
                draw_polyline(image, polygon, HULL_EDGE)
        return image

    def show(self, frame: np.ndarray, fps: int) -> None:
        """Show ``frame`` in a window (needs pygame and a display)."""
        try:
            import pygame
        except ImportError as error:
            raise gym_dependency_error() from error
        if self._window is None:
            pygame.display.init()
            self._window = pygame.display.set_mode((C.VIEWPORT_W, C.VIEWPORT_H))
            pygame.display.set_caption("morl lunar lander")
            self._clock = pygame.time.Clock()
        pygame.surfarray.blit_array(self._window, np.ascontiguousarray(frame.transpose(1, 0, 2)))
        pygame.event.pump()
        pygame.display.flip()
        self._clock.tick(fps)

    def close(self) -> None:
        """Close the window, if one is open."""
        if self._window is not None:
            import pygame

            pygame.display.quit()
            self._window = None


def gym_dependency_error() -> Exception:
    """The error raised when "human" rendering lacks pygame."""
    from gymnasium.error import DependencyNotInstalled

    return DependencyNotInstalled(
        'render_mode="human" needs pygame and a display: pip install pygame '
        '(or use render_mode="rgb_array")'
    )
