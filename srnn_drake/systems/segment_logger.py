"""SegmentLogger: the Diagram's own record of every executed segment."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

from pydrake.common.value import AbstractValue
from pydrake.systems.framework import Context, EventStatus, LeafSystem, State

from srnn_drake.core.experience import Experience
from srnn_drake.core.timing import SegmentClock


@dataclass(frozen=True)
class LoggedSegment:
    """One finished segment: the recorder's experience plus what the loop knew of it."""

    experience: Experience
    active_via: int          # via point the plan aimed at
    plan_seconds: float      # wall time of the plan
    reached_rows: tuple[int, ...] = ()
    skipped_rows: tuple[int, ...] = ()
    lead: float = 0.0        # lead the measured planning times called for then (s)


@dataclass(frozen=True)
class _Pending:
    """A segment not logged yet: running, or finished and waiting for its experience."""

    segment: int
    active_via: int
    plan_seconds: float
    reached_rows: tuple[int, ...] = ()
    skipped_rows: tuple[int, ...] = ()

    def logged(self, experience: Experience, lead: float) -> LoggedSegment:
        return LoggedSegment(experience, self.active_via, self.plan_seconds,
                             self.reached_rows, self.skipped_rows, lead)


@dataclass(frozen=True)
class SegmentLog:
    """The logger's whole state: immutable, so Drake's state copies share it.

    Drake copies abstract state (``copy.deepcopy``) before each unrestricted
    update; a log that grows by one segment per event would make that
    quadratic. Nothing in it is ever mutated, so the copy is the object.
    """

    segments: tuple[LoggedSegment, ...] = ()
    running: _Pending | None = None
    finished: _Pending | None = None
    switches: tuple[int, int] = (0, 0)  # task's [reached, skipped] counts seen so far

    def __deepcopy__(self, memo: dict) -> "SegmentLog":
        return self


class SegmentLogger(LeafSystem):
    """Appends each finished segment to its abstract state, at the plan-step rate.

    .. pydrake_system::

        name: SegmentLogger
        input_ports:
        - experience
        - planning_time
        - task
        - lead
        output_ports:
        - log

    One periodic unrestricted event on the segment clock's step grid (the
    grid ``ViaPointTask`` samples on, so at each step it sees the task
    after the previous sample): a via point reached or skipped is assigned
    to the row of its switch time (``task`` = [active, reached, activated
    at, skipped]); at a segment start the running segment takes the plan's
    via point and wall time from ``planning_time`` ([plans made, seconds,
    via]); the finished segment is logged once the recorder's
    ``experience`` (the learner's, or the A* planner's) shows it, one step
    later, with the lead the planning times then called for (``lead`` =
    [plans, lead in use, mean + 3 std], the scheduler's). ``log`` is the
    :class:`SegmentLog`; :meth:`Segments` adds the last segment, whose
    experience appears at the very end.
    """

    def __init__(self, clock: SegmentClock) -> None:
        super().__init__()
        self._clock = clock
        self._experience = self.DeclareAbstractInputPort(
            "experience", AbstractValue.Make(Experience()))
        self._planning = self.DeclareVectorInputPort("planning_time", 3)
        self._task = self.DeclareVectorInputPort("task", 4)
        self._lead = self.DeclareVectorInputPort("lead", 3)
        self._log = self.DeclareAbstractState(AbstractValue.Make(SegmentLog()))
        self.DeclarePeriodicUnrestrictedUpdateEvent(clock.step_duration, 0.0, self._Step)
        self.DeclareForcedUnrestrictedUpdateEvent(self._Step)
        self.DeclareStateOutputPort("log", self._log)
        self._watcher: Callable[[int], bool] | None = None

    def set_watcher(self, watcher: Callable[[int], bool] | None) -> None:
        """``watcher(segments logged so far)`` is called at every plan step; True ends the
        simulation there.

        The driver's hook for progress reports and for stopping on a signal:
        at the plan-step rate, not at every plant step as a Simulator monitor
        would be (one Python call per millisecond cost ~5 % of the loop).
        """
        self._watcher = watcher

    def Segments(self, context: Context) -> list[LoggedSegment]:
        """Every finished segment in ``context``, the one whose experience is newest included.

        A switch the task made at the final sample (after the logger's last
        event) counts in the last segment, as its row ``steps``.
        """
        log = self._Switches(context, context.get_abstract_state(self._log).get_value(),
                             end_of_run=True)
        segments = list(log.segments)
        experience = self._experience.Eval(context)
        if log.finished is not None and experience.segment == log.finished.segment:
            segments.append(log.finished.logged(experience, float(self._lead.Eval(context)[2])))
        return segments

    def _Step(self, context: Context, state: State) -> EventStatus:
        old = context.get_abstract_state(self._log).get_value()
        log = self._Switches(context, old)
        step = self._clock.step_at(context.get_time())
        if step % self._clock.steps == 0:
            _, seconds, via = self._planning.Eval(context)
            log = dataclasses.replace(log, finished=log.running, running=_Pending(
                step // self._clock.steps, int(via), float(seconds)))
        experience = self._experience.Eval(context)
        if log.finished is not None and experience.segment == log.finished.segment:
            entry = log.finished.logged(experience, float(self._lead.Eval(context)[2]))
            log = dataclasses.replace(log, segments=log.segments + (entry,), finished=None)
        if log is not old:
            state.get_mutable_abstract_state(self._log).set_value(log)
        # The driver's watcher, in the same event (the update above still applies).
        if self._watcher is not None and self._watcher(len(log.segments)):
            return EventStatus.ReachedTermination(self, "stopped by the watcher")
        return EventStatus.DidNothing() if log is old else EventStatus.Succeeded()

    def _Switches(self, context: Context, log: SegmentLog, end_of_run: bool = False
                  ) -> SegmentLog:
        """``log`` with the task's newest switch (if any) in its segment's rows."""
        _, reached, activated_at, skipped = self._task.Eval(context)
        counts = (int(reached), int(skipped))
        if counts == log.switches:
            return log
        step = self._clock.step_at(activated_at)
        segment, row = divmod(step, self._clock.steps)
        target = "running"
        if log.finished is not None and (segment == log.finished.segment or (
                end_of_run and row == 0 and segment == log.finished.segment + 1)):
            target = "finished"
            row = step - log.finished.segment * self._clock.steps
        pending = getattr(log, target)
        if pending is None:
            return dataclasses.replace(log, switches=counts)
        field = "reached_rows" if counts[0] > log.switches[0] else "skipped_rows"
        pending = dataclasses.replace(pending, **{field: getattr(pending, field) + (row,)})
        return dataclasses.replace(log, switches=counts, **{target: pending})
