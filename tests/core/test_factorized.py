"""The plane x depth factorized code (network.coding: plane_depth, core/factorized.py)."""

import itertools

import numpy as np
import pytest

from srnn_drake.core import lookahead
from srnn_drake.core.errors import ConfigError, ModelFileError
from srnn_drake.core.factorized import (FactorWeights, depth_responsibilities,
                                        expected_factor_change, factor_context,
                                        initial_factor_weights, next_state_distribution,
                                        sample_factor_chains)
from srnn_drake.core.grid import StateGrid, context_weights, initial_weights
from srnn_drake.core.lifelong import relaxation
from srnn_drake.core.model_io import load_model, save_model
from srnn_drake.core.params import LearnerParams, NetworkParams, PlannerParams
from srnn_drake.core.srnn import Srnn

PD = NetworkParams(coding="plane_depth")


def random_blocks(n: int, layers: int, rng: np.random.Generator) -> FactorWeights:
    p = n * n
    return FactorWeights(rng.normal(size=(p, p)), rng.normal(size=(layers, layers)),
                         rng.normal(size=(layers, p)), rng.normal(size=(p, layers)))


def softmax(x: np.ndarray) -> np.ndarray:
    e = np.exp(x - x.max())
    return e / e.sum()


def test_the_factorized_draw_is_the_joint_softmax_of_the_four_blocks():
    rng = np.random.default_rng(1)
    grid = StateGrid(3, 2)
    weights = random_blocks(3, 2, rng)
    theta = context_weights(rng.normal(0.0, 0.3, (3, 3)), grid, PD)
    dense = weights.dense()
    for pre, pattern in itertools.product(range(grid.size), itertools.product((0, 1), repeat=3)):
        joint = softmax(dense[pre] + np.array(pattern, float) @ theta)
        assert np.allclose(next_state_distribution(weights, theta, pre, np.array(pattern)),
                           joint, rtol=1e-12, atol=1e-15)


def test_the_sampler_draws_the_joint_distribution(chi2, chi2_upper):
    rng = np.random.default_rng(2)
    grid = StateGrid(3, 2)
    weights = random_blocks(3, 2, rng)
    theta = context_weights(rng.normal(0.0, 0.3, (3, 3)), grid, PD)
    rate, pre, draws = 0.6, 7, 40000
    exact = np.zeros(grid.size)
    for pattern in itertools.product((0, 1), repeat=3):
        y = np.array(pattern)
        chance = np.prod(np.where(y == 1, rate, 1.0 - rate))
        exact += chance * softmax(weights.dense()[pre] + y @ theta)
    spikes = sample_factor_chains(weights, theta, np.full(draws, pre), 1, rate, rng)
    counts = np.bincount(spikes[:, 1], minlength=grid.size)
    stat, dof = chi2(counts, draws * exact)
    assert stat < chi2_upper(dof)
    # A control: the same draw without the cross blocks is detected.
    plain = FactorWeights(weights.pp, weights.dd, 0 * weights.dp, 0 * weights.pd)
    control = sum(np.prod(np.where(np.array(y) == 1, rate, 1.0 - rate))
                  * softmax(plain.dense()[pre] + np.array(y) @ theta)
                  for y in itertools.product((0, 1), repeat=3))
    assert chi2(counts, draws * control)[0] > chi2_upper(dof)


def test_a_vertical_prism_is_exact_and_a_box_lags_one_step_only_diagonally():
    grid = StateGrid(7, 4)
    prior = initial_factor_weights(7, 4, PD)
    inside_plane = np.linalg.norm(grid.positions[:49, :2] - [0.1, 0.0], axis=1) < 0.4
    big = 50.0
    # The prism through every depth: the plane block alone, exactly.
    prism = prior.copy()
    prism.pp[:, inside_plane] -= big
    want = prior.dense() - big * np.tile(inside_plane, 4)[None, :]
    assert np.allclose(prism.dense(), want)
    # A box (the prism's cross-section at layers 1-2): the cross blocks.
    layers = np.array([False, True, True, False])
    box = prior.copy()
    box.dp[np.ix_(layers, inside_plane)] -= big
    box.pd[np.ix_(inside_plane, layers)] -= big
    inside = (layers[:, None] & inside_plane[None, :]).ravel()
    post, values = lookahead.kept_stencil(box, grid, lookahead.transition_cutoff(PD))
    _, before = lookahead.kept_stencil(prior, grid, lookahead.transition_cutoff(PD))
    pre = np.broadcast_to(np.arange(grid.size)[:, None], post.shape)
    live = post < grid.size
    entering = live & ~inside[pre] & np.append(inside, False)[post]
    blocked = np.zeros(post.shape, dtype=bool)
    blocked[live] = values[live] - before[live] <= -big
    a, b = box.split(pre)
    a2, b2 = box.split(np.where(live, post, 0))
    diagonal = ~inside_plane[a] & ~layers[b] & entering  # both (a', b) and (a, b') outside
    assert entering.sum() > 100 and diagonal.any()
    assert np.all(blocked[entering & ~diagonal]) and not np.any(blocked[diagonal])
    assert np.all(a2[diagonal] != a[diagonal]) and np.all(b2[diagonal] != b[diagonal])


def test_the_lookahead_reads_the_joint_weights_and_keeps_the_full_grids_ball():
    grid = StateGrid(5, 3)
    weights = random_blocks(5, 3, np.random.default_rng(3))
    cutoff = lookahead.transition_cutoff(PD)
    post, values = lookahead.kept_stencil(weights, grid, cutoff)
    _, dense = lookahead.kept_stencil(weights.dense(), grid, cutoff)
    assert np.array_equal(values, dense)
    # The factorized prior's own -10-nat rule keeps the same offsets as the full ball.
    prior = initial_factor_weights(15, 8, PD)
    radius, ball = lookahead._offsets(cutoff, 3)
    r = np.arange(-radius, radius + 1)
    dz, dy, dx = (a.ravel() for a in np.meshgrid(r, r, r, indexing="ij"))
    centre = (4 * 15 + 7) * 15 + 7  # layer 4, row 7, col 7
    odds = prior.joint(centre, centre + dz * 225 + dy * 15 + dx) - prior.joint(centre, centre)
    assert np.array_equal(odds >= -lookahead.CUTOFF_NATS, ball)


def test_each_block_update_is_the_full_grids_update_summed_over_the_other_population():
    rng = np.random.default_rng(4)
    grid = StateGrid(5, 4)
    width = 1.5 * grid.spacing
    points = np.column_stack([rng.uniform(-0.8, 0.8, (6, 2)), rng.uniform(-0.3, 0.3, 6)])
    plane = StateGrid(5).responsibilities(points[:, :2], width)
    depth = depth_responsibilities(points[:, 2], grid.depth_axis, width, np.inf)
    full = grid.responsibilities(points, width)
    # The 3-D Gaussian is the product of its plane and depth factors.
    assert np.allclose(full, (depth[:, :, None] * plane[:, None, :]).reshape(6, -1))
    rate = rng.uniform(0.0, 1.0, 5)
    change = expected_factor_change([plane], [depth], [rate], (-1.0,), (1.0,) * 4, 3)
    joint = -3 * (rate[:, None] * full[:-1]).T @ full[1:]  # (K, K): [(b, a), (b', a')]
    joint = joint.reshape(4, 25, 4, 25)
    assert np.allclose(change.pp, joint.sum(axis=(0, 2)))
    assert np.allclose(change.dd, joint.sum(axis=(1, 3)))
    assert np.allclose(change.dp, joint.sum(axis=(1, 2)))
    assert np.allclose(change.pd, joint.sum(axis=(0, 3)))


def test_relaxation_relaxes_every_target_exactly_at_the_rate():
    rng = np.random.default_rng(5)
    grid = StateGrid(5, 3)
    prior = initial_factor_weights(5, 3, PD)
    weights = prior.copy()
    for block in weights.blocks():
        block += rng.normal(size=block.shape)
    targets = np.zeros(grid.size, dtype=bool)
    targets[[3, 40]] = True
    change = relaxation(weights, prior, targets, 0.25)
    after = weights.copy()
    change.apply(after)
    gap = prior.dense() - weights.dense()
    assert np.allclose((prior.dense() - after.dense())[:, targets], 0.75 * gap[:, targets])


def test_a_run_of_the_factorized_code_plans_learns_and_round_trips(tmp_path):
    via = [[-0.6, -0.6, -0.3], [0.6, 0.6, 0.3]]
    learner = LearnerParams()
    for method in ("forward", "lookahead"):
        srnn = Srnn(PD, PlannerParams(samples=8, method=method), learner, via,
                    np.random.default_rng(0), 0.1, 1.0)
        weights = srnn.initial_weights()
        assert isinstance(weights, FactorWeights) and weights.shape == (1800, 1800)
        plan, samples, _ = srnn.plan(weights, np.array([-0.6, -0.6, -0.3]), 1,
                                     np.random.default_rng(1))
        assert plan.positions.shape == (17, 3) and np.all(np.isfinite(plan.positions))
    executed = np.repeat(plan.positions[3:4], 17, axis=0)
    executed[:4] = plan.positions[:4]
    result = srnn.learn(plan.positions, executed, np.random.default_rng(2), stop_step=3)
    assert result.learned and result.change.nnz > 0
    result.change.apply(weights)
    assert weights.finite() and weights != srnn.initial_weights()
    path = save_model(tmp_path / "m.npz", weights, PD, None, srnn.grid.dims)
    assert load_model(path, 15, srnn.grid.dims).weights == weights
    np.savez(tmp_path / "bad.npz", **{**dict(np.load(path)), "factor_dd": np.zeros((2, 2))})
    with pytest.raises(ModelFileError, match="factor_dd"):
        load_model(tmp_path / "bad.npz", 15, srnn.grid.dims)


def test_the_factorized_code_is_3d_only_and_wta_only():
    with pytest.raises(ConfigError, match="network.coding: plane_depth needs a 3-D"):
        Srnn(PD, PlannerParams(method="forward"), LearnerParams(), [[0.0, 0.0]],
             np.random.default_rng(0))
    with pytest.raises(ConfigError, match="replay_mode: sampled"):
        Srnn(PD, PlannerParams(method="forward"), LearnerParams(preset="paper"),
             [[0.0, 0.0, 0.0]], np.random.default_rng(0), depth=1.0)
    with pytest.raises(ConfigError, match="network.coding"):
        NetworkParams(coding="axes").validate()
    with pytest.raises(ConfigError, match="spiking: wta"):
        NetworkParams(coding="plane_depth", spiking="bernoulli").validate()
    grid = StateGrid(5, 3)
    theta = context_weights(np.zeros((2, 3)), grid, PD)
    assert isinstance(initial_weights(grid, PD), FactorWeights)
    # Additive: theta[:, b P + a] = theta_p[a] + theta_d[b].
    t = theta.reshape(2, 3, 25)
    assert np.allclose(t - t[:, :1, :] - t[:, :, :1] + t[:, :1, :1], 0.0)
    assert np.allclose(theta, factor_context(np.zeros((2, 3)), grid.positions[:25, :2],
                                             grid.depth_axis, PD))
