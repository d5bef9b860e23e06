"""The online loop on the kinematic stand-in robot.

Per segment: execute the current plan; update the via-point task from the
executed positions; plan the next segment from where the tool is (before
learning, as in the Drake loop, where the next segment is planned while the
current one ends); learn from the finished segment.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from srnn_drake.core.metrics import SegmentRecord, summarize, weight_change_near_obstacles
from srnn_drake.core.task import TaskState, update_task
from srnn_drake.core.timing import PlanningTimeEstimator
from srnn_drake.kinematic.tool import execute
from srnn_drake.network_setup import make_network, make_rngs
from srnn_drake.run_result import Interruption, RunResult
from srnn_drake.scenario import Scenario

def run_kinematic(scenario: Scenario,
                  progress: Callable[[int, int], None] | None = None) -> RunResult:
    """Run the online loop for ``scenario.simulation_duration`` seconds."""
    scenario.validate()
    rngs = make_rngs(scenario.random_seed)
    srnn, weights = make_network(scenario)
    initial_weights = weights.copy()
    safety = scenario.safety.resolved(scenario.learner)
    retract = safety.retract_distance if safety.post_stop == "retract" else 0.0
    step = scenario.planner.step_duration
    segment_duration = scenario.planner.steps * step
    num_segments = int(np.floor(scenario.simulation_duration / segment_duration + 1e-9))
    estimator = PlanningTimeEstimator()
    task = TaskState()
    position = scenario.start()
    records: list[SegmentRecord] = []
    leads = []

    tic = time.perf_counter()
    plan, _, _ = srnn.plan(weights, position, task.active, rngs["planner"], 0.0)
    estimator.record(time.perf_counter() - tic)
    plan_ms = 1e3 * (time.perf_counter() - tic)
    wall_start = tic
    interruption = Interruption()
    with interruption:
        for index in range(num_segments):
            start_time = index * segment_duration
            active_via = task.active
            execution = execute(plan.positions, position, step, scenario.obstacles,
                                scenario.tool_radius, scenario.kinematic.lag,
                                scenario.kinematic.noise, rngs["noise"], retract,
                                safety.retract_speed)
            update = update_task(task, execution.executed, srnn.via_points,
                                 scenario.via_tolerance,
                                 times=start_time + step * np.arange(len(execution.executed)),
                                 timeout=scenario.via_timeout)
            task = update.state
            position = execution.executed[-1]
            # The planning-time rule says when the next plan would start; its lead
            # (ms) is far below one 50 ms step here, so the tool has not moved
            # since and the plan starts from the segment-end position (keeping
            # runs bit-identical, independent of wall-clock timing).
            leads.append(estimator.lead())
            tic = time.perf_counter()
            next_plan, _, _ = srnn.plan(weights, position, task.active, rngs["planner"],
                                        start_time + segment_duration)
            next_plan_ms = 1e3 * (time.perf_counter() - tic)
            estimator.record(next_plan_ms / 1e3)

            tic = time.perf_counter()
            result = srnn.learn(plan.positions, execution.executed, rngs["learner"],
                                execution.stop_step)
            result.change.apply(weights)
            learn_ms = 1e3 * (time.perf_counter() - tic)

            records.append(SegmentRecord(
                index=index, start_time=start_time, plan=plan.positions,
                executed=execution.executed, alpha=result.alpha, active_via=active_via,
                stop_step=execution.stop_step,
                stop_time=(start_time + execution.stop_offset
                           if execution.stop_offset is not None else None),
                collided_obstacle=execution.obstacle, reached_rows=update.reached_rows,
                skipped_rows=update.skipped_rows,
                plan_ms=plan_ms, learn_ms=learn_ms, weight_change_nnz=result.change.nnz,
                weight_change_sum=float(result.change.delta.sum())))
            plan, plan_ms = next_plan, next_plan_ms
            if progress is not None:
                progress(index + 1, num_segments)
    wall_time = time.perf_counter() - wall_start
    summary = summarize(records, srnn.via_points, scenario.obstacles, scenario.tool_radius,
                        scenario.start(), len(records) * segment_duration, wall_time, step)
    incoming_change = (weights - initial_weights).mean(axis=0)
    summary["weight_change_near_obstacles"] = weight_change_near_obstacles(
        incoming_change, srnn.grid.positions, scenario.obstacles)
    summary["backend"] = "kinematic"
    summary["complete"] = not interruption.interrupted
    summary["random_seed"] = scenario.random_seed
    return RunResult(scenario, records, initial_weights, weights, incoming_change, srnn,
                     summary, np.asarray(leads))
