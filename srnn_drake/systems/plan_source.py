"""PlanSchedule: a fixed list of mental plans, released at given times.

A stand-in for the SRNN planner in tests, benchmarks and examples: the output
is a pure function of time (plan k from its release time on), and
``segment_index`` counts the released plans, for ContactSafetyStop's reset.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import Context, LeafSystem, State

from srnn_drake.core.plan import MentalPlan


class PlanSchedule(LeafSystem):
    """Outputs plan k of ``plans`` from ``plans[k].start_time - lead`` on.

    .. pydrake_system::

        name: PlanSchedule
        output_ports:
        - mental_plan
        - segment_index

    The current plan and its index are state, switched by an event at each
    release time (periodic when the releases are evenly spaced, else polled
    every ``poll_period``), and exposed through state output ports, so
    evaluating them runs no Python.
    """

    def __init__(self, plans: Sequence[MentalPlan], *, lead: float = 0.01,
                 poll_period: float = 0.01) -> None:
        super().__init__()
        if not plans:
            raise ValueError("PlanSchedule needs at least one plan")
        self._plans = list(plans)
        self._release = np.array([p.start_time - lead for p in self._plans])
        self._plan = self.DeclareAbstractState(AbstractValue.Make(self._plans[0]))
        self._index = self.DeclareDiscreteState(1)
        gaps = np.diff(self._release)
        if len(gaps) and np.allclose(gaps, gaps[0]) and gaps[0] > 0:
            self.DeclarePeriodicUnrestrictedUpdateEvent(
                float(gaps[0]), float(max(self._release[1], 0.0)), self._Switch)
        else:
            self.DeclarePeriodicUnrestrictedUpdateEvent(poll_period, 0.0, self._Switch)
        self.DeclareInitializationUnrestrictedUpdateEvent(self._Switch)
        self.DeclareStateOutputPort("mental_plan", self._plan)
        self.DeclareStateOutputPort("segment_index", self._index)

    def _Index(self, t: float) -> int:
        # Tolerate round-off in event times.
        return max(int(np.searchsorted(self._release, t + 1e-9, side="right")) - 1, 0)

    def _Switch(self, context: Context, state: State) -> None:
        k = self._Index(context.get_time())
        if k != int(context.get_discrete_state(self._index).GetAtIndex(0)) or \
                context.get_time() == 0.0:
            state.get_mutable_abstract_state(self._plan).set_value(self._plans[k])
            state.get_mutable_discrete_state(self._index).set_value([float(k)])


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
    planner's nominal plan speed (~0.024 units per 50 ms plan step).
    """
    n = int(round(duration / step_duration))
    t = np.arange(n + 1) * step_duration
    omega = speed / radius
    return np.column_stack([radius * np.cos(omega * t), radius * np.sin(omega * t)])
