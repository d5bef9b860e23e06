"""PlanSchedule: a fixed list of mental plans, released at given times.

A stand-in for the SRNN planner in tests, benchmarks and examples: the output
is a pure function of time (plan k from its release time on), and
``segment_index`` counts the released plans, for ContactSafetyStop's reset.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, Context, LeafSystem

from srnn_drake.core.plan import MentalPlan


class PlanSchedule(LeafSystem):
    """Outputs plan k of ``plans`` from ``plans[k].start_time - lead`` on.

    .. pydrake_system::

        name: PlanSchedule
        output_ports:
        - mental_plan
        - segment_index
    """

    def __init__(self, plans: Sequence[MentalPlan], *, lead: float = 0.01) -> None:
        super().__init__()
        if not plans:
            raise ValueError("PlanSchedule needs at least one plan")
        self._plans = list(plans)
        self._release = np.array([p.start_time - lead for p in self._plans])
        self.DeclareAbstractOutputPort(
            "mental_plan", lambda: AbstractValue.Make(self._plans[0]),
            self.CalcPlan, prerequisites_of_calc={self.time_ticket()})
        self.DeclareVectorOutputPort(
            "segment_index", 1, self.CalcIndex,
            prerequisites_of_calc={self.time_ticket()})

    def _Index(self, t: float) -> int:
        return max(int(np.searchsorted(self._release, t, side="right")) - 1, 0)

    def CalcPlan(self, context: Context, output: AbstractValue) -> None:
        output.set_value(self._plans[self._Index(context.get_time())])

    def CalcIndex(self, context: Context, output: BasicVector) -> None:
        output.SetAtIndex(0, float(self._Index(context.get_time())))


def plans_along(path: np.ndarray, *, step_duration: float = 0.05, steps: int = 16,
                start_time: float = 0.0) -> list[MentalPlan]:
    """Cuts a sampled path (N, 2) (one row per step) into consecutive plans.

    Plan i covers rows [i * steps, (i + 1) * steps] and starts at
    ``start_time + i * steps * step_duration``; consecutive plans share
    their boundary row, as the online loop's segments do.
    """
    path = np.asarray(path, dtype=float)
    plans = []
    i = 0
    while i * steps < len(path) - 1:
        rows = path[i * steps:min((i + 1) * steps, len(path) - 1) + 1]
        plans.append(MentalPlan(positions=rows,
                                start_time=start_time + i * steps * step_duration,
                                step_duration=step_duration))
        i += 1
    return plans


def loop_path(duration: float, *, speed: float = 0.48, step_duration: float = 0.05,
              radius: float = 0.6) -> np.ndarray:
    """A circle of ``radius`` (normalized) traced at ``speed`` units/s, sampled per step.

    The default 0.48 units/s (0.144 m/s on the default 60 cm square) is the
    planner's nominal plan speed (DESIGN section 2: ~0.024 units per 50 ms).
    """
    n = int(round(duration / step_duration))
    t = np.arange(n + 1) * step_duration
    omega = speed / radius
    return np.column_stack([radius * np.cos(omega * t), radius * np.sin(omega * t)])
