"""Reachability of the chosen 3-D box with the station's own IK (docs/threed_reachability.md)."""

import math

import numpy as np

from srnn_drake.station.config import StationConfig
from srnn_drake.station.reach import (BOX_DEPTH_LAYERS, ReachRules, ReachTools, box_depths,
                                      reach_map)


def test_every_neuron_of_the_chosen_box_is_reachable_with_margin():
    """The full 15 x 15 x n grid: tracker tolerances, 5 deg joint margin, 1 cm self distance."""
    depths = box_depths()
    assert depths.size == BOX_DEPTH_LAYERS
    reach = reach_map(depths, grid=15)
    assert reach.reachable.shape == (225, BOX_DEPTH_LAYERS)
    assert reach.reachable.all(), np.argwhere(~reach.reachable)
    assert reach.joint_margin.min() >= math.radians(5.0)
    assert reach.self_distance.min() >= 0.01
    assert reach.position_error.max() <= 1e-6


def test_a_point_far_outside_is_unreachable():
    """1.2 m in front of the base along the normal (the arm reaches ~0.9 m)."""
    config = StationConfig()
    ws = config.workspace
    depth = ws.to_units(1.2 - ws.center[0])
    reach = reach_map([0.0, depth], config=config, plane=np.zeros((1, 2)),
                      rules=ReachRules(max_iterations=200), tools=ReachTools(config))
    assert reach.reachable[0, 0]
    assert not reach.reachable[0, 1]
    assert not reach.ik_ok[0, 1]
    assert reach.position_error[0, 1] > 0.1
