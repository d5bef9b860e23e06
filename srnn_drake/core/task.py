"""The via-point task: which via point is active, and when it counts as reached.

Via points are visited in order and looped. Only the active one's context
neurons spike; it stays active until the tool comes within the tolerance.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class TaskState:
    """Progress through the via-point loop."""

    # Index of the active via point.
    active: int = 0
    # Via points reached so far.
    reached: int = 0

    def laps(self, num_via_points: int) -> int:
        """Completed loops through all via points."""
        return self.reached // num_via_points


def advance(state: TaskState, positions: np.ndarray, via_points: np.ndarray,
            tolerance: float) -> tuple[TaskState, list[int]]:
    """Walk the tool positions (L, 2) in order and switch via points when reached.

    Returns:
        The new state and, for every position row at which a via point was
        reached, that row's index (a row may reach at most one via point).
    """
    via_points = np.asarray(via_points, dtype=float)
    active, reached = state.active, state.reached
    rows = []
    for row, position in enumerate(np.asarray(positions, dtype=float)):
        if np.linalg.norm(position - via_points[active]) < tolerance:
            rows.append(row)
            reached += 1
            active = (active + 1) % len(via_points)
    return TaskState(active=active, reached=reached), rows
