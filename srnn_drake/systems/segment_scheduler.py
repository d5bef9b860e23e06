"""SegmentScheduler: segment timing of the online loop (DESIGN §3)."""

from __future__ import annotations

import math

from pydrake.systems.framework import Context, DiscreteValues, LeafSystem

from srnn_drake.core.timing import PlanningTimeEstimator, SegmentClock


class SegmentScheduler(LeafSystem):
    """Owns the segment index and says when to plan the next segment.

    .. pydrake_system::

        name: SegmentScheduler
        input_ports:
        - planning_time
        output_ports:
        - segment_index
        - plan_request
        - lead

    Segment i runs over [i T, (i + 1) T). The next segment is requested at
    t_end - lead, where lead is the running mean + 3 std of the measured
    planning times (``planning_time``: [plans made, wall seconds of the last
    one, ...], from the planner), rounded up to whole ticks plus one tick
    for the planner to see the request, and at least ``min_lead``.
    ``plan_request`` is the index of the segment to plan; ``segment_index``
    (the safety stop's reset) changes at every segment start. All state is
    discrete (the estimator as [count, mean, m2]).
    """

    def __init__(self, clock: SegmentClock, tick: float, min_lead: float) -> None:
        super().__init__()
        self._clock = clock
        self._tick = float(tick)
        self._min_lead = float(min_lead)
        self._planning = self.DeclareVectorInputPort("planning_time", 3)
        self._segment = self.DeclareDiscreteState(1)
        self._request = self.DeclareDiscreteState(1)
        # [plans recorded, lead in use (s)] and the estimator's [count, mean, m2]
        self._book = self.DeclareDiscreteState([0.0, min_lead])
        self._estimate = self.DeclareDiscreteState(3)
        self.DeclarePeriodicDiscreteUpdateEvent(tick, 0.0, self._Update)
        self.DeclareForcedDiscreteUpdateEvent(self._Update)
        self.DeclareStateOutputPort("segment_index", self._segment)
        self.DeclareStateOutputPort("plan_request", self._request)
        self.DeclareStateOutputPort("lead", self._book)

    def lead_from(self, estimator: PlanningTimeEstimator) -> float:
        """The planning lead (s): mean + 3 std in whole ticks, plus one tick."""
        ticks = math.ceil(estimator.lead() / self._tick - 1e-9) + 1
        return max(self._min_lead, ticks * self._tick)

    def _Update(self, context: Context, discrete_state: DiscreteValues) -> None:
        # ``discrete_state`` starts as a copy of the current state: write only
        # the groups that change (each pydrake read or write costs a few us,
        # at 100 Hz).  The lead depends only on the estimator, so it is
        # recomputed only when a new planning time is recorded (or before the
        # first one, when the stored value is still the initial min_lead).
        t = context.get_time()
        made, seconds, _ = self._planning.Eval(context)
        recorded, lead = context.get_discrete_state(self._book).get_value()
        if made > recorded or recorded == 0:
            estimator = PlanningTimeEstimator.from_moments(
                *context.get_discrete_state(self._estimate).get_value())
            if made > recorded:
                estimator.record(float(seconds))
                discrete_state.set_value(self._estimate, estimator.moments())
            lead = self.lead_from(estimator)
            discrete_state.set_value(self._book, [max(made, recorded), lead])
        segment = self._clock.segment_at(t)
        old_segment = context.get_discrete_state(self._segment).GetAtIndex(0)
        old_request = context.get_discrete_state(self._request).GetAtIndex(0)
        request = int(old_request)
        if t >= self._clock.segment_start(segment + 1) - lead - 1e-9:
            request = max(request, segment + 1)
        if segment != old_segment:
            discrete_state.set_value(self._segment, [float(segment)])
        if request != old_request:
            discrete_state.set_value(self._request, [float(request)])
