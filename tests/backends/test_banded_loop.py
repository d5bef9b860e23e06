"""The kinematic loop on banded weights (n = 30): runs, learns, chains its model."""

import numpy as np

from srnn_drake.core.model_io import load_model
from srnn_drake.core.weights import BandedWeights
from srnn_drake.backends.kinematic import run_kinematic
from srnn_drake.run_folder import write_run_folder
from srnn_drake.scenario import load_scenario


def scenario(duration, text="{network: {grid_size: 30}}"):
    s = load_scenario(scenario_name="e1", scenario_text=text)
    s.simulation_duration = duration
    s.visualization.figures = True
    return s


def test_banded_run_learns_near_the_obstacle_and_chains_its_model(tmp_path):
    first = run_kinematic(scenario(24.0))
    assert isinstance(first.weights, BandedWeights)
    assert first.summary["collisions"] >= 1
    assert first.weights != first.initial_weights
    assert first.incoming_change.shape == (900,) and first.incoming_change.min() < 0
    out = write_run_folder(first, tmp_path / "run")
    assert (out / "figures" / "weight_change.png").is_file()
    saved = load_model(out / "model.npz", 30).weights
    assert saved == first.weights
    follow = scenario(1.6, "{network: {grid_size: 30}, initial_model: "
                      f"{out / 'model.npz'}}}")
    second = run_kinematic(follow)
    assert second.initial_weights == first.weights
    np.testing.assert_array_equal(second.initial_weights.values, first.weights.values)
