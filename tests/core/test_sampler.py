"""The dense WTA sampler (issue 15) draws exactly softmax(w[z] + theta^T y).

The two-level inverse-CDF sampler consumes the random stream differently
from the Gumbel-max reference, so it is checked statistically: one step
from every neuron of a learned-looking 15 x 15 network, counts against the
exact transition distribution (chi-square at the 1e-4 level), with a control
showing the same test rejects the model with its context drive halved.
"""

import numpy as np
import pytest

from srnn_drake.core import network
from srnn_drake.core.decoding import causal_kernel, decode
from srnn_drake.core.params import LearnerParams, NetworkParams, PlannerParams
from srnn_drake.core.srnn import Srnn

TARGET = np.array([0.6, 0.6])
DRAWS_PER_NEURON = 400


def transition(weights: np.ndarray, theta: np.ndarray, rate: float) -> np.ndarray:
    """P(post | pre) (K, K) under WTA, averaged over every context spike pattern."""
    neurons = theta.shape[0]
    out = np.zeros(weights.shape)
    for index in range(2 ** neurons):
        y = (index >> np.arange(neurons)) & 1
        u = weights + y @ theta
        p = np.exp(u - u.max(axis=1, keepdims=True))
        out += np.prod(np.where(y == 1, rate, 1.0 - rate)) * p / p.sum(axis=1, keepdims=True)
    return out


def learned_network(spread_entry: float | None = None):
    """A 15 x 15 dense network whose weights look learned (noise, a suppressed patch)."""
    params = NetworkParams(grid_size=15)
    srnn = Srnn(params, PlannerParams(), LearnerParams(), [TARGET], np.random.default_rng(0))
    weights = srnn.initial_weights()
    weights = weights + np.random.default_rng(1).normal(0.0, 1.0, weights.shape)
    weights[:, 100:110] -= 6.0  # an inhibited region, as after collisions
    if spread_entry is not None:
        weights[3, 4] = spread_entry  # beyond DENSE_TABLE_SPREAD: the Gumbel reference
    return srnn, weights


def one_step_counts(sampler, srnn, weights, seed=2):
    """Counts of (pre, post) after one step from every neuron, DRAWS_PER_NEURON each."""
    size = srnn.grid.size
    first = np.repeat(np.arange(size), DRAWS_PER_NEURON)
    spikes = sampler(weights, srnn.context_weights[0], first, 2,
                     srnn.network.context_rate, np.random.default_rng(seed))
    return np.bincount(first * size + spikes[:, 1], minlength=size * size).reshape(size, size)


def dense(weights, theta, first, steps, rate, rng, tables=None):
    return network._dense_wta(weights, theta, first, steps, rate, 15, rng, tables)


@pytest.mark.parametrize("tables", [False, True])
def test_dense_sampler_draws_the_exact_transition_distribution(tables, chi2, chi2_upper):
    """Every row of the learned network: chi-square of all (pre, post) cells and of post.

    ``tables``: exp(ctx) from the cached ContextTables (as ``Srnn.plan``
    passes them) or computed for the distinct patterns drawn.
    """
    srnn, weights = learned_network()
    cached = srnn.context_tables(0) if tables else None
    counts = one_step_counts(lambda *a: dense(*a, tables=cached), srnn, weights)
    exact = transition(weights, srnn.context_weights[0], srnn.network.context_rate)
    expected = DRAWS_PER_NEURON * exact
    stat, dof = chi2(counts.ravel(), expected.ravel())
    assert stat < chi2_upper(dof), (stat, dof)
    # The post-synaptic marginal (where the chain goes), the test's most sensitive view.
    stat, dof = chi2(counts.sum(axis=0), expected.sum(axis=0))
    assert stat < chi2_upper(dof), (stat, dof)
    # Control: the same test rejects a model whose context drive is half as strong, so
    # a sampler with that error would fail it.
    wrong = DRAWS_PER_NEURON * transition(weights, 0.5 * srnn.context_weights[0],
                                          srnn.network.context_rate)
    stat, dof = chi2(counts.ravel(), wrong.ravel())
    assert stat > chi2_upper(dof), (stat, dof)


def test_beyond_the_table_spread_the_gumbel_reference_draws_it(monkeypatch, chi2, chi2_upper):
    calls = []
    gumbel = network._gumbel_wta
    monkeypatch.setattr(network, "_gumbel_wta", lambda *a: calls.append(1) or gumbel(*a))
    srnn, weights = learned_network(spread_entry=-800.0)
    counts = one_step_counts(dense, srnn, weights)
    assert calls == [1] and counts[3, 4] == 0
    expected = DRAWS_PER_NEURON * transition(weights, srnn.context_weights[0],
                                             srnn.network.context_rate)
    stat, dof = chi2(counts.sum(axis=0), expected.sum(axis=0))
    assert stat < chi2_upper(dof), (stat, dof)


@pytest.mark.parametrize("weights", ["initial", "learned"])
def test_dense_and_gumbel_samplers_agree_over_whole_segments(weights, chi2_upper):
    """Per-step spike positions over 16 steps: the new sampler against the Gumbel reference."""
    srnn, learned = learned_network()
    w = srnn.initial_weights() if weights == "initial" else learned
    first = np.full(4000, srnn.grid.nearest(np.array([-0.6, -0.6])))
    theta, rate = srnn.context_weights[0], srnn.network.context_rate
    a = dense(w, theta, first, 16, rate, np.random.default_rng(3))
    b = network._gumbel_wta(w, theta, first, 16, rate, np.random.default_rng(4))
    for t in (1, 4, 16):  # two-sample chi-square on the neuron occupied at step t
        ca = np.bincount(a[:, t], minlength=srnn.grid.size)
        cb = np.bincount(b[:, t], minlength=srnn.grid.size)
        keep = (ca + cb) >= 10
        stat = (((ca[keep] - cb[keep]) ** 2) / (ca[keep] + cb[keep])).sum()
        assert stat < chi2_upper(int(keep.sum()) - 1), (t, stat)


def test_wta_decoding_is_decode_bit_for_bit():
    srnn, weights = learned_network()
    start = np.array([-0.55, -0.6])
    samples = network.sample_segment(weights, srnn.grid, srnn.context_weights[0], start,
                                     srnn.network, srnn.planner, np.random.default_rng(5))
    history = len(causal_kernel(srnn.network.decode_width)) - 1
    sums = np.concatenate([np.broadcast_to(start, (samples.spikes.shape[0], history, 2)),
                           srnn.grid.positions[samples.spikes]], axis=1)
    sums[:, history] = start
    reference = decode(sums, np.ones(sums.shape[:2]), srnn.network.decode_width)[:, history:]
    reference[:, 0] = start
    np.testing.assert_array_equal(samples.decoded, reference)


def test_large_dense_grids_exponentiate_row_by_row_and_stay_exact(chi2, chi2_upper):
    """K = 900 > S * T: exp of the gathered rows per step; one pre neuron, 24 000 draws."""
    params = NetworkParams(grid_size=30, weight_storage="dense")
    srnn = Srnn(params, PlannerParams(), LearnerParams(), [TARGET], np.random.default_rng(0))
    weights = srnn.initial_weights() + np.random.default_rng(1).normal(0.0, 1.0, (900, 900))
    theta, rate, pre = srnn.context_weights[0], params.context_rate, 31
    rng = np.random.default_rng(2)
    draws = np.concatenate([
        network._dense_wta(weights, theta, np.full(200, pre), 2, rate, 30, rng)[:, 1]
        for _ in range(120)])
    expected = draws.size * transition(weights[pre:pre + 1], theta, rate)[0]
    stat, dof = chi2(np.bincount(draws, minlength=900), expected)
    assert stat < chi2_upper(dof), (stat, dof)
