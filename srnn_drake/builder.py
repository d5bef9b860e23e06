"""The closed-loop Diagram: station + SRNN planner, learner, scheduler and task.

``BuildOnlineLoop`` reads top to bottom as the recipe of DESIGN §4. With
``scenario.method == "astar"`` the classical baseline (``AstarPlanner``, which
learns from the safety stops itself) takes the place of the planner and the
learner.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, VectorLogSink

from srnn_drake.core.srnn import Srnn
from srnn_drake.scenario import Scenario
from srnn_drake.station.station import MakeStation
from srnn_drake.systems.astar_planner import AstarPlanner
from srnn_drake.systems.segment_scheduler import SegmentScheduler
from srnn_drake.systems.srnn_learner import SrnnLearner
from srnn_drake.systems.srnn_planner import SrnnPlanner
from srnn_drake.systems.via_point_task import ViaPointTask

#: Period (s) of the time-series loggers (tool position, distance, stop).
LOG_PERIOD = 0.01


@dataclass
class OnlineLoop:
    """The built Diagram and handles to its parts."""

    diagram: Diagram
    systems: dict  # name -> system (station, task, scheduler, planner, learner, ...)
    loggers: dict[str, VectorLogSink]


def BuildOnlineLoop(scenario: Scenario, srnn: Srnn | None, initial_weights: np.ndarray | None,
                    seeds: dict[str, np.random.SeedSequence],
                    meshcat=None) -> OnlineLoop:
    """Assemble the online-adaptation Diagram for ``scenario``.

    Args:
        srnn: the network (grid, parameters, context neurons); None for the
            A* baseline.
        initial_weights: recurrent weights the learner starts from (None
            for the A* baseline).
        seeds: seed sequences for the "planner" and "learner" generators.
        meshcat: when given, a visualizer and the mental-plan drawer are added.
    """
    planner_params = scenario.planner
    step = planner_params.step_duration
    segment = planner_params.steps * step
    builder = DiagramBuilder()

    station_config = scenario.station_config()
    # One obstacle slot per obstacle the timeline ever has; absent ones parked.
    station = builder.AddNamedSystem("station", MakeStation(
        station_config, scenario.timeline().slots_at(0.0)))
    task = builder.AddNamedSystem("via_point_task", ViaPointTask(
        np.asarray(scenario.via_points), scenario.via_tolerance, step, scenario.via_timeout))
    scheduler = builder.AddNamedSystem("segment_scheduler", SegmentScheduler(
        segment, scenario.scheduler.tick, scenario.scheduler.min_lead))
    if scenario.method == "astar":
        planner = builder.AddNamedSystem("astar_planner", AstarPlanner(
            scenario.astar, np.asarray(scenario.via_points), scenario.tool_radius,
            planner_params.steps, step, scenario.scheduler.tick,
            max_contacts=int(np.ceil(scenario.simulation_duration / segment)) + 1))
        learner = None
    else:
        planner = builder.AddNamedSystem("srnn_planner", SrnnPlanner(
            srnn, seeds["planner"], scenario.scheduler.tick))
        learner = builder.AddNamedSystem("srnn_learner", SrnnLearner(
            srnn, initial_weights, seeds["learner"]))

    tool = station.GetOutputPort("tool_position")
    builder.Connect(tool, task.GetInputPort("tool_position"))
    builder.Connect(tool, planner.GetInputPort("tool_position"))
    builder.Connect(task.GetOutputPort("task"), planner.GetInputPort("task"))
    builder.Connect(scheduler.GetOutputPort("plan_request"), planner.GetInputPort("plan_request"))
    builder.Connect(planner.GetOutputPort("planning_time"), scheduler.GetInputPort("planning_time"))
    builder.Connect(planner.GetOutputPort("mental_plan"), station.GetInputPort("mental_plan"))
    if learner is None:
        # The baseline learns from the safety stops itself.
        builder.Connect(station.GetOutputPort("stop_time"), planner.GetInputPort("stop_time"))
    else:
        builder.Connect(tool, learner.GetInputPort("tool_position"))
        builder.Connect(learner.GetOutputPort("weights"), planner.GetInputPort("weights"))
        builder.Connect(planner.GetOutputPort("mental_plan"), learner.GetInputPort("mental_plan"))
        builder.Connect(station.GetOutputPort("stop_time"), learner.GetInputPort("stop_time"))
    builder.Connect(scheduler.GetOutputPort("segment_index"), station.GetInputPort("reset"))

    loggers = {name: LogVectorOutput(station.GetOutputPort(port), builder, LOG_PERIOD)
               for name, port in (("tool_position", "tool_position"),
                                  ("obstacle_distance", "obstacle_distance"),
                                  ("stop", "stop"))}
    for name, sink in loggers.items():
        sink.set_name(f"log_{name}")
    # "learner" is None for the A* baseline; "recorder" has the experience port.
    systems = {"station": station, "task": task, "scheduler": scheduler,
               "planner": planner, "learner": learner,
               "recorder": planner if learner is None else learner}
    if meshcat is not None:
        from srnn_drake.station.harness import AddMeshcatReplay

        systems["visualizer"], systems["plan_drawer"] = AddMeshcatReplay(
            builder, meshcat, station, planner.GetOutputPort("mental_plan"),
            station_config.workspace, scenario.via_points)
    diagram = builder.Build()
    diagram.set_name("online_adaptation")
    return OnlineLoop(diagram, systems, loggers)

