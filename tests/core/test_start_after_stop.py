"""planner.start_after_stop: the first plan after a safety stop does not start ahead of the tool."""

import numpy as np
import pytest

from srnn_drake.core.errors import ConfigError
from srnn_drake.core.grid import StateGrid
from srnn_drake.core.start import not_ahead, start_neurons
from srnn_drake.core.params import NetworkParams, PlannerParams
from srnn_drake.core.srnn import Srnn
from srnn_drake.core.params import LearnerParams

GRID = StateGrid(15)
NETWORK = NetworkParams()


def test_not_ahead_is_the_half_plane_behind_the_stopped_step():
    position = np.array([0.1, 0.1])
    mask = not_ahead(GRID, position, np.array([1.0, 0.0]))
    assert np.all(GRID.positions[mask, 0] <= 0.1)
    assert np.all(GRID.positions[~mask, 0] > 0.1)


def test_nearest_start_skips_the_neuron_ahead_of_a_stop():
    planner = PlannerParams(start_after_stop="not_ahead")
    # The nearest neuron (0, 0) lies ahead of the tool along the stopped step.
    position = np.array([-0.03, 0.01])
    ahead = np.array([1.0, 0.0])
    rng = np.random.default_rng(0)
    assert GRID.nearest(position) == GRID.nearest(np.zeros(2))
    first = start_neurons(GRID, position, NETWORK, planner, rng, ahead)
    chosen = GRID.positions[first[0]]
    assert (chosen - position) @ ahead <= 0.0
    np.testing.assert_allclose(chosen, [-GRID.spacing, 0.0], atol=1e-12)
    # No stop: the nearest neuron, as with "same".
    assert start_neurons(GRID, position, NETWORK, planner, rng, None)[0] == GRID.nearest(position)


def test_responsibility_start_draws_only_behind_the_stop():
    planner = PlannerParams(start="responsibility", start_after_stop="not_ahead", samples=400)
    position = np.array([0.0, 0.0])
    first = start_neurons(GRID, position, NETWORK, planner, np.random.default_rng(1),
                          np.array([0.0, -1.0]))
    assert np.all(GRID.positions[first, 1] >= 0.0)


@pytest.mark.parametrize("start", ["nearest", "responsibility"])
def test_same_ignores_the_stop_bit_identically(start):
    srnn = Srnn(NETWORK, PlannerParams(start=start, start_after_stop="same"), LearnerParams(),
                [[0.6, 0.6]], np.random.default_rng(0))
    weights = srnn.initial_weights()
    position = np.array([-0.03, 0.01])
    plain = srnn.plan(weights, position, 0, np.random.default_rng(5))[1]
    told = srnn.plan(weights, position, 0, np.random.default_rng(5),
                     stopped=np.array([1.0, 0.0]))[1]
    np.testing.assert_array_equal(plain.decoded, told.decoded)
    np.testing.assert_array_equal(plain.spikes, told.spikes)


def test_bad_value_is_rejected_naming_the_field():
    with pytest.raises(ConfigError, match="planner.start_after_stop"):
        PlannerParams(start_after_stop="behind").validate()


def test_a_lookahead_plan_after_a_stop_never_advances_past_the_stop():
    """The via point lies straight ahead of the stopped step: with "same" the plan heads
    there; with "not_ahead" no row gets ahead of the stop position along the step."""
    method = "lookahead"
    via, position, stopped = [[0.6, 0.0]], np.array([0.0, 0.0]), np.array([0.02, 0.0])
    advances = {}
    for mode in ("same", "not_ahead"):
        srnn = Srnn(NETWORK, PlannerParams(method=method, start_after_stop=mode),
                    LearnerParams(), via, np.random.default_rng(0))
        plan = srnn.plan(srnn.initial_weights(), position, 0, np.random.default_rng(3),
                         stopped=stopped)[0]
        advances[mode] = float(((plan.positions - position) @ stopped).max())
        assert plan.positions[0] == pytest.approx(position)
    assert advances["same"] > 0.05 * 0.02
    assert advances["not_ahead"] <= 1e-12


def test_the_plan_after_a_stop_never_enters_the_closed_neurons_ahead():
    """planner.close_after_stop: with the via point straight ahead, the chains of the plan
    right after a stop never spike in a neuron ahead of the stop within the closed radius;
    without it they go straight through; a plan without a stop is not affected."""
    via, position, stopped = [[0.6, 0.0]], np.array([0.0, 0.0]), np.array([0.02, 0.0])
    ahead = ~not_ahead(GRID, position, stopped)
    closed = ahead & (np.linalg.norm(GRID.positions - position, axis=1) <= 1.5 * GRID.spacing)
    visits = {}
    for radius in (0.0, 1.5):
        srnn = Srnn(NETWORK, PlannerParams(close_after_stop=radius), LearnerParams(), via,
                    np.random.default_rng(0))
        samples = srnn.plan(srnn.initial_weights(), position, 0, np.random.default_rng(3),
                            stopped=stopped)[1]
        visits[radius] = int(closed[samples.spikes[:, 1:]].sum())
        free = srnn.plan(srnn.initial_weights(), position, 0, np.random.default_rng(3))[1]
        visits[radius, "no stop"] = int(closed[free.spikes[:, 1:]].sum())
    assert visits[0.0] > 0 and visits[0.0, "no stop"] > 0
    assert visits[1.5] == 0
    assert visits[1.5, "no stop"] == visits[0.0, "no stop"]


def test_a_negative_closed_radius_is_rejected_naming_the_field():
    with pytest.raises(ConfigError, match="planner.close_after_stop"):
        PlannerParams(close_after_stop=-1.0).validate()
    with pytest.raises(ConfigError, match="planner.veto_arm"):
        PlannerParams(veto_arm="forever").validate()
