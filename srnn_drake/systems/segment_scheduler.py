"""SegmentScheduler: segment timing of the online loop (each segment planned a lead ahead)."""

from __future__ import annotations

from pydrake.systems.framework import Context, DiscreteValues, LeafSystem

from srnn_drake.core.timing import PlanningTimeEstimator, SegmentClock


class SegmentScheduler(LeafSystem):
    """Owns the segment index and the planning lead; keeps the planning-time statistics.

    .. pydrake_system::

        name: SegmentScheduler
        input_ports:
        - planning_time
        output_ports:
        - segment_index
        - lead

    Segment i runs over [i T, (i + 1) T); ``segment_index`` (the safety
    stop's reset) changes at every segment start, in one periodic event per
    segment. The planners make plan i + 1 at (i + 1) T - ``lead`` of
    simulated time (``SegmentClock.plan_time``): planning runs inside a Drake event,
    so simulated time stands still while it runs, and a lead taken from
    measured wall times would only make a run depend on the machine's load.
    The measured times (``planning_time``: [plans made, wall seconds of the
    last one, via]) are recorded at each segment start; ``lead`` is [plans
    recorded, lead in use (s), mean + 3 std of the recorded times (s): the
    lead a real-time arm would need: plan as late as that allows]. All state is
    discrete (the estimator as [count, mean, m2]).
    """

    def __init__(self, clock: SegmentClock, lead: float) -> None:
        super().__init__()
        self._clock = clock
        self._lead = float(lead)
        self._planning = self.DeclareVectorInputPort("planning_time", 3)
        self._segment = self.DeclareDiscreteState(1)
        self._book = self.DeclareDiscreteState([0.0, self._lead, 0.0])
        self._estimate = self.DeclareDiscreteState(3)
        self.DeclarePeriodicDiscreteUpdateEvent(clock.segment_duration, 0.0, self._Update)
        self.DeclareForcedDiscreteUpdateEvent(self._Update)
        self.DeclareStateOutputPort("segment_index", self._segment)
        self.DeclareStateOutputPort("lead", self._book)

    def _Update(self, context: Context, discrete_state: DiscreteValues) -> None:
        made, seconds, _ = self._planning.Eval(context)
        recorded = context.get_discrete_state(self._book).GetAtIndex(0)
        if made > recorded:
            estimator = PlanningTimeEstimator.from_moments(
                *context.get_discrete_state(self._estimate).get_value())
            estimator.record(float(seconds))
            discrete_state.set_value(self._estimate, estimator.moments())
            discrete_state.set_value(self._book, [made, self._lead, estimator.lead()])
        discrete_state.set_value(self._segment, [float(self._clock.segment_at(context.get_time()))])


def declare_planning_event(system: LeafSystem, clock: SegmentClock, lead: float,
                           handler) -> None:
    """The planners' timing: ``handler`` once per segment at ``clock.plan_time``, and on
    a forced update (a handler plans only what is due, so a repeat does nothing)."""
    offset = clock.segment_duration - lead
    system.DeclarePeriodicDiscreteUpdateEvent(clock.segment_duration, offset, handler)
    system.DeclareForcedDiscreteUpdateEvent(handler)
