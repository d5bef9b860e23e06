"""ViaPointTask: the looping via-point sequence as a Drake system."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import Context, DiscreteValues, LeafSystem

from srnn_drake.core.task import TaskState, update_task
from srnn_drake.core.timing import SegmentClock


class ViaPointTask(LeafSystem):
    """Switches to the next via point when the tool comes within the tolerance.

    .. pydrake_system::

        name: ViaPointTask
        input_ports:
        - tool_position
        output_ports:
        - active_via_point
        - task

    The tool position is checked at every plan step (the segment clock's
    grid, so that the Drake and kinematic backends count via points on the
    same samples). A via point active for ``timeout`` seconds without being
    reached is skipped (None or 0: never). The task state [active index,
    reached, activated at, skipped] is discrete state, exposed as ``task``
    (``activated at`` is the time of the last switch); ``active_via_point``
    is the active position.
    """

    def __init__(self, via_points: np.ndarray, tolerance: float, clock: SegmentClock,
                 timeout: float | None = None, loop: tuple[int, int] | None = None) -> None:
        """``loop`` = (first, count): the loop at the start is
        ``via_points[first:first + count]`` (all of them when None);
        ``ReplaceLoop`` switches to another block of ``via_points``. ``via_points`` is
        (N, 2) in the plane or (N, 3) in a 3-D box; ``tool_position`` has as many."""
        super().__init__()
        via = np.asarray(via_points, dtype=float)
        self._via = via.reshape(-1, via.shape[-1] if via.ndim == 2 else 2)
        self._tolerance = float(tolerance)
        self._timeout = timeout
        self._tool = self.DeclareVectorInputPort("tool_position", self._via.shape[1])
        first, count = (0, len(self._via)) if loop is None else loop
        self._active = self.DeclareDiscreteState(self._via[first])
        # [active (index into via_points), reached, activated_at, skipped]
        self._task = self.DeclareDiscreteState([float(first), 0.0, 0.0, 0.0])
        # The loop in force: [first index into via_points, count].
        self._loop = self.DeclareDiscreteState([float(first), float(count)])
        self.DeclarePeriodicDiscreteUpdateEvent(clock.step_duration, 0.0, self._Update)
        self.DeclareForcedDiscreteUpdateEvent(self._Update)
        self.DeclareStateOutputPort("active_via_point", self._active)
        self.DeclareStateOutputPort("task", self._task)

    def ReplaceLoop(self, context: Context, first: int, count: int) -> None:
        """Between ``AdvanceTo`` calls (a timeline): ``via_points[first:first + count]``
        becomes the loop and its first via point the active one, from now on."""
        mine = self.GetMyMutableContextFromRoot(context)
        _, reached, _, skipped = mine.get_discrete_state(self._task).get_value()
        mine.get_mutable_discrete_state(self._loop).set_value([first, count])
        mine.get_mutable_discrete_state(self._task).set_value(
            [first, reached, mine.get_time(), skipped])
        mine.get_mutable_discrete_state(self._active).set_value(self._via[first])

    def _Update(self, context: Context, discrete_state: DiscreteValues) -> None:
        active, reached, activated_at, skipped = context.get_discrete_state(self._task).get_value()
        first, count = (int(v) for v in context.get_discrete_state(self._loop).get_value())
        state = update_task(TaskState(int(active) - first, int(reached), activated_at,
                                      int(skipped)),
                            self._tool.Eval(context)[None, :], self._via[first:first + count],
                            self._tolerance, times=[context.get_time()],
                            timeout=self._timeout).state
        discrete_state.set_value(self._task, [first + state.active, state.reached,
                                              state.activated_at, state.skipped])
        discrete_state.set_value(self._active, self._via[first + state.active])
