"""ReplayDrawer: the loop's plans, path, stops, active via point and learned map in Meshcat."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import Context, LeafSystem

from srnn_drake.core.plan import MentalPlan
from srnn_drake.core.weights import incoming_mean_change
from srnn_drake.station.replay import ReplayFrame, ReplayScene


class ReplayDrawer(LeafSystem):
    """Feeds a ``ReplayScene`` from the Diagram at ``period`` (a few hertz).

    Inputs: ``mental_plan``, ``tool_position`` and ``contact_point`` (normalized; 2 in
    the plane, 3 in a 3-D box: the scene's ``dim``),
    ``stop_time`` (NaN before the first stop), and optionally ``task`` (the
    ViaPointTask's [active, ...]) and ``weights`` (the learner's weights; the
    map shows their incoming change from ``prior``).  Unconnected optional
    inputs are simply not drawn.  The drawing goes through Meshcat with the
    context time, so it lands in a recording when one runs and in the browser
    otherwise.
    """

    def __init__(self, scene: ReplayScene, *, prior=None, period: float = 0.2) -> None:
        super().__init__()
        self._scene = scene
        self._prior = prior
        self._plan = self.DeclareAbstractInputPort(
            "mental_plan", AbstractValue.Make(MentalPlan(np.zeros((2, 2)))))
        self._tool = self.DeclareVectorInputPort("tool_position", scene.dim)
        self._contact = self.DeclareVectorInputPort("contact_point", scene.dim)
        self._stop_time = self.DeclareVectorInputPort("stop_time", 1)
        self._task = self.DeclareVectorInputPort("task", 4)
        self._weights = self.DeclareAbstractInputPort(
            "weights", AbstractValue.Make(np.zeros((1, 1))))
        self.DeclareInitializationPublishEvent(self._Start)
        self.DeclarePeriodicPublishEvent(period, 0.0, self._Draw)
        # A cache of the last map drawn (not state: the drawing is a side effect).
        self._drawn_weights = self._drawn_change = None
        self._learned = -1  # weight replacements seen, less the first (the prior)

    def _Start(self, context: Context) -> None:
        self._scene.Start(context.get_time())

    def _Draw(self, context: Context) -> None:
        stop_time = float(self._stop_time.Eval(context)[0])
        contact = self._contact.Eval(context)
        frame = ReplayFrame(
            time=context.get_time(), tool=self._tool.Eval(context).copy(),
            stop_time=stop_time if np.isfinite(stop_time) else None,
            stop_point=contact.copy() if np.all(np.isfinite(contact)) else None)
        if self._plan.HasValue(context):
            frame.plan = self._plan.Eval(context).positions
        if self._task.HasValue(context):
            frame.active_via = int(self._task.Eval(context)[0])
        if self._weights.HasValue(context) and self._prior is not None:
            weights = self._weights.Eval(context)
            if weights is not self._drawn_weights:  # the learner replaces them when it learns
                self._drawn_weights = weights
                self._drawn_change = incoming_mean_change(weights, self._prior)
                self._learned += 1
            frame.incoming_change = self._drawn_change
            frame.learning_segments = self._learned
        self._scene.Update(frame)
