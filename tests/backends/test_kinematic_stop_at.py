"""kinematic.stop_at: the point tool stops at contact or where the station's stop latches."""

import numpy as np
import pytest

from srnn_drake.backends.kinematic import run_kinematic
from srnn_drake.scenario import apply_overrides, load_scenario

# A* on a fresh grid plans the straight line through (0, 0), where the obstacle is.
LINE = ("{method: astar, simulation_duration: 4.0, via_timeout: null, "
        "via_points: [[-0.6, 0.0], [0.6, 0.0]], station: {initial_position: [-0.6, 0.0]}, "
        "obstacles: [{center: [0.0, 0.0], radius: 0.1}]}")


@pytest.mark.parametrize("stop_at", ["contact", "margin"])
def test_the_tool_stops_at_the_chosen_clearance(stop_at):
    scenario = apply_overrides(load_scenario(scenario_name="e1"),
                               [LINE, f"{{kinematic: {{stop_at: {stop_at}}}}}"])
    result = run_kinematic(scenario)
    stops = [r for r in result.records if r.collided]
    assert stops
    clearance = scenario.stop_distance if stop_at == "margin" else scenario.tool_radius
    first = stops[0].executed[stops[0].stop_step]
    assert np.hypot(*first) == pytest.approx(0.1 + clearance, abs=1e-6)
    # Both backends' summaries count plans inside the station's stop distance.
    assert result.summary["planned_stops"] >= result.summary["planned_hits"] >= 1
