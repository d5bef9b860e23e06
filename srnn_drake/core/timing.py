"""When to start planning the next segment.

Planning starts as late as possible, so it uses the freshest feedback: at
t_end - (mean + 3 std) of the measured planning times.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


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


@dataclass(frozen=True)
class SegmentClock:
    """The one definition of the loop's time grid.

    Segment k runs over [k T, (k + 1) T) with T = ``steps * step_duration``;
    its plan has rows 0..steps at the plan steps k T + j ``step_duration``.
    Every system that samples at the plan steps declares its periodic event
    with :attr:`step_duration` and offset 0, so their event times coincide
    exactly and Drake orders them by event kind, never by rounding.
    """

    step_duration: float
    steps: int

    @property
    def segment_duration(self) -> float:
        """T (s)."""
        return self.steps * self.step_duration

    def step_at(self, time: float) -> int:
        """Index of the plan step at ``time`` (counted from t = 0)."""
        return round(time / self.step_duration)

    def segment_at(self, time: float) -> int:
        """The segment running at ``time`` (a boundary belongs to the segment it starts)."""
        return math.floor(time / self.segment_duration + 1e-9)

    def segment_start(self, segment: int) -> float:
        """k T."""
        return segment * self.segment_duration

    def plan_time(self, segment: int, lead: float) -> float:
        """When ``segment`` is planned: ``lead`` (s) before its start (segment 0 at 0)."""
        return max(0.0, self.segment_start(segment) - lead)

    def grid_time(self, time: float) -> float:
        """``time`` moved onto the plan-step grid as Drake computes its event times.

        Drake's periodic events fire at k * ``step_duration``, which may lie a
        rounding error after ``time`` (12 segments of 0.8 s end at
        9.600000000000001 s); advancing to ``grid_time(t)`` instead of ``t``
        keeps the events of a segment ending at t in reach of
        ``AdvancePendingEvents``.
        """
        k = round(time / self.step_duration)
        on_grid = k * self.step_duration
        return max(time, on_grid) if math.isclose(on_grid, time, abs_tol=1e-9) else time

    def stop_step(self, stop_time: float, segment: int) -> int | None:
        """First row of ``segment`` at or after ``stop_time`` (1..steps); None outside it."""
        start = self.segment_start(segment)
        if math.isnan(stop_time) or not (
                start - 1e-9 <= stop_time <= start + self.segment_duration + 1e-9):
            return None
        return min(self.steps, max(1, math.ceil((stop_time - start) / self.step_duration - 1e-9)))
