"""The closed-loop Diagram: station + SRNN planner, learner, scheduler, task and loggers.

``BuildOnlineLoop(scenario)`` reads top to bottom as the recipe of the loop;
the returned :class:`OnlineLoop` reads the run's records, summary and weights
from a Context after one ``Simulator.AdvanceTo``. With ``scenario.method ==
"astar"`` the classical baseline (``AstarPlanner``, which learns from the
safety stops itself) takes the place of the planner and the learner.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

import numpy as np
from pydrake.geometry import Meshcat, MeshcatVisualizer
from pydrake.systems.framework import Context, Diagram, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import LogVectorOutput, VectorLogSink

from srnn_drake.backends.kinematic import astar_summary
from srnn_drake.backends.network_setup import make_network, seed_sequences
from srnn_drake.core.astar import OccupancyGrid, initial_grid
from srnn_drake.core.geometry import surface_distance
from srnn_drake.core.learning import dissonance
from srnn_drake.core.metrics import (SegmentRecord, fault_metrics, summarize,
                                     weight_change_near_obstacles)
from srnn_drake.core.srnn import Srnn
from srnn_drake.core.timeline import Timeline
from srnn_drake.core.timing import SegmentClock
from srnn_drake.core.weights import BandedWeights, incoming_mean_change
from srnn_drake.scenario import Scenario
from srnn_drake.station.station import MakeStation
from srnn_drake.systems.astar_planner import AstarPlanner
from srnn_drake.systems.segment_logger import SegmentLogger
from srnn_drake.systems.segment_scheduler import SegmentScheduler
from srnn_drake.core.experience import Experience
from srnn_drake.systems.srnn_learner import SrnnLearner
from srnn_drake.systems.srnn_planner import SrnnPlanner
from srnn_drake.systems.via_point_task import ViaPointTask

#: Period (s) of the time-series loggers (arm state -> tool position, distance, stop).
LOG_PERIOD = 0.01


@dataclass
class OnlineLoop:
    """The built Diagram, handles to its parts, and readers of a simulated Context.

    ``learner`` and ``srnn`` are None for the A* baseline. Every reader takes
    the Diagram's root Context; call ``simulator.AdvancePendingEvents()``
    after ``AdvanceTo(t)`` so the segment ending at t is complete (advance to
    ``clock.grid_time(t)`` for a t such as 9.6 s, where Drake's event time
    lies a rounding error later).
    """

    scenario: Scenario
    diagram: Diagram
    station: Diagram
    task: ViaPointTask
    scheduler: SegmentScheduler
    planner: SrnnPlanner | AstarPlanner
    learner: SrnnLearner | None
    segment_logger: SegmentLogger
    loggers: dict[str, VectorLogSink]
    clock: SegmentClock
    srnn: Srnn | None = None
    initial_weights: np.ndarray | BandedWeights | None = None
    visualizer: MeshcatVisualizer | None = None
    replay_drawer: LeafSystem | None = None

    @functools.cached_property
    def timeline(self) -> Timeline:
        """The scenario's timeline (built and validated once)."""
        return self.scenario.timeline()

    def records(self, context: Context) -> list[SegmentRecord]:
        """Every finished segment, as the metrics read it."""
        scenario = self.scenario
        timeline = self.timeline
        logger_context = self.segment_logger.GetMyContextFromRoot(context)
        records = []
        for logged in self.segment_logger.Segments(logger_context):
            experience = logged.experience
            start = self.clock.segment_start(experience.segment)
            # The baseline has no learner: its dissonance only for the logs.
            alpha = (experience.alpha if self.learner is not None else
                     dissonance(experience.plan, experience.executed, scenario.learner))
            records.append(SegmentRecord(
                index=experience.segment, start_time=start,
                plan=experience.plan, executed=experience.executed, alpha=alpha,
                active_via=_loop_index(timeline, logged.active_via, start),
                stop_step=experience.stop_step,
                stop_time=experience.stop_time,
                collided_obstacle=_nearest_obstacle(timeline, experience, start),
                reached_rows=list(logged.reached_rows), skipped_rows=list(logged.skipped_rows),
                plan_ms=1e3 * logged.plan_seconds, learn_ms=1e3 * experience.learn_seconds,
                weight_change_nnz=experience.weight_change_nnz,
                weight_change_sum=experience.weight_change_sum))
        return records

    def planning_leads(self, context: Context) -> np.ndarray:
        """Per finished segment, the lead (s) its measured planning times called for
        (mean + 3 std; the loop itself plans ``scheduler.lead`` ahead)."""
        logger_context = self.segment_logger.GetMyContextFromRoot(context)
        return np.array([s.lead for s in self.segment_logger.Segments(logger_context)])

    def final_weights(self, context: Context) -> np.ndarray | BandedWeights | None:
        """The learner's weights in ``context`` (a copy; None for the baseline)."""
        if self.learner is None:
            return None
        port = self.learner.GetOutputPort("weights")
        return port.Eval(self.learner.GetMyContextFromRoot(context)).copy()

    def stops(self, context: Context) -> np.ndarray | None:
        """The learner's stop memory in ``context`` ((M, 2); None for the baseline)."""
        if self.learner is None:
            return None
        return self.learner.Stops(self.learner.GetMyContextFromRoot(context))

    def occupancy(self, context: Context) -> OccupancyGrid | None:
        """The baseline's occupancy grid in ``context`` (None for the SRNN)."""
        if self.learner is not None:
            return None
        return self.planner.Grid(self.planner.GetMyContextFromRoot(context))

    def tracking_stop_segments(self, context: Context,
                               records: list[SegmentRecord]) -> set[int]:
        """The segments whose stop was a tracking stop (none without a TrackingStop)."""
        if not self.station.HasSubsystemNamed("tracking_stop"):
            return set()
        system = self.station.GetSubsystemByName("tracking_stop")
        times = np.array(system.LatchTimes(system.GetMyContextFromRoot(context)))
        return {r.index for r in records if r.stop_time is not None and times.size
                and np.min(np.abs(times - r.stop_time)) < 1e-9}

    def series(self, context: Context) -> dict[str, np.ndarray]:
        """The time-series loggers' samples, rows in time order, and their ``time``.

        The tool positions are computed here from the logged arm states (the
        numbers the ``tool_position`` port gives), so no Python runs at the
        loggers' rate during the simulation.
        """
        logs = {name: sink.FindLog(context) for name, sink in self.loggers.items()}
        series = {name: log.data().T.copy() for name, log in logs.items()}
        tool = self.station.GetSubsystemByName("tool_position")
        series["tool_position"] = tool.Positions(series.pop("arm_state"))
        series["time"] = logs["arm_state"].sample_times().copy()
        return series

    def summary(self, context: Context, wall_time: float | None = None,
                complete: bool = True) -> dict:
        """The run's ``summary.json`` metrics (``core/metrics.py``) from ``context``.

        ``wall_time`` (s) is the caller's measurement (None: not measured).
        """
        return self.summarize(context, self.records(context), self.series(context),
                              self.final_weights(context), wall_time, complete)

    def summarize(self, context: Context, records: list[SegmentRecord],
                  series: dict[str, np.ndarray], weights: np.ndarray | BandedWeights | None,
                  wall_time: float | None = None, complete: bool = True,
                  cpu_time: float | None = None) -> dict:
        """:meth:`summary` from the records, series and final weights already read from
        ``context`` (a caller that keeps them reads each once); ``cpu_time`` (s) is the
        caller's CPU-time measurement of the simulation (None: not measured)."""
        scenario = self.scenario
        sim_time = len(records) * self.clock.segment_duration
        via_points = np.asarray(scenario.via_points, dtype=float).reshape(-1, scenario.dim)
        timeline = self.timeline
        tracking = self.tracking_stop_segments(context, records)
        # Collisions are contact stops: a segment held by the tracking stop alone
        # is counted apart (``tracking_stops``).
        contact_records = [dataclasses.replace(r, stop_step=None, stop_time=None,
                                               collided_obstacle=None)
                           if r.index in tracking else r for r in records]
        summary = summarize(contact_records, via_points, scenario.obstacles, scenario.tool_radius,
                            scenario.start(), sim_time, wall_time, self.clock.step_duration,
                            timeline=timeline, cpu_time=cpu_time,
                            stop_clearance=scenario.stop_distance)
        task = self.task.GetOutputPort("task").Eval(self.task.GetMyContextFromRoot(context))
        distance = series["obstacle_distance"][:, 0]
        summary.update({
            "backend": "drake",
            "complete": complete,
            "random_seed": scenario.random_seed,
            "realtime_factor": None if wall_time is None else sim_time / wall_time,
            "max_penetration_mm": (float(max(0.0, -distance.min()) * 1e3)
                                   if distance.size else 0.0),
            "min_obstacle_distance_mm": float(distance.min() * 1e3) if distance.size else None,
            # Safety checks that saw the tool approach faster than
            # station.safety.max_tool_speed (then it stopped skipping checks).
            "safety_speed_violations": int(self.station.GetOutputPort(
                "safety_speed_violations").Eval(self.station.GetMyContextFromRoot(context))[0]),
            "via_points_reached_live": int(task[1]),
            "via_points_skipped_live": int(task[3]),
            "method": scenario.method,
        })
        if self.station.HasSubsystemNamed("tracking_stop") or timeline.has_faults:
            summary.update(fault_metrics(records, timeline, self.clock.segment_duration,
                                         self.clock.step_duration, sorted(tracking)))
            station_context = self.station.GetMyContextFromRoot(context)
            if self.station.HasSubsystemNamed("tracking_stop"):
                # The largest joint lag behind the reference while not stopped (rad).
                summary["tracking_error_max_rad"] = float(self.station.GetOutputPort(
                    "tracking_error_max").Eval(station_context)[0])
        if self.learner is None:
            planner_context = self.planner.GetMyContextFromRoot(context)
            summary["weight_change_near_obstacles"] = {"share": None, "near_mean": None}
            summary["astar"] = astar_summary(
                self.occupancy(context), self.planner.ContactsMarked(planner_context),
                self.planner.BlockedPlans(planner_context))
        else:
            change = incoming_mean_change(weights, self.initial_weights)
            summary["weight_change_near_obstacles"] = weight_change_near_obstacles(
                change, self.srnn.grid.positions, timeline.every_obstacle())
        return summary


def _loop_index(timeline: Timeline, via: int, start_time: float) -> int:
    """The index in the loop in force at ``start_time`` of the planned via point ``via``
    (an index into every loop); 0 for a plan made for the loop before a change, whose
    task restarts at its first via point (as on the kinematic backend)."""
    phase = timeline.at(start_time)
    local = via - phase.via_offset
    return local if 0 <= local < len(phase.via_points) else 0


def _nearest_obstacle(timeline: Timeline, experience: Experience,
                      start_time: float) -> int | None:
    """Which obstacle stopped the tool: the nearest of those in force at the segment's
    start to the stop position (evaluation only)."""
    phase = timeline.at(start_time)
    if experience.stop_step is None or not phase.present():
        return None
    point = experience.executed[experience.stop_step]
    if any(o.is_box for o in phase.present()):
        gap = np.array([surface_distance(point, o) for o in phase.present()])
    else:
        centers = np.array([o.center for o in phase.present()])
        radii = np.array([o.radius for o in phase.present()])
        gap = np.linalg.norm(centers - point, axis=1) - radii
    return phase.present_indices()[int(np.argmin(gap))]


def BuildOnlineLoop(scenario: Scenario, meshcat: Meshcat | None = None) -> OnlineLoop:
    """Assemble the online-adaptation Diagram for ``scenario``.

    The network, its starting weights (``scenario.initial_model`` when set)
    and every seed come from the scenario. With ``meshcat``, a visualizer and
    the replay drawer are added (call ``visualizer.StartRecording`` before
    simulating to record a replay).
    """
    scenario.validate()
    scenario.check_backend("drake")
    clock = SegmentClock(scenario.planner.step_duration, scenario.planner.steps)
    seeds = seed_sequences(scenario.random_seed)
    builder = DiagramBuilder()
    station_config = scenario.station_config()
    # One obstacle slot per obstacle the timeline ever has; absent ones parked.
    timeline = scenario.timeline()
    station = builder.AddNamedSystem("station", MakeStation(
        station_config, timeline.slots_at(0.0)))
    # The task and the planners know every via-point loop of the timeline.
    all_via_points, first = timeline.all_via_points, timeline.phases[0]
    task = builder.AddNamedSystem("via_point_task", ViaPointTask(
        all_via_points, scenario.via_tolerance, clock, scenario.via_timeout,
        loop=(first.via_offset, len(first.via_points))))
    lead = scenario.scheduler.lead
    scheduler = builder.AddNamedSystem("segment_scheduler", SegmentScheduler(clock, lead))
    srnn = weights = learner = None
    if scenario.method == "astar":
        planner = builder.AddNamedSystem("astar_planner", AstarPlanner(
            initial_grid(scenario.astar, scenario.tool_radius, scenario.depth),  # reads the file
            all_via_points, clock, lead,
            max_contacts=int(np.ceil(scenario.simulation_duration
                                     / clock.segment_duration)) + 1,
            workspace_depth=scenario.depth))
    else:
        srnn, weights, stops = make_network(scenario)
        planner = builder.AddNamedSystem("srnn_planner", SrnnPlanner(
            srnn, seeds["planner"], clock, lead))
        # The stop memory continues the saved model's (lifelong forgetting spares it).
        tracking = station.HasSubsystemNamed("tracking_stop")
        early = scenario.learner.learns_stops_before_plan(scenario.dim)
        learner = builder.AddNamedSystem("srnn_learner", SrnnLearner(
            srnn, weights, seeds["learner"], clock, stops, tracking_stops=tracking,
            reopen_tracking=tracking and scenario.learner.tracking_reopen,
            learn_before=lead if early else None))
        if tracking:
            builder.Connect(station.GetOutputPort("tracking_stop_time"),
                            learner.GetInputPort("tracking_stop_time"))
    segment_logger = builder.AddNamedSystem("segment_logger", SegmentLogger(clock))
    _Connect(builder, station, task, scheduler, planner, learner, segment_logger)
    loggers = {name: LogVectorOutput(station.GetOutputPort(name), builder, LOG_PERIOD)
               for name in ("arm_state", "obstacle_distance", "stop")}
    for name, sink in loggers.items():
        sink.set_name(f"log_{name}")
    visualizer = drawer = None
    if meshcat is not None:
        from srnn_drake.station.harness import AddMeshcatReplay

        visualizer, drawer = AddMeshcatReplay(
            builder, meshcat, station, planner.GetOutputPort("mental_plan"),
            station_config.workspace, scenario.via_points, task_port=task.GetOutputPort("task"),
            weights_port=None if learner is None else learner.GetOutputPort("weights"),
            prior=weights, neuron_positions=None if srnn is None else srnn.grid.positions,
            neuron_spacing=0.0 if srnn is None else srnn.grid.spacing,
            board_depth=station_config.scene.board_gap,
            board_thickness=station_config.scene.board_thickness)
    diagram = builder.Build()
    diagram.set_name("online_adaptation")
    return OnlineLoop(scenario, diagram, station, task, scheduler, planner, learner,
                      segment_logger, loggers, clock, srnn, weights, visualizer, drawer)


def _Connect(builder: DiagramBuilder, station: Diagram, task: ViaPointTask,
             scheduler: SegmentScheduler, planner: LeafSystem, learner: SrnnLearner | None,
             segment_logger: SegmentLogger) -> None:
    """The loop's wiring (the baseline's planner learns from the stops itself)."""
    tool = station.GetOutputPort("tool_position")
    builder.Connect(tool, task.GetInputPort("tool_position"))
    builder.Connect(tool, planner.GetInputPort("tool_position"))
    builder.Connect(task.GetOutputPort("task"), planner.GetInputPort("task"))
    builder.Connect(planner.GetOutputPort("planning_time"), scheduler.GetInputPort("planning_time"))
    builder.Connect(planner.GetOutputPort("mental_plan"), station.GetInputPort("mental_plan"))
    builder.Connect(scheduler.GetOutputPort("segment_index"), station.GetInputPort("reset"))
    recorder = planner
    if learner is None:
        builder.Connect(station.GetOutputPort("stop_time"), planner.GetInputPort("stop_time"))
    else:
        recorder = learner
        builder.Connect(tool, learner.GetInputPort("tool_position"))
        builder.Connect(learner.GetOutputPort("weights"), planner.GetInputPort("weights"))
        builder.Connect(planner.GetOutputPort("mental_plan"), learner.GetInputPort("mental_plan"))
        builder.Connect(station.GetOutputPort("stop_time"), learner.GetInputPort("stop_time"))
        builder.Connect(task.GetOutputPort("task"), learner.GetInputPort("task"))
        builder.Connect(station.GetOutputPort("stop_time"), planner.GetInputPort("stop_time"))
    builder.Connect(recorder.GetOutputPort("experience"),
                    segment_logger.GetInputPort("experience"))
    builder.Connect(planner.GetOutputPort("planning_time"),
                    segment_logger.GetInputPort("planning_time"))
    builder.Connect(task.GetOutputPort("task"), segment_logger.GetInputPort("task"))
    builder.Connect(scheduler.GetOutputPort("lead"), segment_logger.GetInputPort("lead"))
