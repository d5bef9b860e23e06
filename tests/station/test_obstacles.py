"""Obstacles changed in a running station simulation: the safety stop sees them at once."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from srnn_drake.core.errors import ConfigError
from srnn_drake.core.geometry import Obstacle
from srnn_drake.station.config import StationConfig
from srnn_drake.station.harness import BuildPlanDiagram, ReadLogs
from srnn_drake.station.obstacles import ObstacleSlots
from srnn_drake.systems.plan_source import plans_along

CONFIG = StationConfig(initial_position=[-0.6, 0.0])
# 0.3 units/s along y = 0 from x = -0.6 to 0.6 (4 s).
PATH = np.stack([np.linspace(-0.6, 0.6, 81), np.zeros(81)], axis=1)
OLD, NEW = Obstacle([-0.2, 0.0], 0.1), Obstacle([0.3, 0.0], 0.1)


def _run(obstacles, change=None, until: float = 4.0):
    """Simulate the scripted plan; at 0.4 s apply ``change`` (slot -> obstacle or None)."""
    run = BuildPlanDiagram(CONFIG, obstacles, plans_along(PATH))
    simulator = Simulator(run.diagram)
    context = simulator.get_mutable_context()
    slots = ObstacleSlots(run.station, CONFIG)
    simulator.AdvanceTo(0.4)
    if change is not None:
        slots.apply(context, change)
    simulator.AdvanceTo(until)
    logs = ReadLogs(run.loggers, context)
    stopped = logs["stop"].ravel() > 0.5
    return slots, logs, stopped


def test_an_obstacle_moved_while_running_is_hit_at_its_new_place_not_its_old_one():
    slots, logs, stopped = _run([OLD, None], change=[None, NEW])
    assert slots.count == 2
    assert stopped.any(), "the tool never stopped at the new place"
    first = np.argmax(stopped)
    x_stop = logs["tool_position"][first, 0]
    # The tool passed the old place (x = -0.2) and stopped in front of the new one.
    assert 0.3 - 0.1 - 0.1 < x_stop < 0.3 - 0.1, x_stop
    assert logs["tool_position"][:first, 0].max() > 0.0
    # Later segments restart the latch; the tool never gets through the new obstacle.
    assert logs["tool_position"][:, 0].max() < 0.3 - 0.1 - 0.02


def test_without_the_change_the_old_place_stops_the_tool_and_parked_slots_are_harmless():
    _, logs, stopped = _run([OLD, None])
    x_stop = logs["tool_position"][np.argmax(stopped), 0]
    assert stopped.any() and -0.2 - 0.1 - 0.1 < x_stop < -0.2 - 0.1, x_stop


def test_a_wrong_number_of_obstacles_is_a_config_error():
    slots, _, _ = _run([OLD], until=0.5)
    with pytest.raises(ConfigError, match="1 obstacle slots, got 2"):
        slots.apply(Simulator(BuildPlanDiagram(CONFIG, [OLD], plans_along(PATH)).diagram)
                    .get_mutable_context(), [OLD, NEW])
