"""planner.start: bilinear -- the start spike encodes the tool's position without bias."""

import numpy as np
import pytest

from srnn_drake.core.grid import StateGrid
from srnn_drake.core.start import start_neurons
from srnn_drake.core.params import NetworkParams, PlannerParams

GRID = StateGrid(15)


@pytest.mark.parametrize("point", [[0.892, -0.022], [-0.3, 0.41], [1.0, 1.0], [-1.0, 0.5]])
def test_bilinear_weights_are_the_cell_corners_and_average_to_the_point(point):
    w = GRID.bilinear(np.array(point))
    assert w.sum() == pytest.approx(1.0) and np.all(w >= 0.0)
    used = np.flatnonzero(w)
    assert len(used) <= 4
    assert np.all(np.abs(GRID.positions[used] - point) <= GRID.spacing + 1e-12)
    np.testing.assert_allclose(w @ GRID.positions, point, atol=1e-12)


def test_a_grid_node_starts_every_chain_there():
    node = GRID.positions[37]
    first = start_neurons(GRID, node, NetworkParams(), PlannerParams(start="bilinear"),
                          np.random.default_rng(0))
    assert np.all(first == 37)


def test_bilinear_start_is_unbiased_where_nearest_is_off_by_most_of_half_a_spacing():
    # Beside an obstacle's rim: the tool between two columns, nearer the inner one.
    tool = np.array([0.892, -0.022])
    planner = PlannerParams(start="bilinear", samples=4000)
    first = start_neurons(GRID, tool, NetworkParams(), planner, np.random.default_rng(3))
    mean = GRID.positions[first].mean(axis=0)
    assert np.linalg.norm(mean - tool) < 0.01
    nearest = GRID.positions[GRID.nearest(tool)]
    assert np.linalg.norm(nearest - tool) > 0.04


def test_bilinear_start_after_a_stop_keeps_to_the_neurons_not_ahead():
    planner = PlannerParams(start="bilinear", start_after_stop="not_ahead", samples=200)
    tool = np.array([0.07, 0.05])  # in the cell between the columns x = 0 and 1/7
    ahead = np.array([1.0, 0.0])
    first = start_neurons(GRID, tool, NetworkParams(), planner, np.random.default_rng(1), ahead)
    assert np.all(np.abs(GRID.positions[first, 0]) < 1e-12)  # the column behind the tool
    both = start_neurons(GRID, tool, NetworkParams(), planner, np.random.default_rng(1), None)
    assert np.any(GRID.positions[both, 0] > 0.1)  # without the stop, both columns


def test_plans_from_between_two_columns_do_not_drift_to_the_nearest_one():
    """The tool at x = 0.9 between the columns 6/7 and 1, heading straight up: plans
    started at the nearest neuron drift toward x = 6/7 (as on Drake E1's outer flank)."""
    from srnn_drake.core.params import LearnerParams
    from srnn_drake.core.srnn import Srnn
    drift = {}
    for start in ("nearest", "bilinear"):
        srnn = Srnn(NetworkParams(), PlannerParams(start=start), LearnerParams(), [[0.9, 0.9]],
                    np.random.default_rng(0))
        weights, rng = srnn.initial_weights(), np.random.default_rng(1)
        rows = np.array([srnn.plan(weights, np.array([0.9, -0.5]), 0, rng)[0].positions[1:5, 0]
                         for _ in range(30)])
        drift[start] = np.abs(rows - 0.9).mean()
    assert drift["nearest"] > 0.02
    assert drift["bilinear"] < 0.5 * drift["nearest"]
