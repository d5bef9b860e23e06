"""Workspace geometry in normalized units: the square [-1, 1]^2 and circular obstacles."""

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np


@dataclass
class Obstacle:
    """A circular obstacle in the workspace plane (normalized units).

    In the Drake station it is a cylinder crossing the plane; in the
    kinematic backend a disc. The planner never sees it.
    """

    # Centre [x, y] of the circle, normalized workspace units.
    center: list[float] = field(default_factory=lambda: [0.0, 0.0])
    # Radius of the circle, normalized workspace units (> 0).
    radius: float = 0.2


def obstacle_arrays(obstacles: Sequence[Obstacle]) -> tuple[np.ndarray, np.ndarray]:
    """Centres (M, 2) and radii (M,) of ``obstacles`` as arrays."""
    centers = np.array([o.center for o in obstacles], dtype=float).reshape(-1, 2)
    radii = np.array([o.radius for o in obstacles], dtype=float).reshape(-1)
    return centers, radii


def inside_any(points: np.ndarray, obstacles: Sequence[Obstacle],
               inflate: float = 0.0) -> np.ndarray:
    """Boolean mask of ``points`` (..., 2) inside any obstacle grown by ``inflate``."""
    points = np.asarray(points, dtype=float)
    if not obstacles:
        return np.zeros(points.shape[:-1], dtype=bool)
    centers, radii = obstacle_arrays(obstacles)
    d = np.linalg.norm(points[..., None, :] - centers, axis=-1)
    return np.any(d < radii + inflate, axis=-1)


def first_entry(a: np.ndarray, b: np.ndarray, center: np.ndarray,
                radius: float) -> float | None:
    """Fraction s in [0, 1] where the segment a -> b first enters the disc, or None.

    Returns 0 when ``a`` is already inside or on the boundary and the motion
    points inward; motion from the boundary outward or along it is free.
    """
    d = b - a
    f = a - center
    c = f @ f - radius * radius
    if c <= 0.0:
        return 0.0 if f @ d < 0.0 else None
    qa = d @ d
    if qa == 0.0:
        return None
    qb = 2.0 * (f @ d)
    disc = qb * qb - 4.0 * qa * c
    if disc < 0.0:
        return None
    s = (-qb - np.sqrt(disc)) / (2.0 * qa)
    return float(s) if 0.0 <= s <= 1.0 else None
