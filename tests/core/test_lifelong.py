"""Progress-gated forgetting (core/lifelong.py) and the A* baseline's clear-on-stall."""

import re

import numpy as np
import pytest

from srnn_drake.core.astar import AstarParams, OccupancyGrid
from srnn_drake.core.errors import ConfigError
from srnn_drake.core.grid import StateGrid, banded_recurrent_weights, recurrent_weights
from srnn_drake.core.lifelong import StopMemory, forgetting, forgotten_neurons, relaxation
from srnn_drake.core.params import LearnerParams, NetworkParams
from srnn_drake.core.weights import BandedWeights

NETWORK = NetworkParams()
GRID = StateGrid(NETWORK.grid_size)
ON = dict(preset="lifelong", forget_rate=0.1, forget_after=10.0, forget_spare=1.5)


def trained(rng_seed=0):
    """The prior and a copy inhibited on a random set of pairs."""
    w0 = recurrent_weights(GRID, NETWORK)
    w = w0.copy()
    rng = np.random.default_rng(rng_seed)
    w[rng.integers(0, GRID.size, 400), rng.integers(0, GRID.size, 400)] -= 3.0
    return w0, w


def test_forgotten_neurons_spare_those_near_stops():
    assert forgotten_neurons(GRID, np.zeros((0, 2)), 0.2).all()
    assert forgotten_neurons(GRID, [[0.0, 0.0]], 0.0).all()
    mask = forgotten_neurons(GRID, [[0.0, 0.0], [0.5, 0.5]], 0.2)
    distance = np.minimum(np.linalg.norm(GRID.positions, axis=1),
                          np.linalg.norm(GRID.positions - 0.5, axis=1))
    np.testing.assert_array_equal(mask, distance > 0.2)
    assert 0 < (~mask).sum() < 20


def test_relaxation_moves_targets_incoming_weights_toward_the_prior():
    w0, w = trained()
    targets = GRID.positions[:, 0] > 0.0
    before = w.copy()
    relaxation(w, w0, targets, 0.25).apply(w)
    np.testing.assert_allclose(w[:, targets], before[:, targets]
                               + 0.25 * (w0[:, targets] - before[:, targets]))
    np.testing.assert_array_equal(w[:, ~targets], before[:, ~targets])
    relaxation(w, w0, np.ones(GRID.size, bool), 1.0).apply(w)
    np.testing.assert_allclose(w, w0)


def test_banded_relaxation_equals_the_dense_one():
    w0, w = trained()
    b0 = banded_recurrent_weights(GRID, NETWORK)
    radius = b0.radius
    b = BandedWeights.from_dense(w, GRID.n, radius, tolerance=0.0)
    b0 = BandedWeights.from_dense(w0, GRID.n, radius, tolerance=0.0)
    targets = GRID.positions[:, 1] < 0.3
    relaxation(b, b0, targets, 0.3).apply(b)
    relaxation(w, w0, targets, 0.3).apply(w)
    np.testing.assert_allclose(b.dense(), w, atol=1e-12)


def test_forgetting_waits_for_a_stall_and_spares_stops_but_not_the_goal():
    w0, w = trained()
    params = LearnerParams(**ON)
    stops = np.array([[0.0, 0.0]])
    assert forgetting(w, w0, GRID, params, stops, stalled_for=9.9).nnz == 0
    change = forgetting(w, w0, GRID, params, stops, stalled_for=10.0)
    assert change.nnz > 0
    spared = ~forgotten_neurons(GRID, stops, 1.5 * GRID.spacing)
    assert not np.isin(change.post, np.nonzero(spared)[0]).any()
    goal = forgetting(w, w0, GRID, LearnerParams(**ON, forget_goal=1.5), stops, 10.0,
                      goal=np.zeros(2))
    assert np.isin(goal.post, np.nonzero(spared)[0]).any()
    # The spared radius shrinks to nothing over forget_spare_for more seconds.
    late = forgetting(w, w0, GRID, LearnerParams(**ON, forget_spare_for=5.0), stops, 15.0)
    assert late.nnz == relaxation(w, w0, np.ones(GRID.size, bool), 0.1).nnz
    assert forgetting(w, w0, GRID, LearnerParams(), stops, 1e9).nnz == 0


def test_stop_memory():
    memory = StopMemory()
    assert memory.as_array().shape == (0, 2)
    memory.add([0.1, 0.2])
    memory.add(np.array([0.3, 0.4]))
    np.testing.assert_array_equal(memory.as_array(), [[0.1, 0.2], [0.3, 0.4]])


def test_forgetting_switches_are_off_in_paper_and_default_and_validated():
    for preset in ("paper", "default"):
        resolved = LearnerParams(preset=preset).resolved()
        assert (resolved.forget_rate, resolved.forget_after, resolved.forget_spare,
                resolved.forget_spare_for, resolved.forget_goal) == (0, 0, 0, 0, 0)
    lifelong = LearnerParams(preset="lifelong").resolved()
    assert lifelong.forget_rate > 0 and lifelong.eta == LearnerParams().resolved().eta
    for field, bad, message in (("forget_rate", 1.5, "learner.forget_rate must be in [0, 1]"),
                                ("forget_after", -1.0, "learner.forget_after must be >= 0"),
                                ("forget_spare", -1.0, "learner.forget_spare must be >= 0"),
                                ("forget_spare_for", -1.0, "learner.forget_spare_for"),
                                ("forget_goal", -1.0, "learner.forget_goal must be >= 0")):
        with pytest.raises(ConfigError, match=re.escape(message)):
            LearnerParams(**{field: bad}).validate()


def test_astar_clears_its_marks_once_per_stall_period():
    grid = OccupancyGrid(AstarParams(clear_after=10.0), tool_radius=0.03)
    grid.mark_contact(np.zeros(2), np.array([1.0, 0.0]))
    assert not grid.clear_if_stalled(9.0) and grid.blocked.any()
    assert grid.clear_if_stalled(10.0) and not grid.blocked.any()
    grid.mark_contact(np.zeros(2))
    assert not grid.clear_if_stalled(15.0) and grid.blocked.any()
    assert grid.clear_if_stalled(20.0) and not grid.blocked.any()
    assert not grid.clear_if_stalled(2.0)   # progress: a new stall starts
    assert grid.clear_if_stalled(10.5)
    never = OccupancyGrid(AstarParams(), tool_radius=0.03)
    never.mark_contact(np.zeros(2))
    assert not never.clear_if_stalled(1e6) and never.blocked.any()
    with pytest.raises(ConfigError, match="astar.clear_after must be >= 0"):
        AstarParams(clear_after=-1.0).validate()


def test_outcome_dissonance_restores_only_around_the_active_via_point():
    from srnn_drake.core.lifelong import outcome_dissonance, outcome_restoration

    assert outcome_dissonance(5.0, 10.0) == 0.0
    assert outcome_dissonance(15.0, 10.0) == pytest.approx(0.5)
    assert outcome_dissonance(40.0, 10.0) == 1.0
    w0, w = trained()
    goal = np.array([0.6, 0.6])
    on = LearnerParams(outcome_rate=0.1, outcome_after=10.0, outcome_radius=1.5)
    off = LearnerParams(preset="inhibit_only")
    assert outcome_restoration(w, w0, GRID, off, 100.0, goal).nnz == 0
    assert outcome_restoration(w, w0, GRID, on, 10.0, goal).nnz == 0
    change = outcome_restoration(w, w0, GRID, on, 15.0, goal)
    near = np.linalg.norm(GRID.positions - goal, axis=1) <= 1.5 * GRID.spacing
    dense = change.dense()
    assert change.nnz > 0 and not dense[:, ~near].any()
    np.testing.assert_allclose(dense[:, near], 0.05 * (w0 - w)[:, near])
    for field, bad, message in (("outcome_rate", 1.5, "learner.outcome_rate must be in [0, 1]"),
                                ("outcome_after", 0.0, "learner.outcome_after must be > 0"),
                                ("outcome_radius", 0.0, "learner.outcome_radius must be > 0")):
        with pytest.raises(ConfigError, match=re.escape(message)):
            LearnerParams(**{field: bad}).validate()
    inhibit_only = off.resolved()
    assert (inhibit_only.outcome_rate, inhibit_only.model_reach) == (0.0, 0.0)
    default = LearnerParams().resolved()
    assert (default.model_reach, default.outcome_rate, default.outcome_after,
            default.outcome_radius, default.evidence_radius) == (1.5, 0.08, 10.0, 0.7, 0.0)
    assert all(getattr(default, k) == getattr(inhibit_only, k)
               for k in ("eta", "alpha_max", "metric", "replay_mode", "responsibility_width"))


def test_relax_while_stalled_copies_only_what_it_changes():
    """Forgetting then the outcome restoration, as the two applied in turn; the input is
    never modified (a Drake Context's value), and returned as is while nothing stalls."""
    from srnn_drake.core.lifelong import outcome_restoration, relax_while_stalled

    w0, w = trained()
    before = w.copy()
    goal = np.array([0.6, 0.6])
    params = LearnerParams(preset="lifelong", outcome_rate=0.1, outcome_radius=1.5)
    stops = np.zeros((0, 2))
    assert relax_while_stalled(w, w0, GRID, params, stops, 1.0, goal) is w
    relaxed = relax_while_stalled(w, w0, GRID, params, stops, 15.0, goal)
    expected = w.copy()
    forgetting(expected, w0, GRID, params, stops, 15.0, goal).apply(expected)
    outcome_restoration(expected, w0, GRID, params, 15.0, goal).apply(expected)
    np.testing.assert_array_equal(relaxed, expected)
    np.testing.assert_array_equal(w, before)


def test_tracking_reopening_undoes_what_tracking_stops_taught_while_the_task_stalls():
    """The fraction outcome_rate x outcome dissonance of the tracking evidence is undone
    per segment (everywhere it was learned), and that much less of it is left; nothing
    before the stall window, nothing with the outcome restoration off."""
    from srnn_drake.core.learning import WeightChange
    from srnn_drake.core.lifelong import tracking_reopening

    evidence = WeightChange(np.array([3, 40, 200]), np.array([4, 41, 10]),
                            np.array([-2.0, -0.5, -1.0]), GRID.size)
    params = LearnerParams(outcome_rate=0.1, outcome_after=10.0)
    change, left = tracking_reopening(evidence, params, 5.0)
    assert change.nnz == 0 and left is evidence
    change, left = tracking_reopening(evidence, LearnerParams(preset="inhibit_only"), 100.0)
    assert change.nnz == 0 and left is evidence
    change, left = tracking_reopening(evidence, params, 15.0)  # dissonance 0.5
    np.testing.assert_allclose(change.dense(), -0.05 * evidence.dense())
    np.testing.assert_allclose(left.dense(), 0.95 * evidence.dense())
    w0, w = trained()
    w += evidence.dense()
    for _ in range(200):
        change, evidence = tracking_reopening(evidence, params, 40.0)
        change.apply(w)
    np.testing.assert_allclose(w, trained()[1], atol=1e-8)  # only the tracking part goes


def test_stall_retention_is_what_relax_while_stalled_leaves_of_the_learned_change():
    from srnn_drake.core.lifelong import relax_while_stalled, stall_retention

    w0, w = trained()
    goal = np.array([0.6, 0.6])
    params = LearnerParams(preset="lifelong", outcome_rate=0.1, outcome_radius=1.5)
    stops = np.array([[0.0, 0.0]])
    for stalled in (1.0, 12.0, 15.0):
        relaxed = relax_while_stalled(w, w0, GRID, params, stops, stalled, goal)
        retained = stall_retention(GRID, params, stops, stalled, goal)
        np.testing.assert_allclose(relaxed - w0, (w - w0) * retained[None, :], atol=1e-12)
    assert (stall_retention(GRID, params, stops, 15.0, goal) < 1).any()
