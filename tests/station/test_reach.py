"""Reachability of the chosen 3-D boxes with the station's own IK (docs/threed_reachability.md)."""

import math

import numpy as np
import pytest

from srnn_drake.station.config import StationConfig
from srnn_drake.station.reach import (BOX_DEPTH_HALF, BOX_DEPTH_LAYERS, BOX_DEPTH_OFFSET,
                                      DEEP_BOX_DEPTH_HALF, DEEP_BOX_DEPTH_OFFSET,
                                      DEEP_BOX_LAYERS, ReachRules, ReachTools, box_depths,
                                      deep_box_config, reach_map)


@pytest.mark.parametrize("config, offset, half, layers", [
    (StationConfig(), BOX_DEPTH_OFFSET, BOX_DEPTH_HALF, BOX_DEPTH_LAYERS),
    (deep_box_config(), DEEP_BOX_DEPTH_OFFSET, DEEP_BOX_DEPTH_HALF, DEEP_BOX_LAYERS),
], ids=["today's square", "deep box"])
def test_every_neuron_of_the_box_is_reachable_with_margin(config, offset, half, layers):
    """The full 15 x 15 x n grid: tracker tolerances, 5 deg from the joint limits,
    1 cm between arm geometries, joint speeds under the limits at 0.144 m/s."""
    depths = box_depths(offset, half)
    assert depths.size == layers
    assert depths[0] == pytest.approx(0.0) and depths[-1] == pytest.approx(2 * half)
    reach = reach_map(depths, config=config, grid=15)
    assert reach.reachable.shape == (225, layers)
    assert reach.reachable.all(), np.argwhere(~reach.reachable)
    assert reach.joint_margin.min() >= math.radians(5.0)
    assert reach.self_distance.min() >= 0.01
    assert reach.position_error.max() <= 1e-6
    assert reach.speed_ratio.max() <= 1.0


def test_a_point_far_outside_is_unreachable():
    """1.2 m in front of the base along the normal (the arm reaches ~0.9 m)."""
    config = StationConfig()
    ws = config.workspace
    depth = ws.to_units(1.2 - ws.center[0])
    reach = reach_map([0.0, depth], config=config, plane=np.zeros((1, 2)),
                      rules=ReachRules(), tools=ReachTools(config))
    assert reach.reachable[0, 0]
    assert not reach.reachable[0, 1]
    assert not reach.ik_ok[0, 1]
    assert reach.position_error[0, 1] > 0.1
