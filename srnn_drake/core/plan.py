"""The mental plan: the planner's output, the tracker's and the learner's input."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class MentalPlan:
    """A planned tool path in normalized workspace units.

    Attributes:
        positions: (T + 1, D) array (D = 2, or 3 in a 3-D workspace); row 0
            is the actual tool position the plan starts from, row k the
            planned position at ``start_time + k * step_duration``.
        start_time: simulation time (s) at which execution of row 0 begins.
        step_duration: time (s) between consecutive rows.
    """

    positions: np.ndarray
    start_time: float = 0.0
    step_duration: float = 0.05

    def __post_init__(self) -> None:
        self.positions = np.asarray(self.positions, dtype=float)
        if self.positions.ndim != 2 or self.positions.shape[1] not in (2, 3):
            raise ValueError("MentalPlan.positions must have shape (T + 1, 2) or (T + 1, 3), "
                             f"got {self.positions.shape}")
        if self.positions.shape[0] < 2:
            raise ValueError("MentalPlan.positions needs at least 2 rows (start and one step)")
        if not self.step_duration > 0:
            raise ValueError(f"MentalPlan.step_duration must be > 0, got {self.step_duration}")

    def __deepcopy__(self, memo: dict) -> "MentalPlan":
        # Drake clones abstract state before every unrestricted update; a plan
        # is a small array and two floats, so copy just those (fast).
        return MentalPlan(self.positions.copy(), self.start_time, self.step_duration)

    @property
    def steps(self) -> int:
        """Number of network steps T (rows minus the start row)."""
        return self.positions.shape[0] - 1

    @property
    def end_time(self) -> float:
        """Simulation time (s) at which the last row is reached."""
        return self.start_time + self.steps * self.step_duration

    def times(self) -> np.ndarray:
        """Times (s) of every row."""
        return self.start_time + self.step_duration * np.arange(self.positions.shape[0])


def plan_to_vector(plan: MentalPlan) -> np.ndarray:
    """[start_time, step_duration, x0, y0, (z0,) x1, ...]: a plan as discrete state."""
    return np.concatenate([[plan.start_time, plan.step_duration], plan.positions.ravel()])


def plan_from_vector(vector: np.ndarray, dim: int = 2) -> MentalPlan:
    """Inverse of :func:`plan_to_vector` for a plan of ``dim`` coordinates (2 or 3)."""
    return MentalPlan(vector[2:].reshape(-1, dim).copy(), float(vector[0]), float(vector[1]))
