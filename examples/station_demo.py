"""Run the Drake station on via points with a stand-in planner; write a replay HTML.

A straight-line planner (no learning) plans 0.8 s segments from the tool's
actual position towards the active via point, the way the SRNN planner will;
an obstacle on the way triggers the safety stop, after which the planner
moves on to the next via point.  Writes into ``--out``:

- ``replay.html``: the recorded Meshcat scene (one self-contained file that
  opens offline): plans, executed trail, stops and via points;
- ``station.dot`` / ``station.svg`` (svg when Graphviz ``dot`` is installed)
  and ``demo.dot`` / ``demo.svg`` for the whole diagram;
- ``log.npz``: q, v, tau, desired state, tool position and stop flag.

Example::

    python examples/station_demo.py --out runs/station_demo --duration 12
"""

import argparse
import time
from pathlib import Path

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import BasicVector, Context, DiagramBuilder, LeafSystem, State

from srnn_drake.core.geometry import Obstacle
from srnn_drake.core.plan import MentalPlan
from srnn_drake.station.harness import (AddMeshcatReplay, AddStationLoggers, ReadLogs, StartMeshcat,
                                        WriteGraphviz)
from srnn_drake.station.replay import OpenControls
from srnn_drake.station.station import MakeStation, StationConfig

VIA_POINTS = [[-0.6, -0.6], [0.6, -0.6], [0.6, 0.6], [-0.6, 0.6]]


class StraightLinePlanner(LeafSystem):
    """Plans straight segments from the actual tool position to the via point.

    State (Context): [via index, segment index] and the current plan.  Each
    segment is planned ``lead`` seconds before it starts, from the tool
    position measured then.
    """

    def __init__(self, via_points, *, steps=16, step_duration=0.05, speed=0.48,
                 lead=0.02, reach=0.1):
        super().__init__()
        self._via = np.asarray(via_points, float)
        self._steps, self._dt, self._speed = steps, step_duration, speed
        self._lead, self._reach = lead, reach
        self._tool = self.DeclareVectorInputPort("tool_position", 2)
        self._stop = self.DeclareVectorInputPort("stop", 1)
        self._counters = self.DeclareDiscreteState(2)  # via index, segment index
        self._plan = self.DeclareAbstractState(
            AbstractValue.Make(MentalPlan(np.zeros((2, 2)), -1.0, step_duration)))
        period = steps * step_duration
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, period - lead, self._Plan)
        self.DeclareInitializationUnrestrictedUpdateEvent(self._Plan)
        self.DeclareStateOutputPort("mental_plan", self._plan)
        self.DeclareVectorOutputPort("segment_index", 1, self._CalcSegment,
                                     prerequisites_of_calc={self.xd_ticket()})

    def _Plan(self, context: Context, state: State) -> None:
        via, segment = context.get_discrete_state(self._counters).value()
        via = int(via)
        start = self._tool.Eval(context)
        stopped = self._stop.Eval(context)[0] > 0.5
        if stopped or np.linalg.norm(self._via[via] - start) < self._reach:
            via = (via + 1) % len(self._via)
        target = self._via[via]
        step = self._speed * self._dt
        k = np.arange(self._steps + 1)[:, None]
        distance = np.linalg.norm(target - start)
        direction = (target - start) / max(distance, 1e-9)
        rows = start + direction * np.minimum(k * step, distance)
        t0 = context.get_time() + self._lead
        state.get_mutable_abstract_state(self._plan).set_value(
            MentalPlan(rows, start_time=t0, step_duration=self._dt))
        state.get_mutable_discrete_state(self._counters).set_value([via, segment + 1])

    def _CalcSegment(self, context: Context, output: BasicVector) -> None:
        output.SetAtIndex(0, context.get_discrete_state(self._counters).GetAtIndex(1))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="runs/station_demo", help="output folder")
    parser.add_argument("--duration", type=float, default=12.0,
                        help="simulated seconds (default 12)")
    parser.add_argument("--obstacle", type=float, nargs=3, action="append",
                        metavar=("X", "Y", "R"),
                        help="obstacle centre and radius, normalized units "
                             "(repeatable; default one at 0 -0.6 r 0.15)")
    parser.add_argument("--no-meshcat", action="store_true", help="skip the replay HTML")
    args = parser.parse_args()

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    obstacles = [Obstacle(center=[x, y], radius=r)
                 for x, y, r in (args.obstacle or [(0.0, -0.6, 0.15)])]
    config = StationConfig(initial_position=list(VIA_POINTS[0]))

    builder = DiagramBuilder()
    station = builder.AddNamedSystem("station", MakeStation(config, obstacles))
    planner = builder.AddNamedSystem("planner", StraightLinePlanner(VIA_POINTS))
    builder.Connect(station.GetOutputPort("tool_position"), planner.GetInputPort("tool_position"))
    builder.Connect(station.GetOutputPort("stop"), planner.GetInputPort("stop"))
    builder.Connect(planner.GetOutputPort("mental_plan"), station.GetInputPort("mental_plan"))
    builder.Connect(planner.GetOutputPort("segment_index"), station.GetInputPort("reset"))
    loggers = AddStationLoggers(builder, station, period=0.01)
    meshcat = visualizer = None
    if not args.no_meshcat:
        meshcat = StartMeshcat()
        visualizer, _ = AddMeshcatReplay(builder, meshcat, station,
                                         planner.GetOutputPort("mental_plan"),
                                         config.workspace, VIA_POINTS,
                                         board_depth=config.scene.board_gap)
    diagram = builder.Build()
    diagram.set_name("station_demo")
    written = WriteGraphviz(station, out / "station") + WriteGraphviz(diagram, out / "demo")

    simulator = Simulator(diagram)
    if visualizer is not None:
        visualizer.StartRecording(set_transforms_while_recording=False)
    simulator.Initialize()
    start = time.perf_counter()
    simulator.AdvanceTo(args.duration)
    wall = time.perf_counter() - start
    logs = ReadLogs(loggers, simulator.get_context())
    np.savez(out / "log.npz", **logs)
    stops = int(np.sum(np.diff(logs["stop"][:, 0]) > 0.5))
    print(f"simulated {args.duration:g} s in {wall:.2f} s wall "
          f"({args.duration / wall:.1f}x real time); {stops} safety stops")
    if visualizer is not None:
        visualizer.StopRecording()
        visualizer.PublishRecording()
        html = out / "replay.html"
        html.write_text(OpenControls(meshcat.StaticHtml()))
        written.append(html)
    for path in written + [out / "log.npz"]:
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
