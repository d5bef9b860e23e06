"""SrnnPlanner: samples a mental plan from the network once per segment."""

from __future__ import annotations

import time

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import Context, DiscreteValues, LeafSystem

from srnn_drake.core.plan import MentalPlan, plan_from_vector, plan_to_vector
from srnn_drake.core.rng import segment_seed
from srnn_drake.core.srnn import Srnn
from srnn_drake.core.task import last_reach
from srnn_drake.core.timing import SegmentClock
from srnn_drake.systems.segment_scheduler import declare_planning_event


class SrnnPlanner(LeafSystem):
    """Plans segment k at ``lead`` before its start (``SegmentClock.plan_time``).

    .. pydrake_system::

        name: SrnnPlanner
        input_ports:
        - tool_position
        - task
        - weights
        - stop_time
        output_ports:
        - mental_plan
        - planning_time

    The plan starts from the actual tool position, aims at the active via
    point (``task`` = [active index, reached, activated at, skipped]), and is due from
    ``k * segment_duration`` on. Segment 0 is planned in the initialization
    event; the others in one periodic event per segment. The plan and the
    bookkeeping are discrete state, and segment k draws from its own child
    of the scenario seed. ``planning_time`` is [plans made, wall
    seconds of the last one, its via point] for the scheduler and the logs.
    ``stop_time`` (the station's latch time, NaN when not stopped) is read
    only with ``planner.start_after_stop: not_ahead``: a stop within the
    executing segment gives the next plan the direction of the step it
    halted (the executing plan's row at the stop minus the tool position).
    The time since a via point was last reached (read from ``task`` at each
    plan) is the stall that ``planner.reopen_after`` grades the veto by.
    """

    def __init__(self, srnn: Srnn, seed: np.random.SeedSequence, clock: SegmentClock,
                 lead: float) -> None:
        super().__init__()
        self._srnn = srnn
        self._seed = seed
        self._clock = clock
        self._lead = float(lead)
        # Coordinates of every position: 2 (the plane) or 3 (a 3-D box).
        self._dim = srnn.grid.dim
        self._tool = self.DeclareVectorInputPort("tool_position", self._dim)
        self._task = self.DeclareVectorInputPort("task", 4)
        # Dense (K, K) array or BandedWeights: both are Python objects here.
        self._weights = self.DeclareAbstractInputPort(
            "weights", AbstractValue.Make(np.zeros((1, 1))))
        self._stop_time = self.DeclareVectorInputPort("stop_time", 1)
        empty = MentalPlan(np.zeros((clock.steps + 1, self._dim)), 0.0, clock.step_duration)
        self._plan = self.DeclareDiscreteState(plan_to_vector(empty))
        self._made = self.DeclareDiscreteState(3)
        # [via points reached, time of the last reach] (task.last_reach), for
        # the stall that planner.reopen_after reads.
        self._progress = self.DeclareDiscreteState(2)
        self.DeclareInitializationDiscreteUpdateEvent(self._Initialize)
        declare_planning_event(self, clock, self._lead, self._Update)
        self.DeclareAbstractOutputPort(
            "mental_plan", lambda: AbstractValue.Make(empty), self._CalcPlan,
            prerequisites_of_calc={self.discrete_state_ticket(self._plan)})
        self.DeclareStateOutputPort("planning_time", self._made)

    def _CalcPlan(self, context: Context, output: AbstractValue) -> None:
        output.set_value(plan_from_vector(context.get_discrete_state(self._plan).get_value(),
                                          self._dim))

    def _Initialize(self, context: Context, discrete_state: DiscreteValues) -> None:
        self._Plan(context, discrete_state, segment=0)

    def _Update(self, context: Context, discrete_state: DiscreteValues) -> None:
        made = int(context.get_discrete_state(self._made).GetAtIndex(0))
        if context.get_time() >= self._clock.plan_time(made, self._lead) - 1e-9:
            self._Plan(context, discrete_state, segment=made)

    def _Plan(self, context: Context, discrete_state: DiscreteValues, segment: int) -> None:
        rng = np.random.default_rng(segment_seed(self._seed, segment))
        task = self._task.Eval(context)
        via = int(task[0])
        seen, last = context.get_discrete_state(self._progress).get_value()
        progress = last_reach(seen, last, task)
        tic = time.perf_counter()
        tool = self._tool.Eval(context)
        plan, _, _ = self._srnn.plan(self._weights.Eval(context), tool, via, rng,
                                     start_time=self._clock.segment_start(segment),
                                     stopped=self._Stopped(context, tool),
                                     stalled_for=context.get_time() - progress[1])
        seconds = time.perf_counter() - tic
        discrete_state.set_value(self._progress, list(progress))
        discrete_state.set_value(self._plan, plan_to_vector(plan))
        discrete_state.set_value(self._made, [float(segment + 1), seconds, float(via)])

    def _Stopped(self, context: Context, tool: np.ndarray) -> np.ndarray | None:
        """The direction of the step a stop halted in the executing segment, or None.

        The executing plan is still this system's state (the next one is
        being made now); a stop latched within it halted its row at the stop.
        """
        if self._srnn.planner.start_after_stop == "same" or not self._stop_time.HasValue(context):
            return None
        executing = plan_from_vector(context.get_discrete_state(self._plan).get_value(),
                                     self._dim)
        # The learner's rule for which row a stop halted (SegmentClock.stop_step).
        k = self._clock.stop_step(float(self._stop_time.Eval(context)[0]),
                                  self._clock.segment_at(executing.start_time))
        return None if k is None else executing.positions[k] - tool
