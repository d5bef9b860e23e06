"""Property-based tests of the core: random grids, via points, starts and trajectories."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from srnn_drake.core.decoding import decode
from srnn_drake.core.grid import StateGrid
from srnn_drake.core.learning import dissonance, learn
from srnn_drake.core.params import LearnerParams, NetworkParams, PlannerParams
from srnn_drake.core.rejection import average_plan, select_samples
from srnn_drake.core.srnn import Srnn

SETTINGS = settings(max_examples=40, deadline=None)
EPS = 1e-9

coordinate = st.floats(-1.0, 1.0, allow_nan=False)
point = st.tuples(coordinate, coordinate).map(np.array)
grid_size = st.integers(3, 20)
seed = st.integers(0, 2 ** 32 - 1)


def trajectories(steps):
    """(steps + 1, 2) paths inside the workspace square."""
    return arrays(np.float64, (steps + 1, 2), elements=coordinate)


@st.composite
def experiences(draw):
    """A mental plan and an executed path of the same length, possibly stopped."""
    steps = draw(st.integers(2, 12))
    mental = draw(trajectories(steps))
    executed = draw(trajectories(steps))
    stop = draw(st.none() | st.integers(1, steps))
    if stop is not None:
        executed[stop:] = executed[stop - 1]
    return mental, executed, stop


def within_square(x):
    return bool(np.all(np.isfinite(x)) and np.all(np.abs(x) <= 1.0 + EPS))


@SETTINGS
@given(n=grid_size, via=point, start=point, rng_seed=seed,
       samples=st.integers(1, 8), steps=st.integers(2, 10),
       spiking=st.sampled_from(["wta", "bernoulli"]),
       start_mode=st.sampled_from(["nearest", "responsibility", "bilinear"]),
       method=st.sampled_from(["forward", "lookahead"]))
def test_plans_are_finite_and_stay_in_the_workspace(n, via, start, rng_seed, samples, steps,
                                                    spiking, start_mode, method):
    rng = np.random.default_rng(rng_seed)
    network = NetworkParams(grid_size=n, spiking=spiking)
    # The lookahead needs one spike per step; its horizon and temperature are given here
    # (their rules' bisection is tested in test_lookahead.py, and costs a second or so).
    planner = PlannerParams(samples=samples, steps=steps, start=start_mode,
                            method="forward" if spiking == "bernoulli" else method,
                            horizon=steps + 4, temperature=0.05)
    srnn = Srnn(network, planner, LearnerParams(), [via], rng)
    plan, raw, keep = srnn.plan(srnn.initial_weights(), start, 0, rng)
    assert raw.decoded.shape == (samples, steps + 1, 2)
    assert within_square(raw.decoded)
    assert plan.positions.shape == (steps + 1, 2) and within_square(plan.positions)
    np.testing.assert_array_equal(plan.positions[0], start)
    assert keep.any()
    if raw.spikes is not None:
        assert raw.spikes.min() >= 0 and raw.spikes.max() < n * n


@SETTINGS
@given(experience=experiences(), preset=st.sampled_from(["paper", "default"]),
       alpha_max=st.floats(0.01, 1.0), gating=st.sampled_from(["per_step", "segment_peak"]))
def test_dissonance_is_finite_and_within_zero_and_alpha_max(experience, preset, alpha_max,
                                                             gating):
    mental, executed, _ = experience
    params = LearnerParams(preset=preset, alpha_max=alpha_max,
                           threshold=min(0.03, alpha_max), gating=gating)
    alpha = dissonance(mental, executed, params)
    assert alpha.shape == (len(mental) - 1,)
    assert np.all(np.isfinite(alpha))
    assert np.all((alpha >= 0.0) & (alpha <= alpha_max))
    if gating == "per_step":
        assert np.all((alpha == 0.0) | (alpha >= params.threshold))
    # A perfectly executed plan causes no dissonance.
    assert not np.any(dissonance(mental, mental, params))


@SETTINGS
@given(experience=experiences(), n=grid_size, rng_seed=seed,
       preset=st.sampled_from(["paper", "default"]),
       replay_mode=st.sampled_from(["sampled", "expected"]),
       encoding=st.sampled_from(["categorical", "poisson"]))
def test_weight_changes_are_finite_sparse_and_local(experience, n, rng_seed, preset,
                                                    replay_mode, encoding):
    mental, executed, stop = experience
    grid = StateGrid(n)
    network = NetworkParams(grid_size=n)
    params = LearnerParams(preset=preset, replay_mode=replay_mode, encoding=encoding,
                           replays=5).resolved()
    result = learn(mental, executed, grid, network, params, np.random.default_rng(rng_seed),
                   stop)
    change = result.change
    assert np.all(np.isfinite(result.alpha)) and np.all(np.isfinite(change.delta))
    assert np.all(change.delta != 0.0)
    assert change.pre.shape == change.post.shape == change.delta.shape
    keys = change.pre.astype(np.int64) * grid.size + change.post
    assert np.unique(keys).size == keys.size  # one entry per weight
    if not result.learned:
        assert change.nnz == 0
        return
    # Sparse and local: every changed weight joins neurons within the
    # responsibility truncation of a point of either trajectory.
    width = (params.responsibility_width or network.recurrent_width) * grid.spacing
    reach = params.truncation * width + EPS
    points = np.vstack([mental, executed])
    distance = np.linalg.norm(grid.positions[:, None] - points[None], axis=-1).min(axis=1)
    assert np.all(distance[change.pre] <= reach) and np.all(distance[change.post] <= reach)
    if replay_mode == "sampled" and encoding == "categorical":
        assert change.nnz <= 2 * params.replays * (len(mental) - 1)
    weights = np.zeros((grid.size, grid.size))
    change.apply(weights)
    assert np.all(np.isfinite(weights))


@SETTINGS
@given(n=grid_size, rng_seed=seed, samples=st.integers(1, 6), length=st.integers(1, 12),
       width=st.floats(0.3, 5.0))
def test_decoded_positions_stay_in_the_workspace(n, rng_seed, samples, length, width):
    grid = StateGrid(n)
    rng = np.random.default_rng(rng_seed)
    spikes = rng.random((samples, length, grid.size)) < rng.random()  # some steps silent
    sums = spikes.astype(float) @ grid.positions
    counts = spikes.sum(axis=-1).astype(float)
    decoded = decode(sums, counts, width)
    assert decoded.shape == (samples, length, 2) and within_square(decoded)


@SETTINGS
@given(decoded=st.integers(1, 10).flatmap(
    lambda s: arrays(np.float64, (s, 5, 2), elements=coordinate)),
    angle=st.floats(1.0, 180.0), fraction=st.floats(0.01, 1.0))
def test_rejection_keeps_the_reference_and_averages_inside(decoded, angle, fraction):
    reference, keep = select_samples(decoded, angle, fraction)
    assert keep[reference] and keep.shape == (decoded.shape[0],)
    assert within_square(average_plan(decoded, keep))
