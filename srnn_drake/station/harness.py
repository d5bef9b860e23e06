"""Running the station on given plans: logging, visualization, Graphviz.

Helpers shared by the station example, the station benchmark and the tests;
the closed loop (SRNN planner) wires the station the same way, with its
planner in place of ``PlanSchedule``.
"""

from __future__ import annotations

import shutil
import subprocess
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.geometry import Meshcat, MeshcatParams, MeshcatVisualizer, MeshcatVisualizerParams
from pydrake.systems.framework import Context, Diagram, DiagramBuilder, OutputPort
from pydrake.systems.primitives import LogVectorOutput, VectorLogSink

from srnn_drake.core.errors import ConfigError
from srnn_drake.core.geometry import Obstacle
from srnn_drake.core.plan import MentalPlan
from srnn_drake.core.workspace import Workspace
from srnn_drake.station.replay import FrameCamera, ReplayScene
from srnn_drake.station.station import MakeStation, StationConfig
from srnn_drake.systems.plan_source import PlanSchedule
from srnn_drake.systems.replay_drawer import ReplayDrawer

#: Station output ports logged by ``AddStationLoggers`` (name -> log name).
LOGGED_PORTS = {
    "arm_state": "arm_state",  # q (7), v (7)
    "arm_torque": "torque",
    "desired_state": "desired_state",
    "tool_position": "tool_position",
    "stop": "stop",
}


def AddStationLoggers(builder: DiagramBuilder, station: Diagram,
                      period: float = 0.01) -> dict[str, VectorLogSink]:
    """Adds a VectorLogSink per logged station output (q, v, tau, desired, tool, stop).

    A periodic log at time t records the values at t before that step's
    discrete updates, i.e. the plant state at t.
    """
    return {name: LogVectorOutput(station.GetOutputPort(port), builder, period)
            for port, name in LOGGED_PORTS.items()}


def ReadLogs(loggers: dict[str, VectorLogSink], context: Context) -> dict[str, np.ndarray]:
    """Log name -> (N, n) array, plus "time" (N,)."""
    out = {}
    for name, sink in loggers.items():
        log = sink.FindLog(context)
        out[name] = log.data().T.copy()
        out["time"] = log.sample_times().copy()
    return out


def StartMeshcat(port: int | None = None) -> Meshcat:
    """A headless Meshcat server bound to localhost only (never all interfaces).

    ``port`` None picks a free port. Raises ConfigError when DRAKE_ALLOW_NETWORK
    denies meshcat (e.g. "none"): allow it with DRAKE_ALLOW_NETWORK=meshcat,
    which still forbids package downloads; and when ``port`` cannot be opened.
    """
    try:
        return Meshcat(MeshcatParams(host="localhost", port=port or 0))
    except RuntimeError as error:
        if "DRAKE_ALLOW_NETWORK" in str(error):
            raise ConfigError(
                "Meshcat is disabled by DRAKE_ALLOW_NETWORK; set DRAKE_ALLOW_NETWORK=meshcat "
                "(a localhost-only server, no downloads) or run without Meshcat") from None
        if port is None:
            raise
        raise ConfigError(f"--port {port}: Meshcat cannot listen there ({error}); choose a "
                          "free port in [1024, 65535] or leave --port out") from None


@dataclass
class PlanRun:
    """A station driven by a PlanSchedule, as built by ``BuildPlanDiagram``."""

    diagram: Diagram
    station: Diagram
    loggers: dict[str, VectorLogSink]
    visualizer: object | None = None
    drawer: ReplayDrawer | None = None


def AddMeshcatReplay(builder: DiagramBuilder, meshcat: Meshcat, station: Diagram,
                     plan_port: OutputPort, workspace: Workspace,
                     via_points: Sequence[Sequence[float]] = (), *,
                     task_port: OutputPort | None = None,
                     weights_port: OutputPort | None = None, prior=None,
                     neuron_positions: np.ndarray | None = None, neuron_spacing: float = 0.0,
                     board_depth: float = 0.05, board_thickness: float = 0.02,
                     period: float = 1 / 16,
                     draw_period: float = 0.2) -> tuple[MeshcatVisualizer, ReplayDrawer]:
    """The station's MeshcatVisualizer and a ReplayDrawer of the run's story.

    The drawer shows ``plan_port``'s plans, the executed trail and the stops,
    and, when given, the active via point (``task_port``) and the learned map
    (``weights_port``, drawn as the incoming change from ``prior`` at
    ``neuron_positions``).  The camera is framed on the board.  Call
    ``StartRecording`` on the visualizer before simulating for a replay.
    ``period`` is the arm's frame period (three.js interpolates between frames).
    """
    visualizer = MeshcatVisualizer.AddToBuilder(
        builder, station.GetOutputPort("query_object"), meshcat,
        MeshcatVisualizerParams(publish_period=period))
    scene = ReplayScene(meshcat, workspace, via_points, neuron_positions=neuron_positions,
                        neuron_spacing=neuron_spacing, board_depth=board_depth,
                        board_thickness=board_thickness)
    drawer = builder.AddNamedSystem("replay_drawer", ReplayDrawer(
        scene, prior=prior, period=draw_period))
    builder.Connect(plan_port, drawer.GetInputPort("mental_plan"))
    for name in ("tool_position", "contact_point", "stop_time"):
        builder.Connect(station.GetOutputPort(name), drawer.GetInputPort(name))
    if task_port is not None:
        builder.Connect(task_port, drawer.GetInputPort("task"))
    if weights_port is not None:
        builder.Connect(weights_port, drawer.GetInputPort("weights"))
    FrameCamera(meshcat, workspace)
    return visualizer, drawer


def BuildPlanDiagram(config: StationConfig, obstacles: Sequence[Obstacle],
                     plans: Sequence[MentalPlan], *, log_period: float = 0.01,
                     meshcat: Meshcat | None = None,
                     via_points: Sequence[Sequence[float]] = (),
                     meshcat_period: float = 1 / 16) -> PlanRun:
    """Station + PlanSchedule (+ loggers, + Meshcat when given), as one Diagram."""
    builder = DiagramBuilder()
    station = builder.AddNamedSystem("station", MakeStation(config, obstacles))
    source = builder.AddNamedSystem("plans", PlanSchedule(plans))
    builder.Connect(source.GetOutputPort("mental_plan"), station.GetInputPort("mental_plan"))
    builder.Connect(source.GetOutputPort("segment_index"), station.GetInputPort("reset"))
    loggers = AddStationLoggers(builder, station, log_period)
    visualizer = drawer = None
    if meshcat is not None:
        visualizer, drawer = AddMeshcatReplay(
            builder, meshcat, station, source.GetOutputPort("mental_plan"), config.workspace,
            via_points, board_depth=config.scene.board_gap,
            board_thickness=config.scene.board_thickness, period=meshcat_period)
    diagram = builder.Build()
    diagram.set_name("station_on_plans")
    return PlanRun(diagram, station, loggers, visualizer, drawer)


def WriteGraphviz(diagram: Diagram, stem: str | Path, max_depth: int = 1) -> list[Path]:
    """Writes ``stem.dot`` and, when Graphviz's ``dot`` is installed, ``stem.svg``."""
    stem = Path(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    dot_path = stem.with_suffix(".dot")
    dot_path.write_text(diagram.GetGraphvizString(max_depth=max_depth))
    written = [dot_path]
    dot = shutil.which("dot")
    if dot is not None:
        svg = stem.with_suffix(".svg")
        subprocess.run([dot, "-Tsvg", str(dot_path), "-o", str(svg)], check=True)
        written.append(svg)
    return written
