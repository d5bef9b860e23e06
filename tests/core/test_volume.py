"""Inhibited volume / obstacle volume (issue 25): core/metrics.py and study/threed.py."""

from types import SimpleNamespace

import numpy as np

from srnn_drake.core.geometry import Obstacle, inside_any
from srnn_drake.core.grid import StateGrid
from srnn_drake.core.metrics import inhibited_mask, inhibited_volume, obstacle_volume
from srnn_drake.core.srnn import Srnn
from srnn_drake.scenario import load_scenario

BOX = np.array([1.0, 1.0, 0.5])


def test_the_obstacle_volume_is_the_union_clipped_to_the_box():
    ball = Obstacle([0.2, 0.0, 0.1], 0.3)
    assert np.isclose(obstacle_volume([ball], BOX), 4 / 3 * np.pi * 0.3 ** 3, rtol=1e-3)
    # Centred on the box's face z = 0.5: half of it is outside.
    face = Obstacle([0.0, 0.0, 0.5], 0.3)
    assert np.isclose(obstacle_volume([face], BOX), 2 / 3 * np.pi * 0.3 ** 3, rtol=1e-3)
    box = Obstacle([0.5, 0.5, 0.0], size=[0.2, 0.4, 0.3])
    assert np.isclose(obstacle_volume([box], BOX), 0.2 * 0.4 * 0.3, rtol=1e-9)
    # Overlaps count once; the tool radius grows a ball's radius.
    assert np.isclose(obstacle_volume([ball, ball, box], BOX),
                      obstacle_volume([ball], BOX) + obstacle_volume([box], BOX))
    assert np.isclose(obstacle_volume([ball], BOX, inflate=0.1), 4 / 3 * np.pi * 0.4 ** 3,
                      rtol=1e-3)
    assert obstacle_volume([], BOX) == 0.0


def test_inhibiting_exactly_the_neurons_inside_a_sphere_gives_its_volume():
    grid = StateGrid(15, 8)
    ball = Obstacle([0.0, 0.1, 0.0], 0.45)
    change = np.where(inside_any(grid.positions, [ball]), -2.0, 0.0)
    change[0] = -0.9  # weaker than half the deepest: not inhibited
    ratio = inhibited_volume(change, grid.spacing, 3) / obstacle_volume([ball], BOX)
    assert 0.9 < ratio < 1.1
    assert inhibited_volume(np.zeros(grid.size), grid.spacing, 3) == 0.0
    assert inhibited_volume(np.full(grid.size, 0.3), grid.spacing, 3) == 0.0
    assert not inhibited_mask(change)[0] and inhibited_mask(change).sum() > 0


def test_the_study_measures_both_fields_against_the_untrained_prior():
    scenario = load_scenario(scenario_name="e1_3d")
    srnn = Srnn(scenario.network, scenario.planner, scenario.learner, scenario.via_points,
                np.random.default_rng(0), scenario.via_tolerance, scenario.depth)
    weights = srnn.initial_weights()
    inside = inside_any(srnn.grid.positions, scenario.obstacles)
    weights[:, inside] -= 3.0  # every transition into the sphere's neurons
    from srnn_drake.study.threed import volume_metrics

    result = SimpleNamespace(scenario=scenario, srnn=srnn, weights=weights)
    row = volume_metrics(result)
    cell = srnn.grid.spacing ** 3
    assert np.isclose(row["inhibited_volume"], inside.sum() * cell)
    assert np.isclose(row["inhibited_volume_local"], inside.sum() * cell)
    assert np.isclose(row["obstacle_volume"], 4 / 3 * np.pi * 0.2 ** 3, rtol=1e-3)
    assert row["blocked_volume"] > row["obstacle_volume"]
    assert np.isclose(row["min_mean_change"], -3.0)
    assert 0.5 < row["inhibited_over_obstacle"] < 1.5
    row = volume_metrics(SimpleNamespace(scenario=scenario, srnn=srnn,
                                         weights=srnn.initial_weights()))
    assert row["inhibited_volume"] == 0.0 and row["inhibited_over_obstacle_local"] == 0.0
