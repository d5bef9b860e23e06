"""Workspace geometry in normalized units: circles in the plane, spheres and boxes in 3-D.

2-D scenarios hold circles (centre [x, y], radius). In a 3-D workspace a
centre [x, y, z] with a radius is a sphere; with ``size`` the obstacle is an
axis-aligned box of those edge lengths (in 2-D too: a rectangle).
"""

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Optional

import numpy as np


@dataclass
class Obstacle:
    """A circular, spherical or box obstacle in the workspace (normalized units).

    In the Drake station a circle is a cylinder crossing the plane; in the
    kinematic backend a disc, a ball or a box. The planner never sees it.
    """

    # Centre [x, y] (the plane) or [x, y, z] (a 3-D workspace), normalized units.
    center: list[float] = field(default_factory=lambda: [0.0, 0.0])
    # Radius of the circle or sphere, normalized units (> 0); not used by a box.
    radius: float = 0.2
    # Edge lengths of an axis-aligned box, one per coordinate of the centre
    # (normalized units, each > 0); null: a circle or sphere of ``radius``.
    size: Optional[list[float]] = None

    @property
    def is_box(self) -> bool:
        return self.size is not None

    def bounding_radius(self) -> float:
        """The radius of the smallest ball around the centre that holds the obstacle."""
        if self.size is None:
            return float(self.radius)
        return float(0.5 * np.linalg.norm(self.size))


def obstacle_arrays(obstacles: Sequence[Obstacle]) -> tuple[np.ndarray, np.ndarray]:
    """Centres (M, D) and bounding radii (M,) of ``obstacles`` as arrays (D = 2 when empty)."""
    dim = len(obstacles[0].center) if len(obstacles) else 2
    centers = np.array([o.center for o in obstacles], dtype=float).reshape(-1, dim)
    radii = np.array([o.radius if o.size is None else o.bounding_radius()
                      for o in obstacles], dtype=float).reshape(-1)
    return centers, radii


def surface_distance(points: np.ndarray, obstacle: Obstacle) -> np.ndarray:
    """Signed distance (...) of ``points`` (..., D) from the obstacle's surface
    (negative inside): Euclidean for a ball, the exact box distance for a box."""
    rel = np.asarray(points, dtype=float) - np.asarray(obstacle.center, dtype=float)
    if obstacle.size is None:
        return np.linalg.norm(rel, axis=-1) - obstacle.radius
    q = np.abs(rel) - 0.5 * np.asarray(obstacle.size, dtype=float)
    outside = np.linalg.norm(np.maximum(q, 0.0), axis=-1)
    return outside + np.minimum(q.max(axis=-1), 0.0)


def inside_any(points: np.ndarray, obstacles: Sequence[Obstacle],
               inflate: float = 0.0) -> np.ndarray:
    """Boolean mask of ``points`` (..., D) inside any obstacle grown by ``inflate``."""
    points = np.asarray(points, dtype=float)
    if not obstacles:
        return np.zeros(points.shape[:-1], dtype=bool)
    if any(o.size is not None for o in obstacles):
        return np.any([surface_distance(points, o) < inflate for o in obstacles], axis=0)
    centers, radii = obstacle_arrays(obstacles)
    d = np.linalg.norm(points[..., None, :] - centers, axis=-1)
    return np.any(d < radii + inflate, axis=-1)


def first_entry(a: np.ndarray, b: np.ndarray, center: np.ndarray,
                radius: float) -> float | None:
    """Fraction s in [0, 1] where the segment a -> b first enters the disc (ball), or None.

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


# Bisection steps of ``box_entry``: the entry is found to 2^-50 of the step.
_BOX_ITERATIONS = 50


def box_entry(a: np.ndarray, b: np.ndarray, obstacle: Obstacle,
              clearance: float) -> float | None:
    """``first_entry`` for a box grown by ``clearance`` (a rounded box).

    The distance to a convex set is convex along a line, so g(s) =
    distance(a + s (b - a)) - clearance is convex: its minimum on [0, 1] is
    found by bisection on the slope, then the first root before it.
    """
    def g(s: float) -> float:
        return float(surface_distance(a + s * (b - a), obstacle)) - clearance

    eps = 1e-9
    if g(0.0) <= 0.0:
        return 0.0 if g(eps) < g(0.0) else None
    lo, hi = 0.0, 1.0  # the minimum of g on [0, 1]
    for _ in range(_BOX_ITERATIONS):
        mid = 0.5 * (lo + hi)
        if g(min(mid + eps, 1.0)) < g(mid):
            lo = mid
        else:
            hi = mid
    low = 0.5 * (lo + hi)
    if g(low) > 0.0 and g(1.0) > 0.0:
        return None
    if g(low) > 0.0:  # the minimum is at the end
        low = 1.0
    lo, hi = 0.0, low  # g(lo) > 0 >= g(hi)
    for _ in range(_BOX_ITERATIONS):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if g(mid) <= 0.0 else (mid, hi)
    return hi


def obstacle_entry(a: np.ndarray, b: np.ndarray, obstacle: Obstacle,
                   clearance: float) -> float | None:
    """Fraction of a -> b where it first comes within ``clearance`` of the obstacle
    (``first_entry`` for a ball, ``box_entry`` for a box), or None."""
    if obstacle.size is None:
        return first_entry(a, b, np.asarray(obstacle.center, dtype=float),
                           obstacle.radius + clearance)
    return box_entry(np.asarray(a, dtype=float), np.asarray(b, dtype=float), obstacle,
                     clearance)
