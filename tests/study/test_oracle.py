import numpy as np

from srnn_drake.backends.network_setup import make_network
from srnn_drake.core.geometry import surface_distance
from srnn_drake.core.model_io import load_model
from srnn_drake.scenario import load_scenario
from srnn_drake.study.oracle import VETO_NATS, obstacle_map, vetoed_model


def test_a_true_map_vetoes_the_widened_obstacle_and_nothing_else(tmp_path):
    scenario = load_scenario(scenario_name="e1")
    srnn, weights, _ = make_network(scenario)
    blocked = obstacle_map(scenario, srnn, 0.5)
    (obstacle,) = scenario.timeline().every_obstacle()
    gap = surface_distance(srnn.grid.positions, obstacle)
    reach = scenario.tool_radius + 0.5 * srnn.grid.spacing
    np.testing.assert_array_equal(blocked, gap <= reach)
    assert 0 < blocked.sum() < srnn.grid.size
    saved = load_model(vetoed_model(tmp_path / "oracle.npz", scenario, srnn, weights, blocked),
                       scenario.network.grid_size, srnn.grid.dims).weights
    prior = np.asarray(weights, dtype=float)
    np.testing.assert_allclose(saved[:, blocked], prior[:, blocked] - VETO_NATS)
    np.testing.assert_array_equal(saved[:, ~blocked], prior[:, ~blocked])
