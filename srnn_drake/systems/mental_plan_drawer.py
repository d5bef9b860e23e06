"""MentalPlanDrawer: each new mental plan drawn into Meshcat, as it was executed."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import Meshcat, Rgba
from pydrake.systems.framework import Context, LeafSystem

from srnn_drake.core.plan import MentalPlan
from srnn_drake.core.workspace import Workspace


class MentalPlanDrawer(LeafSystem):
    """Draws each new mental plan (and the workspace square) into Meshcat.

    A publish event at ``period`` checks the plan input; a new plan becomes a
    line under ``/plans/<k>``.  While recording, only the current plan is
    visible at each frame, so the replay shows plans as they were executed.
    Like Drake's MeshcatVisualizer it keeps its drawing bookkeeping (which
    plans were drawn) on the System: a visualization side effect, not
    simulation state.  Use one drawer per simulation.
    """

    def __init__(self, meshcat: Meshcat, workspace: Workspace, *,
                 period: float = 0.01, offset: float = -0.002) -> None:
        super().__init__()
        self._meshcat = meshcat
        self._workspace = workspace
        # Draw slightly in front of the plane (towards the robot) so the
        # lines are not hidden inside the obstacles.
        self._shift = offset * workspace.normal
        self._plan = self.DeclareAbstractInputPort(
            "mental_plan", AbstractValue.Make(MentalPlan(np.zeros((2, 2)))))
        self._recording = None
        self._keys: list[tuple] = []
        self.DeclarePeriodicPublishEvent(period, 0.0, self._Publish)

    def set_recording(self, animation) -> None:
        """Frames of plan visibility go into this MeshcatAnimation."""
        self._recording = animation

    def _Publish(self, context: Context) -> None:
        if not self._plan.HasValue(context):
            return
        plan = self._plan.Eval(context)
        key = (plan.start_time, plan.positions.tobytes())
        if self._keys and self._keys[-1] == key:
            return
        k = len(self._keys)
        self._keys.append(key)
        pts = (self._workspace.to_world(plan.positions) + self._shift).T
        path = f"/plans/{k}"
        self._meshcat.SetLine(path, pts, 3.0, Rgba(0.1, 0.4, 0.9, 1.0))
        if self._recording is not None:
            frame = self._recording.frame(context.get_time())
            for j in range(k):
                self._recording.SetProperty(frame, f"/plans/{j}", "visible", False)
            self._recording.SetProperty(frame, path, "visible", True)
            self._recording.SetProperty(0, path, "visible", False)
