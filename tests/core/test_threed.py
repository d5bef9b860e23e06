"""The network in 3-D (issue 25): grid, context, storage, regions, lookahead, learning."""

import itertools

import numpy as np
import pytest

from srnn_drake.core import lookahead
from srnn_drake.core.errors import ConfigError
from srnn_drake.core.grid import StateGrid, depth_layers, initial_weights, make_grid
from srnn_drake.core.learning import learn
from srnn_drake.core.params import LearnerParams, NetworkParams, PlannerParams
from srnn_drake.core.rejection import pass_directions, regions, same_side
from srnn_drake.core.srnn import Srnn
from srnn_drake.core.weights import storage_of


def test_a_3d_grid_orders_neurons_layer_row_column_at_the_plane_spacing():
    grid = StateGrid(15, 8)
    assert grid.dims == (15, 15, 8) and grid.shape == (8, 15, 15) and grid.size == 1800
    assert grid.dim == 3 and grid.positions.shape == (1800, 3)
    # k = (layer * n + row) * n + col at (x_col, y_row, z_layer).
    k = (3 * 15 + 4) * 15 + 5
    spacing = 2.0 / 14
    assert np.allclose(grid.positions[k], [-1 + 5 * spacing, -1 + 4 * spacing,
                                           (3 - 3.5) * spacing])
    assert np.array_equal(grid.nearest(grid.positions), np.arange(1800))
    assert np.allclose(np.diff(np.unique(grid.positions[:, 2])), spacing)


def test_the_depth_rule_fits_the_workspace_depth_at_the_plane_spacing():
    net = NetworkParams()
    assert depth_layers(net, 0.0) == 0 and make_grid(net).dim == 2
    assert depth_layers(net, 1.0) == 8  # 1.0 / (2 / 14) = 7 spacings
    assert depth_layers(net, 0.5) == 5
    assert depth_layers(NetworkParams(depth_size=4), 1.0) == 4
    with pytest.raises(ConfigError, match="network.depth_size"):
        NetworkParams(depth_size=1).validate()


def test_auto_storage_is_dense_in_3d_and_banded_is_refused():
    """17^3 = 4913 stencil slots per neuron exceed the 1800 neurons of 15 x 15 x 8."""
    assert storage_of(NetworkParams(), 3) == "dense"
    assert storage_of(NetworkParams(grid_size=30), 2) == "banded"
    assert storage_of(NetworkParams(grid_size=30), 3) == "dense"
    with pytest.raises(ConfigError, match="2-D only"):
        storage_of(NetworkParams(weight_storage="banded"), 3)


def test_trilinear_weights_sum_to_one_and_average_to_the_point():
    grid = StateGrid(5, 3)
    rng = np.random.default_rng(0)
    for point in rng.uniform(grid.lower, grid.positions.max(axis=0), (20, 3)):
        w = grid.bilinear(point)
        assert np.isclose(w.sum(), 1.0) and np.count_nonzero(w) <= 8
        assert np.allclose(w @ grid.positions, point)


def test_near_holds_every_neuron_within_the_radius():
    grid = StateGrid(9, 5)
    points = np.array([[0.1, -0.3, 0.2], [0.4, -0.1, 0.0]])
    near = grid.near(points, 0.3)
    d = np.linalg.norm(grid.positions[:, None] - points[None], axis=2).min(axis=1)
    assert set(np.flatnonzero(d <= 0.3)) <= set(near)
    assert np.all(np.diff(near) > 0)


def test_initial_weights_in_3d_are_the_gaussian_of_3d_distance():
    net = NetworkParams(grid_size=5)
    grid = StateGrid(5, 3)
    w = initial_weights(grid, net)
    d2 = ((grid.positions[:, None] - grid.positions[None]) ** 2).sum(-1)
    sigma = net.recurrent_width * grid.spacing
    assert np.allclose(w, net.recurrent_gain * np.exp(-d2 / (2 * sigma ** 2))
                       + net.recurrent_offset)


def test_regions_are_26_connected_in_3d():
    mask = np.zeros((3, 4, 4), dtype=bool)
    mask[0, 0, 0] = mask[1, 1, 1] = True  # diagonal neighbours: one region
    mask[2, 3, 3] = True                  # apart: another
    found = regions(mask.ravel(), (3, 4, 4))
    assert sorted(len(r) for r in found) == [1, 2]


def test_the_3d_stencil_holds_exactly_the_neurons_within_the_cutoff():
    grid = StateGrid(6, 4)
    post, values = lookahead.kept_stencil(np.zeros((grid.size, grid.size)), grid, 2.8)
    for k in (0, 77, grid.size - 1):
        d = np.linalg.norm(grid.positions - grid.positions[k], axis=1) / grid.spacing
        assert set(post[k][post[k] < grid.size]) == set(np.flatnonzero(d <= 2.8 + 1e-9))
        assert post[k][post.shape[1] // 2] == k  # the centre slot stays put
    assert np.all(np.isinf(values[post == grid.size]))


def test_backward_messages_are_exact_on_a_small_3d_grid(chi2, chi2_upper):
    """A 3 x 3 x 2 network, all transitions kept: the chains' marginals and samples
    against the enumeration of all 18^3 paths."""
    rng = np.random.default_rng(0)
    grid = StateGrid(3, 2)
    size = grid.size
    weights = rng.normal(0.0, 1.0, (size, size))
    log_phi = lookahead.task_log_factor(rng.normal(0.0, 1.0, (2, size)), 0.8)
    table = lookahead.transitions(weights, grid, cutoff=3.0)
    dense = np.zeros((size, size + 1))
    np.put_along_axis(dense, table.post, table.prob, axis=1)
    first, horizon, steps, temperature = 4, 3, 2, 1.0
    exact = np.zeros((size, size))
    for path in itertools.product(range(size), repeat=horizon):
        p, previous = 1.0, first
        for k in path:
            p *= dense[previous, k] * np.exp(temperature * log_phi[k])
            previous = k
        exact[path[:steps]] += p
    exact /= exact.sum()
    beta = lookahead.backward_messages(table, log_phi, horizon, steps, temperature)
    marginals = lookahead.forward_marginals(table, beta, first)
    assert np.allclose(marginals[1], exact.sum(axis=1))
    assert np.allclose(marginals[2], exact.sum(axis=0))
    draws = 20000
    spikes = lookahead.sample_chains(table, beta, np.full(draws, first),
                                     np.random.default_rng(1))
    codes = spikes[:, 1] * size + spikes[:, 2]
    stat, dof = chi2(np.bincount(codes, minlength=size * size), draws * exact.ravel())
    assert stat < chi2_upper(dof), (stat, dof)


def test_pass_directions_and_same_side_split_samples_around_a_region_in_depth():
    t = np.linspace(0.0, 1.0, 9)
    line = np.column_stack([-0.5 + t, np.zeros_like(t), np.zeros_like(t)])
    bump = np.sin(np.pi * t)[:, None]
    front = line + 0.3 * bump * np.array([0.0, 0.0, -1.0])
    behind = line + 0.3 * bump * np.array([0.0, 0.0, 1.0])
    above = line + 0.3 * bump * np.array([0.0, 1.0, 0.0])
    decoded = np.stack([front] * 5 + [behind] * 3 + [above])
    way = pass_directions(decoded, np.zeros(3))
    assert np.allclose(way[0], [0, 0, -1]) and np.allclose(way[-1], [0, 1, 0])
    # Opposite sides split; a pass at right angles (above) averages with either
    # without cutting through, and goes with the larger group.
    keep = same_side(decoded, [np.zeros((1, 3))], reach=0.5)
    assert keep.tolist() == [True] * 5 + [False] * 3 + [True]


def test_a_3d_network_plans_toward_its_via_point_and_learns_locally():
    net = NetworkParams(grid_size=9)
    planner = PlannerParams(samples=20)
    via = [[0.6, 0.0, 0.2], [-0.6, 0.0, -0.2]]
    srnn = Srnn(net, planner, LearnerParams(), via, np.random.default_rng(0), depth=0.5)
    assert srnn.grid.dims == (9, 9, 3) and srnn.context_positions[0].shape == (8, 3)
    weights = srnn.initial_weights()
    start = np.array([-0.6, 0.0, -0.2])
    plan, samples, keep = srnn.plan(weights, start, 0, np.random.default_rng(1))
    assert plan.positions.shape == (17, 3) and np.array_equal(plan.positions[0], start)
    # Toward the via point: closer at the end than at the start.
    assert (np.linalg.norm(plan.positions[-1] - via[0])
            < np.linalg.norm(start - via[0]) - 0.1)
    # A stop halfway: the executed path holds; the change lands around the stop.
    executed = plan.positions.copy()
    executed[8:] = executed[8]
    result = srnn.learn(plan.positions, executed, np.random.default_rng(2), stop_step=8)
    assert result.learned and result.change.nnz > 0
    posts = srnn.grid.positions[result.change.post[result.change.delta < 0]]
    assert np.linalg.norm(posts.mean(axis=0) - executed[8]) < 0.5


def test_learning_in_3d_rejects_2d_trajectories():
    grid = StateGrid(5, 3)
    with pytest.raises(ValueError):
        learn(np.zeros((5, 2)), np.zeros((5, 3)), grid, NetworkParams(grid_size=5),
              LearnerParams(), np.random.default_rng(0))


def test_the_dimension_rule_keeps_one_experience_as_strong_as_in_2d():
    """The largest per-transition change of the same stopped straight segment: 3-D with
    ``dimension_rule: peak`` near the 2-D one, without it about 2 pi w^2 = 14 times weaker."""
    steps = 16
    xy = np.column_stack([np.full(steps + 1, 0.3), np.linspace(-0.5, 0.1, steps + 1)])
    executed = xy.copy()
    executed[4:] = xy[3] + 0.5 * (xy[4] - xy[3])
    peaks = {}
    for dim, rule in ((2, "peak"), (3, "peak"), (3, "none")):
        grid = StateGrid(15, 8 if dim == 3 else 0)
        lift = (lambda a: a) if dim == 2 else (lambda a: np.column_stack([a, np.zeros(len(a))]))
        change = learn(lift(xy), lift(executed), grid, NetworkParams(),
                       LearnerParams(dimension_rule=rule), np.random.default_rng(0),
                       stop_step=4).change
        peaks[dim, rule] = np.abs(change.delta).max()
    assert 0.5 < peaks[3, "peak"] / peaks[2, "peak"] < 2.0
    assert 8.0 < peaks[2, "peak"] / peaks[3, "none"] < 25.0
