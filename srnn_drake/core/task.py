"""The via-point task: which via point is active, and when it counts as reached.

Via points are visited in order and looped. Only the active one's context
neurons spike; it stays active until the tool comes within the tolerance, or,
with a timeout, until it has been active that long without being reached:
then it is recorded as skipped and the next one becomes active, so an
unreachable via point (e.g. one enclosed by obstacles) never stalls a run.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class TaskState:
    """Progress through the via-point loop."""

    # Index of the active via point.
    active: int = 0
    # Via points reached so far.
    reached: int = 0
    # Time (s) at which the active via point became active.
    activated_at: float = 0.0
    # Via points given up on after the timeout so far.
    skipped: int = 0

    def laps(self, num_via_points: int) -> int:
        """Completed loops through all via points."""
        return self.reached // num_via_points


@dataclass
class TaskUpdate:
    """What :func:`update_task` did with one batch of tool positions.

    Attributes:
        state: the new task state.
        reached_rows: position rows at which a via point was reached.
        skipped_rows: position rows at which the active via point timed out.
    """

    state: TaskState
    reached_rows: list[int] = field(default_factory=list)
    skipped_rows: list[int] = field(default_factory=list)


def update_task(state: TaskState, positions: np.ndarray, via_points: np.ndarray,
                tolerance: float, times: np.ndarray | None = None,
                timeout: float | None = None) -> TaskUpdate:
    """Walk the tool positions (L, D) in order; switch via points when reached or timed out.

    Args:
        times: (L,) time (s) of each position row; needed for a timeout and
            to keep ``activated_at`` current.
        timeout: a via point active this long (s) without being reached is
            skipped at the first row where ``times[row] - activated_at >=
            timeout``; None or <= 0 never skips.

    A row may switch at most one via point; reaching wins over timing out.
    """
    via_points = np.asarray(via_points, dtype=float)
    positions = np.asarray(positions, dtype=float).reshape(-1, via_points.shape[-1])
    timed = timeout is not None and timeout > 0
    if times is not None:
        times = np.asarray(times, dtype=float).reshape(-1)
        if times.shape[0] != positions.shape[0]:
            raise ValueError(f"times has {times.shape[0]} rows, positions {positions.shape[0]}")
    elif timed:
        raise ValueError("a via-point timeout needs the times of the positions")
    new = TaskState(**vars(state))
    result = TaskUpdate(new)
    for row, position in enumerate(positions):
        if np.linalg.norm(position - via_points[new.active]) < tolerance:
            result.reached_rows.append(row)
            new.reached += 1
        elif timed and times[row] - new.activated_at >= timeout:
            result.skipped_rows.append(row)
            new.skipped += 1
        else:
            continue
        new.active = (new.active + 1) % len(via_points)
        if times is not None:
            new.activated_at = float(times[row])
    return result


def advance(state: TaskState, positions: np.ndarray, via_points: np.ndarray,
            tolerance: float, *, times: np.ndarray | None = None,
            timeout: float | None = None) -> tuple[TaskState, list[int]]:
    """:func:`update_task` returning only the new state and the reached rows.

    Returns:
        The new state and, for every position row at which a via point was
        reached, that row's index (a row may reach at most one via point).
    """
    result = update_task(state, positions, via_points, tolerance, times, timeout)
    return result.state, result.reached_rows


def last_reach(seen: float, last: float, task: np.ndarray) -> tuple[float, float]:
    """(via points reached, time of the last reach) after one look at a task vector
    [active, reached, activated at, skipped] (``ViaPointTask``'s ``task`` port): a
    reach activates the next via point, so its time is that activation time.

    For the systems that measure a stall (no via point reached for a while) and
    keep these two numbers as their state; a skip is not progress.
    """
    _, reached, activated_at, _ = task
    return (float(reached), float(activated_at)) if reached > seen else (seen, last)
