"""The online loop on the Drake station (the ``drake`` backend)."""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
from pydrake.systems.analysis import Simulator

from srnn_drake.builder import BuildOnlineLoop
from srnn_drake.core.learning import dissonance
from srnn_drake.core.metrics import SegmentRecord, summarize, weight_change_near_obstacles
from srnn_drake.core.task import TaskState, update_task
from srnn_drake.core.weights import incoming_mean_change
from srnn_drake.backends.kinematic import astar_summary
from srnn_drake.backends.network_setup import make_network, seed_sequences
from srnn_drake.backends.result import Interruption, RunResult
from srnn_drake.core.timeline import Timeline
from srnn_drake.scenario import Scenario
from srnn_drake.station.obstacles import ObstacleSlots

# Logs are read this long after a segment boundary, once its events have run.
_READ_DELAY = 0.002


def run_drake(scenario: Scenario, progress: Callable[[int, int], None] | None = None,
              html: bool = False) -> RunResult:
    """Simulate the closed loop for ``scenario.simulation_duration`` seconds.

    ``scenario.method`` selects the SRNN (planner + learner) or the A*
    baseline (one AstarPlanner, no weights).
    """
    scenario.validate()
    scenario.check_backend("drake")
    seeds = seed_sequences(scenario.random_seed)
    astar = scenario.method == "astar"
    srnn, weights = (None, None) if astar else make_network(scenario)
    meshcat = None
    if html:
        from srnn_drake.station.harness import StartMeshcat

        meshcat = StartMeshcat()
    loop = BuildOnlineLoop(scenario, srnn, weights, seeds, meshcat)
    simulator = Simulator(loop.diagram)
    context = simulator.get_mutable_context()
    systems = loop.systems
    if meshcat is not None:
        systems["visualizer"].StartRecording(set_transforms_while_recording=False)
        systems["plan_drawer"].set_recording(systems["visualizer"].get_mutable_recording())

    step = scenario.planner.step_duration
    duration = scenario.planner.steps * step
    num_segments = int(np.floor(scenario.simulation_duration / duration + 1e-9))
    planner_context = systems["planner"].GetMyContextFromRoot(context)
    recorder_context = systems["recorder"].GetMyContextFromRoot(context)
    scheduler_context = systems["scheduler"].GetMyContextFromRoot(context)
    planning = systems["planner"].GetOutputPort("planning_time")
    experience_port = systems["recorder"].GetOutputPort("experience")
    lead_port = systems["scheduler"].GetOutputPort("lead")

    timeline = scenario.timeline()
    slots = ObstacleSlots(systems["station"], scenario.station_config())
    phase_changes = []

    def phase_ended() -> None:
        if not astar:
            phase_changes.append(incoming_mean_change(
                systems["learner"].GetOutputPort("weights").Eval(recorder_context), weights))

    wall_start = time.perf_counter()
    simulator.Initialize()
    records, leads = [], []
    interruption = Interruption()
    with interruption:
        for index in range(num_segments):
            start = index * duration
            _advance(simulator, slots, timeline, max(start + _READ_DELAY, context.get_time()),
                     phase_ended)
            _, plan_seconds, via = planning.Eval(planner_context)
            _advance(simulator, slots, timeline, (index + 1) * duration + _READ_DELAY,
                     phase_ended)
            experience = experience_port.Eval(recorder_context)
            assert experience.segment == index, (experience.segment, index)
            leads.append(float(lead_port.Eval(scheduler_context)[1]))
            # The baseline has no learner: its dissonance only for the logs.
            alpha = (dissonance(experience.plan, experience.executed, scenario.learner)
                     if astar else experience.alpha)
            records.append(SegmentRecord(
                index=index, start_time=start, plan=experience.plan, executed=experience.executed,
                alpha=alpha, active_via=int(via), stop_step=experience.stop_step,
                stop_time=experience.stop_time,
                collided_obstacle=None, plan_ms=1e3 * plan_seconds,
                learn_ms=1e3 * experience.learn_seconds,
                weight_change_nnz=experience.weight_change_nnz,
                weight_change_sum=experience.weight_change_sum))
            if progress is not None:
                progress(index + 1, num_segments)
    wall_time = time.perf_counter() - wall_start
    sim_time = len(records) * duration

    logs = {name: sink.FindLog(context) for name, sink in loop.loggers.items()}
    series = {f"{name}": log.data().T.copy() for name, log in logs.items()}
    series["time"] = logs["tool_position"].sample_times().copy()
    _assign_reached_rows(records, scenario)
    _assign_obstacles(records, timeline)
    via_points = np.asarray(scenario.via_points, dtype=float).reshape(-1, 2)
    summary = summarize(records, via_points, scenario.obstacles, scenario.tool_radius,
                        scenario.start(), sim_time, wall_time, step, timeline=timeline)
    task_state = systems["task"].GetOutputPort("task").Eval(
        systems["task"].GetMyContextFromRoot(context))
    distance = series["obstacle_distance"][:, 0]
    summary.update({
        "backend": "drake",
        "complete": not interruption.interrupted,
        "random_seed": scenario.random_seed,
        "realtime_factor": sim_time / wall_time,
        "max_penetration_mm": float(max(0.0, -distance.min()) * 1e3) if distance.size else 0.0,
        "min_obstacle_distance_mm": float(distance.min() * 1e3) if distance.size else None,
        "via_points_reached_live": int(task_state[1]),
        "via_points_skipped_live": int(task_state[3]),
        "method": scenario.method,
    })
    occupancy, final_weights, incoming_change = None, None, None
    if astar:
        occupancy = systems["planner"].Grid(planner_context)
        summary["weight_change_near_obstacles"] = {"share": None, "near_mean": None}
        summary["astar"] = astar_summary(
            occupancy, systems["planner"].ContactsMarked(planner_context),
            systems["planner"].BlockedPlans(planner_context))
    else:
        final_weights = systems["learner"].GetOutputPort("weights").Eval(
            recorder_context).copy()
        incoming_change = incoming_mean_change(final_weights, weights)
        summary["weight_change_near_obstacles"] = weight_change_near_obstacles(
            incoming_change, srnn.grid.positions, timeline.every_obstacle())
        if phase_changes:
            series["phase_weight_change"] = np.array(phase_changes + [incoming_change])
    files = {}
    if meshcat is not None:
        systems["visualizer"].StopRecording()
        systems["visualizer"].PublishRecording()
        files["replay.html"] = meshcat.StaticHtml()
    files["diagram.dot"] = loop.diagram.GetGraphvizString(max_depth=1)
    return RunResult(scenario, records, weights, final_weights, incoming_change, srnn,
                     summary, np.asarray(leads), extra_logs=series, extra_files=files,
                     occupancy=occupancy)


def _assign_reached_rows(records: list[SegmentRecord], scenario: Scenario) -> None:
    """Via points reached or skipped, from the executed rows.

    Each sample time is used once, as the live ViaPointTask saw it (row T of
    a segment is row 0 of the next), with the same timeout rule.
    """
    state = TaskState()
    via = np.asarray(scenario.via_points, dtype=float)
    step = scenario.planner.step_duration
    for i, record in enumerate(records):
        rows = record.executed if i == len(records) - 1 else record.executed[:-1]
        update = update_task(state, rows, via, scenario.via_tolerance,
                             times=record.start_time + step * np.arange(len(rows)),
                             timeout=scenario.via_timeout)
        state, record.reached_rows, record.skipped_rows = (
            update.state, update.reached_rows, update.skipped_rows)


def _assign_obstacles(records: list[SegmentRecord], timeline: Timeline) -> None:
    """Which obstacle stopped the tool: the nearest in force to the stop position
    (evaluation only)."""
    for record in records:
        phase = timeline.at(record.start_time)
        if record.stop_step is None or not phase.present():
            continue
        centers = np.array([o.center for o in phase.present()])
        radii = np.array([o.radius for o in phase.present()])
        gap = np.linalg.norm(centers - record.executed[record.stop_step], axis=1) - radii
        record.collided_obstacle = phase.present_indices()[int(np.argmin(gap))]


def _advance(simulator: Simulator, slots: ObstacleSlots, timeline: Timeline, until: float,
             phase_ended: Callable[[], None]) -> None:
    """``AdvanceTo(until)``, stopping at each change of the timeline on the way to apply it.

    The obstacles change in the running simulation at the change's time (a
    segment boundary); ``phase_ended`` is called just before.
    """
    for change in timeline.change_times:
        if simulator.get_context().get_time() < change <= until:
            simulator.AdvanceTo(change)
            phase_ended()
            slots.apply(simulator.get_mutable_context(), timeline.slots_at(change))
    simulator.AdvanceTo(until)
