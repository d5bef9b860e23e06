"""The online loop on the kinematic stand-in robot.

Per segment: execute the current plan; update the via-point task from the
executed positions; plan the next segment from where the tool is (before
learning, as in the Drake loop, where the next segment is planned while the
current one ends); learn from the finished segment.

``scenario.method`` selects the planner: the spiking network ("srnn"), or the
classical A* baseline ("astar", docs/baseline.md), which marks the contact of
a stopped segment in its occupancy grid before it plans the next one.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from srnn_drake.core.astar import OccupancyGrid, initial_grid
from srnn_drake.core.learning import dissonance
from srnn_drake.core.lifelong import StopMemory, relax_while_stalled
from srnn_drake.core.metrics import SegmentRecord, summarize, weight_change_near_obstacles
from srnn_drake.core.plan import MentalPlan
from srnn_drake.core.task import TaskState, TaskUpdate, update_task
from srnn_drake.core.timeline import restart_loop
from srnn_drake.core.weights import incoming_mean_change
from srnn_drake.core.timing import PlanningTimeEstimator
from srnn_drake.backends.point_tool import Execution, execute
from srnn_drake.backends.network_setup import make_network, make_rngs
from srnn_drake.backends.result import Interruption, RunResult
from srnn_drake.scenario import Scenario


class SrnnMethod:
    """The spiking network: plans by sampling, learns after the next plan is made."""

    def __init__(self, scenario: Scenario, rngs: dict[str, np.random.Generator]) -> None:
        self.srnn, self.weights, saved_stops = make_network(scenario)
        self.initial_weights = self.weights.copy()
        self.prior = self.srnn.relaxation_prior()
        self._rngs = rngs
        # The stop memory continues the saved model's.
        self.stops = StopMemory(list(saved_stops), self.srnn.grid.dim)
        # The direction of the step the safety stop halted in the last segment
        # (None: it ended without a stop), for ``planner.start_after_stop``.
        self._stopped: np.ndarray | None = None
        # Seconds without a reached via point at the end of the last segment.
        self._stalled_for = 0.0

    def plan(self, position: np.ndarray, via: int, start_time: float) -> MentalPlan:
        plan, _, _ = self.srnn.plan(self.weights, position, via, self._rngs["planner"],
                                    start_time, self._stopped, self._stalled_for)
        return plan

    def observe(self, plan: MentalPlan, execution: Execution, stalled_for: float) -> None:
        """Keeps the stopped step's direction for the next plan (the network
        learns from a segment only after the next plan)."""
        k = execution.stop_step
        self._stalled_for = stalled_for
        self._stopped = (None if k is None
                         else plan.positions[k] - execution.executed[k - 1])

    def learn(self, plan: MentalPlan, execution: Execution, stalled_for: float,
              via: int) -> tuple[np.ndarray, int, float]:
        """The CD update, then any forgetting; returns (alpha, nnz, sum) of the CD change.

        Args:
            stalled_for: seconds since a via point was last reached.
            via: the active via point after the segment.
        """
        result = self.srnn.learn(plan.positions, execution.executed, self._rngs["learner"],
                                 execution.stop_step, self.stops.as_array())
        result.change.apply(self.weights)
        learner, grid = self.srnn.learner, self.srnn.grid
        if execution.stop_step is not None:
            self.stops.add(execution.executed[execution.stop_step])
        if self.prior is not None:
            self.weights = relax_while_stalled(self.weights, self.prior, grid, learner,
                                               self.stops.as_array(), stalled_for,
                                               self.srnn.via_points[via])
        return result.alpha, result.change.nnz, float(result.change.delta.sum())


class AstarMethod:
    """The baseline: A* on an occupancy grid that blocks cells around each contact."""

    def __init__(self, scenario: Scenario) -> None:
        self.grid = initial_grid(scenario.astar, scenario.tool_radius, scenario.depth)
        # Indexed like the network's context neurons: every loop of the timeline.
        self._via_points = scenario.timeline().all_via_points
        self._steps = scenario.planner.steps
        self._step = scenario.planner.step_duration
        self._learner = scenario.learner
        # Plans that found no free route and cross blocked cells; contacts marked.
        self.blocked_plans = 0
        self.contacts_marked = 0
        self.clears = 0

    def plan(self, position: np.ndarray, via: int, start_time: float) -> MentalPlan:
        plan, path = self.grid.plan(position, self._via_points[via], self._steps, self._step,
                                    start_time)
        self.blocked_plans += int(path.blocked)
        return plan

    def observe(self, plan: MentalPlan, execution: Execution, stalled_for: float) -> None:
        """Marks the contact of a stopped segment, moving along the attempted step.

        With ``astar.clear_after`` the marks are cleared first once no via
        point has been reached for that long (once per such stall).
        """
        if self.grid.clear_if_stalled(stalled_for):
            self.clears += 1
        k = execution.stop_step
        if k is not None:
            self.contacts_marked += 1
            self.grid.mark_contact(execution.executed[k],
                                   plan.positions[k] - execution.executed[k - 1])

    def learn(self, plan: MentalPlan, execution: Execution, stalled_for: float,
              via: int) -> tuple[np.ndarray, int, float]:
        """No weights: the dissonance alone, logged by the same definition as the SRNN's."""
        return dissonance(plan.positions, execution.executed, self._learner), 0, 0.0


def run_kinematic(scenario: Scenario,
                  progress: Callable[[int, int], None] | None = None,
                  on_segment: Callable[[SegmentRecord, object], bool] | None = None,
                  on_interrupt: Callable[[], None] | None = None) -> RunResult:
    """Run the online loop for ``scenario.simulation_duration`` seconds.

    ``on_segment(record, method)``, when given, gets each segment's record in
    place of the result (whose records and summary then cover no segment: a
    long soak keeps nothing) and ends the run early by returning True.
    Ctrl-C or SIGTERM end the run after the running segment (the summary then
    says ``"complete": false``); ``on_interrupt`` is called at the first one.
    """
    scenario.validate()
    scenario.check_backend("kinematic")
    rngs = make_rngs(scenario.random_seed)
    method = AstarMethod(scenario) if scenario.method == "astar" else SrnnMethod(scenario, rngs)
    timeline = scenario.timeline()
    phase = timeline.phases[0]
    # The mean incoming-weight change at the end of each phase but the last.
    phase_changes = []
    step = scenario.planner.step_duration
    segment_duration = scenario.planner.steps * step
    num_segments = int(np.floor(scenario.simulation_duration / segment_duration + 1e-9))
    estimator = PlanningTimeEstimator()
    task = TaskState()
    last_reached = 0.0
    position = scenario.start()
    records: list[SegmentRecord] = []
    leads = []
    learn_early = scenario.learner.learns_stops_before_plan(scenario.dim)

    wall_start, cpu_start = time.perf_counter(), time.process_time()
    plan, plan_ms = _timed_plan(method, estimator, position, phase.via_offset + task.active, 0.0)
    interruption = Interruption(on_interrupt)
    with interruption, interruption.deferred():
        for index in range(num_segments):
            if interruption.interrupted:
                break
            start_time = index * segment_duration
            phase, task = _enter(timeline.at(start_time), phase, task, method, start_time,
                                 phase_changes)
            active_via = task.active
            execution, update = _execute(scenario, phase, plan, position, task, start_time,
                                         rngs["noise"])
            task = update.state
            position = execution.executed[-1]
            if update.reached_rows:
                last_reached = start_time + step * update.reached_rows[-1]
            stalled_for = start_time + segment_duration - last_reached
            method.observe(plan, execution, stalled_for)
            # The planning-time rule says when the next plan would start; its lead
            # (ms) is far below one 50 ms step here, so the tool has not moved
            # since and the plan starts from the segment-end position (keeping
            # runs bit-identical, independent of wall-clock timing).
            leads.append(estimator.lead())
            via = phase.via_offset + task.active  # in the timeline's list of every via point
            learned, next_plan, next_plan_ms = _learn_and_plan(
                method, estimator, plan, execution, stalled_for, position, via,
                start_time + segment_duration, learn_early)
            record = _record(index, start_time, plan, plan_ms, active_via, execution, update,
                             learned)
            plan, plan_ms = next_plan, next_plan_ms
            if progress is not None:
                progress(index + 1, num_segments)
            if on_segment is None:
                records.append(record)
            elif on_segment(record, method):
                break
    wall_time = time.perf_counter() - wall_start
    cpu_time = time.process_time() - cpu_start
    return _result(scenario, method, timeline, phase, records, leads, phase_changes,
                   wall_time, cpu_time, complete=not interruption.interrupted)


def _timed_plan(method: "SrnnMethod | AstarMethod", estimator: PlanningTimeEstimator,
                position: np.ndarray, via: int, start_time: float) -> tuple[MentalPlan, float]:
    """The method's plan and its wall time (ms), recorded in the planning-time estimator."""
    tic = time.perf_counter()
    plan = method.plan(position, via, start_time)
    seconds = time.perf_counter() - tic
    estimator.record(seconds)
    return plan, 1e3 * seconds


def _learn_and_plan(method: "SrnnMethod | AstarMethod", estimator: PlanningTimeEstimator,
                    plan: MentalPlan, execution: Execution, stalled_for: float,
                    position: np.ndarray, via: int, next_start: float, learn_early: bool
                    ) -> tuple[tuple[np.ndarray, int, float, float], MentalPlan, float]:
    """The segment's learning (dissonance, nnz, change sum, wall ms) and the next plan
    (and its ms), in the Drake learner's order: a stopped segment is learned before the
    next plan with ``learn_early`` (learner.learn_stopped "before_plan"), every other
    segment after it."""
    def learn() -> tuple[np.ndarray, int, float, float]:
        tic = time.perf_counter()
        alpha, nnz, change_sum = method.learn(plan, execution, stalled_for, via)
        return alpha, nnz, change_sum, 1e3 * (time.perf_counter() - tic)

    learned = learn() if learn_early and execution.stop_step is not None else None
    next_plan, next_plan_ms = _timed_plan(method, estimator, position, via, next_start)
    if learned is None:
        learned = learn()
    return learned, next_plan, next_plan_ms


def _record(index: int, start_time: float, plan: MentalPlan, plan_ms: float, active_via: int,
            execution: Execution, update: TaskUpdate, learned: tuple) -> SegmentRecord:
    """One segment's record (``learned``: what ``_learn_and_plan`` returned)."""
    alpha, nnz, change_sum, learn_ms = learned
    return SegmentRecord(
        index=index, start_time=start_time, plan=plan.positions,
        executed=execution.executed, alpha=alpha, active_via=active_via,
        stop_step=execution.stop_step, stop_time=execution.stop_time(start_time),
        collided_obstacle=execution.obstacle, reached_rows=update.reached_rows,
        skipped_rows=update.skipped_rows, plan_ms=plan_ms, learn_ms=learn_ms,
        weight_change_nnz=nnz, weight_change_sum=change_sum)


def _enter(now, phase, task: TaskState, method: "SrnnMethod | AstarMethod",
           start_time: float, phase_changes: list[np.ndarray]) -> tuple:
    """The phase in force at ``start_time`` and the task in it; at a change of the
    world, the weight change so far is kept and a new via-point loop restarts."""
    if now is phase:
        return phase, task
    if isinstance(method, SrnnMethod):
        phase_changes.append(incoming_mean_change(method.weights, method.initial_weights))
    if now.via_offset != phase.via_offset:
        task = restart_loop(task, start_time)
    return now, task


def _execute(scenario: Scenario, phase, plan: MentalPlan, position: np.ndarray,
             task: TaskState, start_time: float, rng: np.random.Generator):
    """The point tool runs ``plan`` among the obstacles in force; the task sees its path.

    Returns (execution, task update); the execution's obstacle is a timeline index.
    """
    step = scenario.planner.step_duration
    retract, retract_speed = scenario.retract()
    execution = execute(plan.positions, position, step, phase.present(),
                        scenario.kinematic_stop_clearance(), scenario.kinematic.lag,
                        scenario.kinematic.noise, rng, retract, retract_speed,
                        scenario.bounds())
    if execution.obstacle is not None:
        execution.obstacle = phase.present_indices()[execution.obstacle]
    update = update_task(task, execution.executed, phase.via_points, scenario.via_tolerance,
                         times=start_time + step * np.arange(len(execution.executed)),
                         timeout=scenario.via_timeout)
    return execution, update


def _result(scenario: Scenario, method: "SrnnMethod | AstarMethod", timeline, phase,
            records: list[SegmentRecord], leads: list[float], phase_changes: list[np.ndarray],
            wall_time: float, cpu_time: float, *, complete: bool) -> RunResult:
    """The summary and the RunResult of a finished (or interrupted) run."""
    step = scenario.planner.step_duration
    segment_duration = scenario.planner.steps * step
    summary = summarize(records, phase.via_points, phase.present(), scenario.tool_radius,
                        scenario.start(), len(records) * segment_duration, wall_time, step,
                        timeline=timeline, cpu_time=cpu_time,
                        stop_clearance=scenario.stop_distance)
    summary["backend"] = "kinematic"
    summary["method"] = scenario.method
    summary["complete"] = complete
    summary["random_seed"] = scenario.random_seed
    if isinstance(method, AstarMethod):
        summary["weight_change_near_obstacles"] = {"share": None, "near_mean": None}
        summary["astar"] = astar_summary(method.grid, method.contacts_marked,
                                         method.blocked_plans)
        summary["astar"]["clears"] = method.clears
        return RunResult(scenario, records, None, None, None, None, summary,
                         np.asarray(leads), occupancy=method.grid)
    incoming_change = incoming_mean_change(method.weights, method.initial_weights)
    summary["weight_change_near_obstacles"] = weight_change_near_obstacles(
        incoming_change, method.srnn.grid.positions, timeline.every_obstacle())
    extra = {} if not phase_changes else {
        "phase_weight_change": np.array(phase_changes + [incoming_change])}
    return RunResult(scenario, records, method.initial_weights, method.weights,
                     incoming_change, method.srnn, summary, np.asarray(leads),
                     extra_logs=extra, stops=method.stops.as_array())


def astar_summary(grid: OccupancyGrid, contacts_marked: int, blocked_plans: int) -> dict:
    """The baseline's own numbers for ``summary.json``.

    ``contacts_marked`` counts this run's safety stops, ``contacts_total``
    includes those of a grid the run started from; ``blocked_plans`` the plans
    that found no free route.
    """
    return {"contacts_marked": int(contacts_marked), "contacts_total": len(grid.contacts),
            "blocked_cells": int(grid.blocked.sum()), "cells": int(grid.blocked.size),
            "blocked_plans": int(blocked_plans)}
