"""A point tool that follows the mental plan and stops at obstacles."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from srnn_drake.core.geometry import Obstacle, obstacle_entry


@dataclass
class Execution:
    """What the tool did during one segment.

    Attributes:
        executed: (T + 1, D) tool positions at the plan's steps; row 0 is the
            position the segment started from.
        stop_step: first row at the stop position, or None.
        stop_offset: time (s) from the segment start to the stop, or None.
        obstacle: index of the obstacle that stopped the tool, or None.
    """

    executed: np.ndarray
    stop_step: int | None = None
    stop_offset: float | None = None
    obstacle: int | None = None

    def stop_time(self, start_time: float) -> float | None:
        """Simulation time of the stop, for a segment that started at ``start_time``."""
        return None if self.stop_offset is None else start_time + self.stop_offset


def execute(plan: np.ndarray, position: np.ndarray, step_duration: float,
            obstacles: Sequence[Obstacle], clearance: float, lag: float = 0.0,
            noise: float = 0.0, rng: np.random.Generator | None = None,
            retract_distance: float = 0.0, retract_speed: float = 0.5,
            bounds: np.ndarray | None = None) -> Execution:
    """Move the tool from ``position`` along ``plan`` rows 1..T.

    With ``lag`` > 0 the tool follows each row through a first-order lag of
    that time constant; ``noise`` adds i.i.d. Gaussian steps (needs ``rng``).
    The tool stops at the first point where it would enter an obstacle grown
    by ``clearance`` (the tool radius: contact; or the tool radius plus the
    station's safety margin, ``Scenario.kinematic_stop_clearance``); then it
    holds there for the rest of the segment, or,
    with ``retract_distance`` > 0, backs off along its approach path at
    ``retract_speed`` (units/s) and holds. The tool stays in the workspace:
    [-1, 1] on every axis, or within ``bounds`` (D,) half-extents (a 3-D box).
    """
    plan = np.asarray(plan, dtype=float)
    executed = np.empty_like(plan)
    executed[0] = position
    gain = 1.0 if lag <= 0.0 else 1.0 - np.exp(-step_duration / lag)
    x = np.asarray(position, dtype=float).copy()
    for k in range(1, plan.shape[0]):
        target = x + gain * (plan[k] - x)
        if noise > 0.0:
            target = target + noise * rng.standard_normal(x.size)
        target = np.clip(target, -1.0, 1.0) if bounds is None else np.clip(target, -bounds,
                                                                           bounds)
        hit = _first_hit(x, target, obstacles, clearance)
        if hit is not None:
            s, j = hit
            contact = x + s * (target - x)
            executed[k:] = contact
            if retract_distance > 0.0:
                approach = np.vstack([executed[:k], contact])
                for row in range(k + 1, plan.shape[0]):
                    back = min(retract_distance, (row - k) * retract_speed * step_duration)
                    executed[row] = point_back_along(approach, back)
            return Execution(executed, k, (k - 1 + s) * step_duration, j)
        x = target
        executed[k] = x
    return Execution(executed)


def _first_hit(a, b, obstacles, clearance):
    best = None
    for j, obstacle in enumerate(obstacles):
        s = obstacle_entry(a, b, obstacle, clearance)
        if s is not None and (best is None or s < best[0]):
            best = (s, j)
    return best


def point_back_along(path: np.ndarray, distance: float) -> np.ndarray:
    """The point ``distance`` back from the end of the polyline ``path`` (its start at most)."""
    for a, b in zip(path[-1:0:-1], path[-2::-1]):
        length = np.linalg.norm(b - a)
        if distance <= length:
            return a + (b - a) * (distance / length if length > 0 else 0.0)
        distance -= length
    return path[0].copy()
