"""The station Diagram: config, structure, reachability, closed-loop smoke."""

from dataclasses import dataclass, field

import numpy as np
import pytest
from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed
from pydrake.systems.analysis import Simulator

from srnn_drake.core.errors import ConfigError
from srnn_drake.core.geometry import Obstacle
from srnn_drake.core.plan import MentalPlan
from srnn_drake.station.station import MakeControlPlant, MakeIk, MakeStation, StationConfig
from srnn_drake.station.harness import BuildPlanDiagram, ReadLogs, WriteGraphviz
from srnn_drake.systems.plan_source import loop_path, plans_along

DEG = np.pi / 180


@dataclass
class _Scenario:
    station: StationConfig = field(default_factory=StationConfig)
    obstacles: list[Obstacle] = field(default_factory=list)


def test_config_loads_from_yaml_with_overrides():
    text = """
station:
  tool_length: 0.05
  workspace: {center: [0.56, 0.0, 0.55]}
  controller: {kp: [400, 400, 400, 400, 400, 400, 400]}
  safety: {margin: 0.015}
obstacles:
  - {center: [0.3, 0.1], radius: 0.2}
"""
    scenario = yaml_load_typed(schema=_Scenario, data=text)
    assert scenario.station.tool_length == 0.05
    assert scenario.station.workspace.center == [0.56, 0.0, 0.55]
    assert scenario.station.workspace.half_size == 0.30  # default kept
    assert scenario.station.safety.margin == 0.015
    assert scenario.obstacles[0].radius == 0.2
    again = yaml_load_typed(schema=_Scenario, data=yaml_dump_typed(scenario))
    assert again == scenario
    with pytest.raises(RuntimeError, match="unknown"):
        yaml_load_typed(schema=_Scenario, data="station: {tool_lenght: 0.1}")


@pytest.mark.parametrize("change", [
    lambda c: setattr(c.controller, "kp", [100.0] * 6),
    lambda c: setattr(c, "tool_length", 0.02),  # obstacles could reach the flange
    lambda c: setattr(c.safety, "margin", -0.01),
    lambda c: setattr(c, "initial_position", [0.0]),
])
def test_bad_config_is_a_config_error(change):
    config = StationConfig()
    change(config)
    with pytest.raises(ConfigError):
        MakeStation(config)


def test_station_structure(tmp_path):
    station = MakeStation(StationConfig(), [Obstacle([0.2, 0.2], 0.15)])
    assert station.get_name() == "station"
    for name in ("plant", "scene_graph", "controller", "tracker", "safety_stop",
                 "tool_position"):
        assert station.HasSubsystemNamed(name), name
    inputs = {station.get_input_port(i).get_name() for i in range(station.num_input_ports())}
    assert inputs == {"mental_plan", "reset"}
    outputs = {station.get_output_port(i).get_name()
               for i in range(station.num_output_ports())}
    assert {"tool_position", "tool_position_W", "stop", "stop_time", "contact_point",
            "contact_point_W", "obstacle_distance", "arm_state", "arm_torque",
            "desired_state", "desired_acceleration", "query_object"} <= outputs
    assert station.GetOutputPort("tool_position").size() == 2
    written = WriteGraphviz(station, tmp_path / "station")
    assert written[0].read_text().startswith("digraph")


def test_every_grid_point_is_reachable_within_limits():
    """21 x 21 grid over the square: IK error < 1 mm, 5 deg from every limit."""
    config = StationConfig()
    plant = MakeControlPlant(config)
    ik = MakeIk(config, plant)
    lower, upper = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    ws = config.workspace
    worst_error, worst_margin = 0.0, np.inf
    for p in ws.grid(21):
        result = ik.solve(ws.to_world(p), ik.q_nominal, position_tolerance=1e-6,
                          orientation_tolerance=1e-5, nullspace_tolerance=1e-4,
                          max_iterations=300)
        worst_error = max(worst_error, result.position_error)
        worst_margin = min(worst_margin, np.min(np.minimum(result.q - lower,
                                                           upper - result.q)))
        assert result.orientation_error < 1e-3
    assert worst_error < 1e-3
    assert worst_margin > 5 * DEG


def _run(config, obstacles, plans, duration, log_period=0.001, ik_calls=None):
    run = BuildPlanDiagram(config, obstacles, plans, log_period=log_period)
    if ik_calls is not None:
        ik = run.station.GetSubsystemByName("tracker").ik
        solve = ik.solve

        def counted(*args, **kwargs):
            ik_calls.append(args[0])
            return solve(*args, **kwargs)

        ik.solve = counted
    simulator = Simulator(run.diagram)
    simulator.Initialize()
    simulator.AdvanceTo(duration)
    return run, simulator, ReadLogs(run.loggers, simulator.get_context())


def test_closed_loop_tracks_a_plan_in_free_space():
    config = StationConfig()
    path = loop_path(2.0, radius=0.5)
    config.initial_position = list(path[0])
    plans = plans_along(path)
    ik_calls = []
    run, simulator, logs = _run(config, [], plans, 1.6, ik_calls=ik_calls)
    # IK runs once per plan row (16 per plan; two or three plans taken up
    # by t = 1.6 s), never per millisecond (1600 steps).
    assert len(ik_calls) in (32, 48)
    t, tool = logs["time"], logs["tool_position"]
    errors = []
    for k in range(1, 33):
        i = int(np.argmin(np.abs(t - 0.05 * k)))
        errors.append(np.linalg.norm(tool[i] - path[k]) * config.workspace.half_size)
    assert max(errors) < 0.002  # metres: the tool follows the plan time-aligned
    assert logs["stop"].max() == 0.0
    assert np.abs(logs["torque"]).max() < 100
    limits = MakeControlPlant(config).GetVelocityUpperLimits()
    assert np.all(np.abs(logs["arm_state"][:, 7:]).max(axis=0) < 0.5 * limits)
    # It really moved along the path.
    assert np.linalg.norm(tool[-1] - tool[0]) > 0.3


def test_stop_latches_at_an_obstacle_and_holds():
    config = StationConfig()
    obstacle = Obstacle([0.3, 0.1], 0.2)
    start = np.array([-0.4, 0.1])
    speed = 0.25 / config.workspace.half_size  # 0.25 m/s, in units/s
    rows = start + np.outer(np.arange(25) * 0.05 * speed, [1.0, 0.0])
    config.initial_position = list(start)
    run, simulator, logs = _run(config, [obstacle], [MentalPlan(rows, 0.05, 0.05)], 1.3)
    stop, tool = logs["stop"][:, 0], logs["tool_position"]
    assert stop.max() == 1.0
    i_stop = int(np.argmax(stop > 0.5))
    ctx = run.station.GetMyContextFromRoot(simulator.get_context())
    assert run.station.GetOutputPort("stop_time").Eval(ctx)[0] == pytest.approx(
        logs["time"][i_stop], abs=0.005)
    # Held: the tool hardly moves after the stop has settled, and it never
    # touched the obstacle (stopped within the 1 cm margin).
    settled = tool[i_stop + 300:]
    assert np.ptp(settled, axis=0).max() * config.workspace.half_size < 2e-4
    gap = (np.linalg.norm(tool - obstacle.center, axis=1) - obstacle.radius) \
        * config.workspace.half_size - config.tool_radius
    assert gap.min() > 0.0
    point = run.station.GetOutputPort("contact_point").Eval(ctx)
    assert np.linalg.norm(point - obstacle.center) == pytest.approx(obstacle.radius,
                                                                    abs=0.01)
