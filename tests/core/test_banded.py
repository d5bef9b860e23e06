"""Banded weights (issue 7): the same model as the dense reference, faster and smaller.

The representation is checked exactly (initial weights, learned changes,
incoming means, model files); the sampler statistically: its one-step
transition distribution against the exact softmax (including the far
bucket), and whole plans against the dense reference's on n = 15.
"""

import math

import numpy as np
import pytest

from srnn_drake.core.errors import ModelFileError
from srnn_drake.core.grid import StateGrid, banded_recurrent_weights, recurrent_weights
from srnn_drake.core.model_io import load_model, save_model
from srnn_drake.core.network import ContextTables, sample_segment
from srnn_drake.core.params import LearnerParams, NetworkParams, PlannerParams
from srnn_drake.core.srnn import Srnn
from srnn_drake.core.weights import (
    BandedWeights,
    as_storage,
    band_radius,
    incoming_mean_change,
    initial_tail,
    storage_of,
)

START = np.array([-0.6, -0.6])
TARGET = np.array([0.6, 0.6])


def chi2_upper(dof: int, z: float = 3.72) -> float:
    """Wilson-Hilferty chi-square quantile; z = 3.72 is the one-sided 1e-4 level."""
    a = 2.0 / (9.0 * dof)
    return dof * (1.0 - a + z * math.sqrt(a)) ** 3


def ks_two_sample(a: np.ndarray, b: np.ndarray) -> float:
    """Two-sample Kolmogorov-Smirnov statistic."""
    grid = np.sort(np.concatenate([a, b]))
    fa = np.searchsorted(np.sort(a), grid, side="right") / a.size
    fb = np.searchsorted(np.sort(b), grid, side="right") / b.size
    return float(np.abs(fa - fb).max())


def ks_critical(n: int, m: int, alpha: float = 1e-3) -> float:
    return math.sqrt(-0.5 * math.log(alpha / 2.0)) * math.sqrt((n + m) / (n * m))


def test_auto_storage_radius_and_tail():
    assert storage_of(NetworkParams(grid_size=15)) == "dense"
    assert storage_of(NetworkParams(grid_size=60)) == "banded"
    params = NetworkParams()
    radius = band_radius(params)
    assert radius == 8 and initial_tail(params, radius) <= 1e-3
    grid = StateGrid(15)
    banded = banded_recurrent_weights(grid, params)
    assert np.abs(banded.dense() - recurrent_weights(grid, params)).max() <= 1e-3
    assert banded.far == params.recurrent_offset


def test_changes_incoming_means_and_round_trip_match_dense():
    grid = StateGrid(20)
    params = NetworkParams(grid_size=20, weight_storage="banded")
    rng = np.random.default_rng(0)
    banded = banded_recurrent_weights(grid, params)
    dense = banded.dense()
    initial_banded, initial_dense = banded.copy(), dense.copy()
    pre = rng.choice(grid.size, 300)
    rows = np.clip(pre // 20 + rng.integers(-3, 4, 300), 0, 19)
    cols = np.clip(pre % 20 + rng.integers(-3, 4, 300), 0, 19)
    post = rows * 20 + cols
    keys = np.unique(pre * grid.size + post)
    pre, post = keys // grid.size, keys % grid.size
    delta = rng.normal(size=pre.size)
    far_pair = (np.array([0]), np.array([grid.size - 1]), np.array([0.5]))
    assert banded.add(pre, post, delta) == 0.0
    dense[pre, post] += delta
    np.testing.assert_allclose(banded.dense(), dense)
    np.testing.assert_allclose(incoming_mean_change(banded, initial_banded),
                               incoming_mean_change(dense, initial_dense), atol=1e-12)
    assert banded.add(*far_pair) == 0.5 and banded.dropped == 0.0  # kept as an extra pair
    dense[0, grid.size - 1] += 0.5
    np.testing.assert_allclose(banded.dense(), dense)
    assert banded.add(*far_pair) == 0.5 and banded.extra_delta.tolist() == [1.0]
    dense[0, grid.size - 1] += 0.5
    np.testing.assert_allclose(incoming_mean_change(banded, initial_banded),
                               incoming_mean_change(dense, initial_dense), atol=1e-12)
    np.testing.assert_allclose(np.exp(banded.values - banded.reference), banded.exp_values)
    again = BandedWeights.from_dense(banded.dense(), 20, banded.radius)
    assert again == banded and again.dropped == 0.0
    assert as_storage(dense, NetworkParams(grid_size=20, weight_storage="dense")) is dense


def test_model_files_banded_round_trip_and_dense_v1_files_still_load(tmp_path):
    params = NetworkParams(grid_size=20, weight_storage="banded")
    weights = banded_recurrent_weights(StateGrid(20), params)
    weights.values[3, 144] = -7.25  # slot 144: offset (0, 0)
    weights.add(np.array([0]), np.array([399]), np.array([-3.0]))  # an extra pair
    path = save_model(tmp_path / "b.npz", weights, params)
    loaded = load_model(path, 20).weights
    assert isinstance(loaded, BandedWeights) and loaded == weights
    # A format-1 file (dense weights, no storage field) loads and converts.
    dense = weights.dense()
    v1 = tmp_path / "v1.npz"
    np.savez(v1, magic=np.array("srnn_drake.model"), format_version=np.array(1),
             grid_size=np.array(20), weights=dense,
             network=np.array('{"grid_size": 20}'))
    old = load_model(v1, 20).weights
    np.testing.assert_array_equal(old, dense)
    assert as_storage(old, params) == weights
    bad = tmp_path / "bad.npz"
    np.savez(bad, magic=np.array("srnn_drake.model"), format_version=np.array(2),
             grid_size=np.array(20), weights=weights.values[:, :5], storage=np.array("banded"),
             band_radius=np.array(8), band_far=np.array(-2.0), band_dropped=np.array(0.0),
             band_extra_pre=np.zeros(0, int), band_extra_post=np.zeros(0, int),
             band_extra_delta=np.zeros(0),
             network=np.array('{"grid_size": 20}'))
    with pytest.raises(ModelFileError, match="banded weights of shape"):
        load_model(bad, 20)


def exact_one_step(dense: np.ndarray, theta: np.ndarray, rate: float, pre: int) -> np.ndarray:
    """P(post | pre) under WTA, averaged over the context spike patterns."""
    neurons = theta.shape[0]
    out = np.zeros(dense.shape[1])
    for index in range(2 ** neurons):
        y = (index >> np.arange(neurons)) & 1
        weight = np.prod(np.where(y == 1, rate, 1.0 - rate))
        u = dense[pre] + y @ theta
        p = np.exp(u - u.max())
        out += weight * p / p.sum()
    return out


@pytest.mark.parametrize("gain, radius", [(16.0, 0), (3.0, 2)])
def test_banded_sampler_draws_the_exact_transition_distribution(gain, radius):
    """One WTA step from a corner neuron: counts against the exact softmax (chi-square).

    With A = 3 and a radius of 2 spacings, ~half the mass lies in the far
    bucket, so the far path is exercised, not only the stencil.
    """
    params = NetworkParams(grid_size=9, recurrent_gain=gain, band_radius=radius,
                           weight_storage="banded", context_neurons=4, context_gain=2.0)
    grid = StateGrid(9)
    srnn = Srnn(params, PlannerParams(samples=20000, steps=2), LearnerParams(), [TARGET],
                np.random.default_rng(0))
    weights = srnn.initial_weights()
    weights.values[weights.values > 0] += np.random.default_rng(1).normal(
        0, 0.5, (weights.values > 0).sum())  # a "learned" band, not just the Gaussian
    weights.exp_values[:] = np.exp(weights.values - weights.reference)
    pre = grid.nearest(START)
    if radius:  # learned pairs outside the stencil: one suppressed, one boosted
        weights.add(np.full(4, pre), np.array([44, 62, 71, 80]),
                    np.array([3.0, 3.0, 3.0, -4.0]))
        assert weights.extra_delta.size == 4
    theta = srnn.context_weights[0]
    # Every chain from the nearest neuron ``pre`` (the exact one-step law below).
    samples = sample_segment(weights, grid, theta, START, params,
                             PlannerParams(samples=20000, steps=2, start="nearest"),
                             np.random.default_rng(2))
    counts = np.bincount(samples.spikes[:, 1], minlength=grid.size)
    expected = 20000 * exact_one_step(weights.dense(), theta, params.context_rate, pre)
    far = np.ones(grid.size, bool)
    far[weights.stencil.post[pre][weights.stencil.valid[pre]]] = False
    if radius:
        assert expected[far].sum() > 2000  # the far bucket carries real mass
    keep = expected >= 5
    pooled_obs = np.append(counts[keep], counts[~keep].sum())
    pooled_exp = np.append(expected[keep], expected[~keep].sum())
    chi2 = (((pooled_obs - pooled_exp) ** 2) / np.maximum(pooled_exp, 1e-12)).sum()
    assert chi2 < chi2_upper(len(pooled_obs) - 1), chi2


def plans(storage: str, seeds: range) -> tuple[np.ndarray, np.ndarray]:
    """Decoded plan ends and the step displacements of every spike, for many seeds."""
    network = NetworkParams(weight_storage=storage)
    ends, moves = [], []
    for seed in seeds:
        srnn = Srnn(network, PlannerParams(method="forward", route="average"), LearnerParams(), [TARGET],
                    np.random.default_rng(seed))
        weights = srnn.initial_weights()
        weights_trained = weights.copy()
        result = srnn.learn(*_experience(), np.random.default_rng(seed), 4)
        result.change.apply(weights_trained)
        for w in (weights, weights_trained):
            plan, samples, _ = srnn.plan(w, START, 0, np.random.default_rng(1000 + seed))
            ends.append(plan.positions[-1])
            rows, cols = np.divmod(samples.spikes, srnn.grid.n)
            moves.append(np.stack([np.diff(rows, axis=1), np.diff(cols, axis=1)], -1)
                         .reshape(-1, 2))
    return np.array(ends), np.concatenate(moves)


def _experience():
    plan = np.column_stack([np.linspace(-0.6, -0.1, 17), np.linspace(-0.6, -0.1, 17)])
    executed = plan.copy()
    executed[4:] = plan[3]
    return plan, executed


def test_banded_plans_match_the_dense_reference_on_15x15():
    """Plan ends (KS per axis) and spike step displacements (chi-square), dense vs banded.

    Untrained and trained (one collision experience) weights, 60 seeds each.
    """
    seeds = range(60)
    dense_ends, dense_moves = plans("dense", seeds)
    banded_ends, banded_moves = plans("banded", seeds)
    critical = ks_critical(len(dense_ends), len(banded_ends))
    for axis in range(2):
        assert ks_two_sample(dense_ends[:, axis], banded_ends[:, axis]) < critical
    keys = sorted({tuple(m) for m in dense_moves} | {tuple(m) for m in banded_moves})
    index = {k: i for i, k in enumerate(keys)}
    a = np.bincount([index[tuple(m)] for m in dense_moves], minlength=len(keys))
    b = np.bincount([index[tuple(m)] for m in banded_moves], minlength=len(keys))
    big = (a + b) >= 10
    a = np.append(a[big], a[~big].sum())
    b = np.append(b[big], b[~big].sum())
    total = a + b
    expected_a = total * a.sum() / total.sum()
    expected_b = total * b.sum() / total.sum()
    chi2 = (((a - expected_a) ** 2 / expected_a) + ((b - expected_b) ** 2 / expected_b)).sum()
    assert chi2 < chi2_upper(len(a) - 1), chi2
    # The test can fail: a different motion model (half the recurrent width) is caught.
    assert ks_two_sample(dense_ends[:, 0], _narrow_ends(seeds)) > critical


def _narrow_ends(seeds: range) -> np.ndarray:
    network = NetworkParams(weight_storage="banded", recurrent_width=1.0)
    ends = []
    for seed in seeds:
        srnn = Srnn(network, PlannerParams(method="forward", route="average"), LearnerParams(), [TARGET],
                    np.random.default_rng(seed))
        weights = srnn.initial_weights()
        for _ in range(2):
            plan, _, _ = srnn.plan(weights, START, 0, np.random.default_rng(1000 + seed))
            ends.append(plan.positions[-1, 0])
    return np.array(ends)


def test_same_seed_same_plan_on_banded_weights():
    network = NetworkParams(grid_size=30)
    srnn = Srnn(network, PlannerParams(method="forward", route="average"), LearnerParams(), [TARGET], np.random.default_rng(0))
    weights = srnn.initial_weights()
    assert isinstance(weights, BandedWeights)
    a, _, _ = srnn.plan(weights, START, 0, np.random.default_rng(7))
    b, _, _ = srnn.plan(weights, START, 0, np.random.default_rng(7))
    np.testing.assert_array_equal(a.positions, b.positions)


def test_context_tables_partition_and_drive():
    rng = np.random.default_rng(3)
    theta = rng.random((6, 50))
    tables = ContextTables.build(theta)
    pattern = rng.integers(0, 64, 7)
    y = (pattern[:, None] >> np.arange(6)) & 1
    np.testing.assert_allclose(tables.total(pattern), np.exp(y @ theta).sum(axis=1))
    posts = rng.integers(0, 51, (7, 9))
    drive = np.concatenate([np.exp(y @ theta), np.zeros((7, 1))], axis=1)
    np.testing.assert_allclose(tables.exp_drive(pattern, posts),
                               np.take_along_axis(drive, posts, axis=1))


def test_bernoulli_input_on_banded_weights_equals_the_dense_product():
    from srnn_drake.core.network import _banded_input
    params = NetworkParams(grid_size=20, weight_storage="banded")
    weights = banded_recurrent_weights(StateGrid(20), params)
    weights.add(np.array([5, 5]), np.array([399, 390]), np.array([-2.0, 1.0]))
    v = (np.random.default_rng(4).random((6, 400)) < 0.05).astype(float)
    v[0, 5] = 1.0
    np.testing.assert_allclose(_banded_input(weights, v), v @ weights.dense(), atol=1e-9)
