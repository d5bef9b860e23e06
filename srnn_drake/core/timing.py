"""When to start planning the next segment (DESIGN §3).

Planning starts as late as possible, so it uses the freshest feedback: at
t_end - (mean + 3 std) of the measured planning times.
"""

from __future__ import annotations

import math


class PlanningTimeEstimator:
    """Running mean and std of planning times (Welford), and the start rule."""

    def __init__(self, initial_lead: float = 0.05, sigmas: float = 3.0) -> None:
        """Args:
            initial_lead: lead time (s) used before any planning time is known.
            sigmas: how many standard deviations of margin to add to the mean.
        """
        if initial_lead < 0:
            raise ValueError(f"initial_lead must be >= 0, got {initial_lead}")
        self._initial_lead = initial_lead
        self._sigmas = sigmas
        self._count = 0
        self._mean = 0.0
        self._m2 = 0.0

    @classmethod
    def from_moments(cls, count: float, mean: float, m2: float,
                     initial_lead: float = 0.05, sigmas: float = 3.0) -> "PlanningTimeEstimator":
        """An estimator resumed from :meth:`moments` (for state kept as numbers)."""
        estimator = cls(initial_lead, sigmas)
        estimator._count, estimator._mean, estimator._m2 = int(count), float(mean), float(m2)
        return estimator

    def moments(self) -> list[float]:
        """[count, mean, m2]: everything the estimator knows, as numbers."""
        return [float(self._count), self._mean, self._m2]

    def record(self, seconds: float) -> None:
        """Add one measured planning time (s)."""
        if not seconds >= 0:
            raise ValueError(f"planning time must be >= 0, got {seconds}")
        self._count += 1
        delta = seconds - self._mean
        self._mean += delta / self._count
        self._m2 += delta * (seconds - self._mean)

    @property
    def count(self) -> int:
        return self._count

    @property
    def mean(self) -> float:
        return self._mean

    @property
    def std(self) -> float:
        """Sample standard deviation (0 with fewer than two measurements)."""
        return math.sqrt(self._m2 / (self._count - 1)) if self._count > 1 else 0.0

    def lead(self) -> float:
        """How long (s) before the segment end planning should start."""
        if self._count == 0:
            return self._initial_lead
        return self._mean + self._sigmas * self.std

    def planning_start(self, segment_end: float) -> float:
        """Time at which to start planning the segment that follows ``segment_end``."""
        return segment_end - self.lead()
