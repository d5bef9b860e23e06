import numpy as np
import pytest

from srnn_drake.core.errors import ConfigError
from srnn_drake.core.params import LearnerParams, NetworkParams, PlannerParams
from srnn_drake.core.srnn import Srnn

START = np.array([-0.6, -0.6])
TARGET = np.array([0.6, 0.6])


def make_srnn(seed=0, **network):
    return Srnn(NetworkParams(**network), PlannerParams(), LearnerParams(), [TARGET],
                np.random.default_rng(seed))


def segments_to_reach(seed, max_segments):
    srnn = make_srnn(seed)
    rng = np.random.default_rng(1000 + seed)
    weights = srnn.initial_weights()
    position = START
    for segment in range(1, max_segments + 1):
        plan, _, _ = srnn.plan(weights, position, 0, rng)
        position = plan.positions[-1]
        if np.linalg.norm(position - TARGET) < 0.1:
            return segment
    return None


def test_free_space_plans_reach_the_via_point():
    """From (-0.6,-0.6) to (0.6,0.6) (1.7 units) within 20 segments in >= 95% of 50 seeds."""
    results = [segments_to_reach(seed, max_segments=20) for seed in range(50)]
    reached = [r for r in results if r is not None]
    assert len(reached) >= 48, results
    # The plans are not teleporting: it takes several segments of ~0.3 units.
    assert np.median(reached) >= 3


def test_plan_starts_at_actual_position_and_moves_in_small_steps():
    srnn = make_srnn()
    plan, samples, keep = srnn.plan(srnn.initial_weights(), START + 0.01, 0,
                                    np.random.default_rng(3), start_time=2.0)
    count = srnn.planner.samples
    assert samples.decoded.shape == (count, 17, 2)
    assert samples.spikes.shape == (count, 17)
    np.testing.assert_allclose(samples.decoded[:, 0], np.tile(START + 0.01, (count, 1)))
    np.testing.assert_allclose(plan.positions[0], START + 0.01)
    assert plan.start_time == 2.0 and plan.end_time == pytest.approx(2.8)
    steps = np.linalg.norm(np.diff(samples.decoded, axis=1), axis=-1)
    assert steps.max() < 0.2
    assert 1 <= keep.sum() <= count


def test_same_seed_same_plan_different_seed_different_plan():
    srnn = make_srnn()
    w = srnn.initial_weights()
    a, _, _ = srnn.plan(w, START, 0, np.random.default_rng(7))
    b, _, _ = srnn.plan(w, START, 0, np.random.default_rng(7))
    c, _, _ = srnn.plan(w, START, 0, np.random.default_rng(8))
    np.testing.assert_array_equal(a.positions, b.positions)
    assert not np.array_equal(a.positions, c.positions)


def test_bernoulli_spiking_and_responsibility_start_run():
    srnn = Srnn(NetworkParams(grid_size=7, spiking="bernoulli", recurrent_gain=4.0,
                              recurrent_offset=-6.0),
                PlannerParams(samples=5, start="responsibility", method="forward"),
                LearnerParams(), [TARGET], np.random.default_rng(0))
    plan, samples, _ = srnn.plan(srnn.initial_weights(), START, 0, np.random.default_rng(1))
    assert samples.spikes is None
    assert np.all(np.isfinite(plan.positions))
    assert np.all(np.abs(samples.decoded) <= 1.0)


def test_the_lookahead_needs_one_spike_per_step():
    with pytest.raises(ConfigError, match="planner.method: lookahead.*network.spiking"):
        Srnn(NetworkParams(spiking="bernoulli"), PlannerParams(method="lookahead"),
             LearnerParams(), [TARGET], np.random.default_rng(0))
