import numpy as np
import pytest

from srnn_drake.core.errors import ConfigError
from srnn_drake.core.grid import (StateGrid, context_positions, context_weights,
                                  recurrent_weights)
from srnn_drake.core.params import NetworkParams


@pytest.mark.parametrize("n", [3, 4, 15])
def test_grid_covers_square(n):
    grid = StateGrid(n)
    assert grid.positions.shape == (n * n, 2)
    assert grid.positions.min() == -1.0 and grid.positions.max() == 1.0
    assert grid.spacing == pytest.approx(2.0 / (n - 1))
    np.testing.assert_array_equal(grid.nearest(grid.positions), np.arange(n * n))


@pytest.mark.parametrize("n", [0, 2, 3.5])
def test_grid_rejects_small_or_fractional_sizes(n):
    with pytest.raises(ConfigError, match="grid size"):
        StateGrid(n)


def test_nearest_clips_outside_points():
    grid = StateGrid(5)
    assert grid.nearest(np.array([5.0, -5.0])) == 4


def test_responsibilities_normalized_and_truncated():
    grid = StateGrid(15)
    points = np.array([[0.1, -0.3], [0.95, 0.95]])
    width = 2 * grid.spacing
    r = grid.responsibilities(points, width)
    np.testing.assert_allclose(r.sum(axis=1), 1.0)
    assert r[0].argmax() == grid.nearest(points[0])
    rt = grid.responsibilities(points, width, truncation=3.0)
    np.testing.assert_allclose(rt.sum(axis=1), 1.0)
    far = np.linalg.norm(grid.positions - points[0], axis=1) > 3 * width
    assert far.any() and np.all(rt[0, far] == 0.0)
    # Truncation narrower than the grid still keeps the nearest neuron.
    tiny = grid.responsibilities(points, 1e-3, truncation=1.0)
    np.testing.assert_allclose(tiny[np.arange(2), grid.nearest(points)], 1.0)


def test_recurrent_weights_local_excitation_far_inhibition():
    params = NetworkParams(grid_size=9)
    grid = StateGrid(9)
    w = recurrent_weights(grid, params)
    np.testing.assert_allclose(w, w.T)
    assert np.all(np.diag(w) == w.max())
    center = grid.nearest(np.array([0.0, 0.0]))
    neighbour = grid.nearest(np.array([grid.spacing, 0.0]))
    corner = grid.nearest(np.array([1.0, 1.0]))
    assert w[center, neighbour] > 0 > w[center, corner]


def test_context_weights_grow_toward_via_point():
    params = NetworkParams(grid_size=15)
    grid = StateGrid(15)
    rng = np.random.default_rng(1)
    positions = context_positions(np.array([0.6, 0.6]), params, rng)
    assert positions.shape == (params.context_neurons, 2)
    assert np.all(np.linalg.norm(positions - 0.6, axis=1) < 0.3)
    theta = context_weights(positions, grid, params)
    drive = theta.sum(axis=0)
    assert drive.argmax() in np.argsort(np.linalg.norm(grid.positions - 0.6, axis=1))[:4]
    near = grid.nearest(np.array([0.4, 0.4]))
    far = grid.nearest(np.array([-0.8, -0.8]))
    assert drive[near] > drive[far] > 0
    assert theta.max() <= params.context_gain
