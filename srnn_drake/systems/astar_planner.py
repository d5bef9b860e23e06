"""AstarPlanner: the classical baseline in place of SrnnPlanner and SrnnLearner."""

from __future__ import annotations

import math
import time

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import Context, DiscreteValues, LeafSystem

from srnn_drake.core.astar import OccupancyGrid
from srnn_drake.core.plan import MentalPlan
from srnn_drake.core.task import last_reach
from srnn_drake.core.timing import SegmentClock
from srnn_drake.core.experience import Experience
from srnn_drake.core.plan import plan_from_vector, plan_to_vector
from srnn_drake.systems.segment_scheduler import declare_planning_event


class AstarPlanner(LeafSystem):
    """Plans segment k by A* on an occupancy grid that learns from safety stops.

    .. pydrake_system::

        name: AstarPlanner
        input_ports:
        - tool_position
        - task
        - stop_time
        output_ports:
        - mental_plan
        - planning_time
        - occupancy
        - experience

    ``tool_position``, ``task``, ``mental_plan`` and ``planning_time`` are
    those of :class:`SrnnPlanner`: segment k is planned ``lead`` before its
    start, from the actual tool position to the active via point, due from
    ``k * segment_duration`` (segment 0 in the initialization event). There
    are no weights: at every plan step, and before each plan, a new safety
    stop (``stop_time``, the station's latch time, NaN when not stopped) is
    marked in the occupancy grid at the tool position, moving along the
    executing plan's step at the stop, so the next plan already avoids it
    (docs/baseline.md).

    With ``astar.clear_after`` > 0 the marks are cleared at a segment end once
    no via point has been reached (``task``) for that long, and again after
    each further such period (``OccupancyGrid.clear_if_stalled``, as on the
    kinematic backend). The grid starts as ``start`` (empty, or one a
    previous run saved; the builder reads the file). ``occupancy`` is its depth per cell (n * n, or
    n * n * layers in a 3-D box; 0 = free). With no learner in the Diagram, this system also samples the
    executed rows as the learner would: one update per plan step (the segment
    clock's grid) records the tool position and, at a boundary, first closes
    the ending segment onto ``experience`` (an :class:`Experience` with zero
    dissonance and no weight change; the loop computes the dissonance for
    the logs).

    Everything is discrete state: the plan, the grid, the contacts (at most
    ``max_contacts`` kept, one per segment is the most a latch allows), the
    sampled rows and the finished segment.
    """

    _LATCH_DELAY = 0.001

    def __init__(self, start: OccupancyGrid, via_points: np.ndarray, clock: SegmentClock,
                 lead: float, max_contacts: int, workspace_depth: float = 0.0) -> None:
        """``workspace_depth``: the 3-D box's depth (normalized units), that of ``start``;
        0: the plane."""
        super().__init__()
        self._params = start.params
        self._tool_radius = start.tool_radius
        self._workspace_depth = float(workspace_depth)
        # Coordinates of every position: 2 (the plane) or 3 (a 3-D box).
        d = self._dim = 3 if workspace_depth > 0 else 2
        self._via_points = np.asarray(via_points, dtype=float).reshape(-1, d)
        self._clock = clock
        self._steps, self._dt = clock.steps, clock.step_duration
        self._max_contacts = int(max_contacts)
        self._lead = float(lead)
        self._tool = self.DeclareVectorInputPort("tool_position", d)
        self._task = self.DeclareVectorInputPort("task", 4)
        self._stop_time = self.DeclareVectorInputPort("stop_time", 1)
        empty = MentalPlan(np.zeros((self._steps + 1, d)), 0.0, self._dt)
        self._plan = self.DeclareDiscreteState(plan_to_vector(empty))
        self._made = self.DeclareDiscreteState(3)
        self._depth = self.DeclareDiscreteState(start.depth)
        # [stop time last marked (NaN: none), contacts marked in this run, plans
        # through blocked cells (no free route found)]
        self._marked = self.DeclareDiscreteState([np.nan, 0.0, 0.0])
        # [via points reached so far, time of the last one (s), clears in this stall]
        self._progress = self.DeclareDiscreteState([0.0, 0.0, 0.0])
        # The touched points marked in this run; those of the initial grid are kept here.
        self._initial_contacts = [c.copy() for c in start.contacts]
        self._contacts = self.DeclareDiscreteState(np.full(d * self._max_contacts, np.nan))
        # The executing plan (latched just after its segment starts) and its rows.
        self._current = self.DeclareDiscreteState(plan_to_vector(empty))
        self._rows = self.DeclareDiscreteState(np.zeros(d * (self._steps + 1)))
        # The finished segment: [segment, stop step (-1: none), stop time, plan..., rows...]
        self._finished = self.DeclareDiscreteState(np.concatenate(
            [[-1.0, -1.0, np.nan], plan_to_vector(empty), np.zeros(d * (self._steps + 1))]))
        self.DeclareInitializationDiscreteUpdateEvent(self._Initialize)
        declare_planning_event(self, clock, self._lead, self._Update)
        self.DeclarePeriodicDiscreteUpdateEvent(clock.step_duration, 0.0, self._Step)
        self.DeclarePeriodicDiscreteUpdateEvent(clock.segment_duration, self._LATCH_DELAY,
                                                self._Latch)
        self.DeclareAbstractOutputPort(
            "mental_plan", lambda: AbstractValue.Make(empty), self._CalcPlan,
            prerequisites_of_calc={self.discrete_state_ticket(self._plan)})
        self.DeclareStateOutputPort("planning_time", self._made)
        self.DeclareStateOutputPort("occupancy", self._depth)
        self.DeclareAbstractOutputPort(
            "experience", lambda: AbstractValue.Make(Experience()), self._CalcExperience,
            prerequisites_of_calc={self.discrete_state_ticket(self._finished)})

    def BlockedPlans(self, context: Context) -> int:
        """Plans so far that found no free route (they cross blocked cells)."""
        return int(context.get_discrete_state(self._marked).GetAtIndex(2))

    def ContactsMarked(self, context: Context) -> int:
        """Safety stops marked in this run (the initial grid's not counted)."""
        return int(context.get_discrete_state(self._marked).GetAtIndex(1))

    def Grid(self, context: Context) -> OccupancyGrid:
        """The occupancy grid held in ``context``, with its marked contacts."""
        grid = self._GridFrom(context.get_discrete_state(self._depth).get_value())
        count = min(int(context.get_discrete_state(self._marked).GetAtIndex(1)),
                    self._max_contacts)
        contacts = context.get_discrete_state(self._contacts).get_value()
        d = self._dim
        grid.contacts = self._initial_contacts + [contacts[d * i:d * i + d].copy()
                                                  for i in range(count)]
        return grid

    def _GridFrom(self, depth: np.ndarray) -> OccupancyGrid:
        """A grid of this planner's parameters with the cells' ``depth``."""
        return OccupancyGrid(self._params, self._tool_radius, depth, self._workspace_depth)

    def _CalcPlan(self, context: Context, output: AbstractValue) -> None:
        output.set_value(plan_from_vector(context.get_discrete_state(self._plan).get_value(),
                                          self._dim))

    def _CalcExperience(self, context: Context, output: AbstractValue) -> None:
        vector = context.get_discrete_state(self._finished).get_value()
        segment, stop_step, stop_time = int(vector[0]), int(vector[1]), float(vector[2])
        size = 2 + self._dim * (self._steps + 1)
        plan = plan_from_vector(vector[3:3 + size], self._dim)
        output.set_value(Experience(
            segment=segment, plan=plan.positions,
            executed=vector[3 + size:].reshape(-1, self._dim).copy(),
            alpha=np.zeros(self._steps), stop_step=None if stop_step < 0 else stop_step,
            stop_time=None if stop_step < 0 else stop_time))

    def _Initialize(self, context: Context, discrete_state: DiscreteValues) -> None:
        grid = self._GridFrom(context.get_discrete_state(self._depth).get_value())
        self._Plan(context, discrete_state, grid, 0)

    def _Update(self, context: Context, discrete_state: DiscreteValues) -> None:
        """Plans the next segment when it is due (after marking a new stop)."""
        grid = self._MarkStop(context, discrete_state)
        made = int(context.get_discrete_state(self._made).GetAtIndex(0))
        if context.get_time() >= self._clock.plan_time(made, self._lead) - 1e-9:
            if grid is None:
                grid = self._GridFrom(context.get_discrete_state(self._depth).get_value())
            self._Plan(context, discrete_state, grid, made)

    def _MarkStop(self, context: Context, discrete_state: DiscreteValues
                  ) -> OccupancyGrid | None:
        """Marks a safety stop not marked yet; returns the grid with it (None: no new stop).

        Computed from ``context`` alone, so the plan-step and the planning
        event may both mark the same stop at one time and write the same.
        """
        stop = float(self._stop_time.Eval(context)[0])
        last, count, _ = context.get_discrete_state(self._marked).get_value()
        if math.isnan(stop) or (not math.isnan(last) and stop == last):
            return None
        blocked_plans = discrete_state.get_value(self._marked)[2]  # a plan's count kept
        grid = self.Grid(context)
        touched = grid.mark_contact(self._tool.Eval(context), self._DirectionAt(context, stop))
        discrete_state.set_value(self._depth, grid.depth)
        discrete_state.set_value(self._marked, [stop, count + 1, blocked_plans])
        if count < self._max_contacts:
            contacts = context.get_discrete_state(self._contacts).get_value().copy()
            d = self._dim
            contacts[d * int(count):d * int(count) + d] = touched
            discrete_state.set_value(self._contacts, contacts)
        return grid

    def _DirectionAt(self, context: Context, stop: float) -> np.ndarray:
        """The executing plan's step at time ``stop`` (zero before the plan began)."""
        plan = plan_from_vector(context.get_discrete_state(self._current).get_value(),
                                self._dim)
        if stop < plan.start_time:
            return np.zeros(self._dim)
        k = min(self._steps, max(1, math.ceil((stop - plan.start_time) / self._dt - 1e-9)))
        return plan.positions[k] - plan.positions[k - 1]

    def _Plan(self, context: Context, discrete_state: DiscreteValues, grid: OccupancyGrid,
              segment: int) -> None:
        via = int(self._task.Eval(context)[0])
        tic = time.perf_counter()
        plan, path = grid.plan(self._tool.Eval(context), self._via_points[via], self._steps,
                               self._dt, start_time=self._clock.segment_start(segment))
        seconds = time.perf_counter() - tic
        if path.blocked:  # after any contact marked in this event
            marked = discrete_state.get_value(self._marked).copy()
            marked[2] += 1.0
            discrete_state.set_value(self._marked, marked)
        discrete_state.set_value(self._plan, plan_to_vector(plan))
        discrete_state.set_value(self._made, [float(segment + 1), seconds, float(via)])

    def _Step(self, context: Context, discrete_state: DiscreteValues) -> None:
        """Record the tool at this plan step; at a boundary, first close the ending segment."""
        self._MarkStop(context, discrete_state)
        segment, row = divmod(self._clock.step_at(context.get_time()), self._steps)
        tool = self._tool.Eval(context)
        rows = context.get_discrete_state(self._rows).get_value().copy()
        if self._params.clear_after > 0:
            self._ClearIfStalled(context, discrete_state, at_segment_end=row == 0 and segment > 0)
        if row == 0 and segment > 0:
            rows[-self._dim:] = tool  # row T, also row 0 of the next segment
            stop = float(self._stop_time.Eval(context)[0])
            stop_step = self._clock.stop_step(stop, segment - 1)
            discrete_state.set_value(self._finished, np.concatenate(
                [[float(segment - 1), -1.0 if stop_step is None else float(stop_step),
                  np.nan if stop_step is None else stop],
                 context.get_discrete_state(self._current).get_value(), rows]))
        rows[self._dim * row:self._dim * (row + 1)] = tool
        discrete_state.set_value(self._rows, rows)

    def _ClearIfStalled(self, context: Context, discrete_state: DiscreteValues,
                        at_segment_end: bool) -> None:
        """Tracks the task's progress; at a segment end clears the marks of a long stall."""
        reached_seen, reached_at, clears = context.get_discrete_state(self._progress).value()
        reached_seen, reached_at = last_reach(reached_seen, reached_at, self._task.Eval(context))
        if at_segment_end:
            grid = self._GridFrom(discrete_state.get_value(self._depth).copy())
            grid.stall_clears = int(clears)
            if grid.clear_if_stalled(context.get_time() - reached_at):
                discrete_state.set_value(self._depth, grid.depth)
            clears = grid.stall_clears
        discrete_state.set_value(self._progress, [reached_seen, reached_at, clears])

    def _Latch(self, context: Context, discrete_state: DiscreteValues) -> None:
        discrete_state.set_value(self._current, context.get_discrete_state(self._plan).get_value())
