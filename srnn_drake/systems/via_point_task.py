"""ViaPointTask: the looping via-point sequence as a Drake system."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import Context, DiscreteValues, LeafSystem

from srnn_drake.core.task import TaskState, advance


class ViaPointTask(LeafSystem):
    """Switches to the next via point when the tool comes within the tolerance.

    .. pydrake_system::

        name: ViaPointTask
        input_ports:
        - tool_position
        output_ports:
        - active_via_point
        - active_index
        - reached

    The tool position is checked every ``period`` (the plan step, so that the
    Drake and kinematic backends count via points on the same samples). The
    task state (active index, via points reached) is discrete state, exposed
    through state output ports.
    """

    def __init__(self, via_points: np.ndarray, tolerance: float, period: float) -> None:
        super().__init__()
        self._via = np.asarray(via_points, dtype=float).reshape(-1, 2)
        self._tolerance = float(tolerance)
        self._tool = self.DeclareVectorInputPort("tool_position", 2)
        self._active = self.DeclareDiscreteState(self._via[0])
        self._task = self.DeclareDiscreteState(2)  # [active index, reached]
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._Update)
        self.DeclareForcedDiscreteUpdateEvent(self._Update)
        self.DeclareStateOutputPort("active_via_point", self._active)
        self._task_port = self.DeclareStateOutputPort("task", self._task)

    def _Update(self, context: Context, discrete_state: DiscreteValues) -> None:
        active, reached = context.get_discrete_state(self._task).get_value()
        state, _ = advance(TaskState(int(active), int(reached)),
                           self._tool.Eval(context)[None, :], self._via, self._tolerance)
        discrete_state.set_value(self._task, [state.active, state.reached])
        discrete_state.set_value(self._active, self._via[state.active])
