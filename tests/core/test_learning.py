import numpy as np
import pytest

from srnn_drake.core.grid import StateGrid, recurrent_weights
from srnn_drake.core.learning import WeightChange, data_step_mask, dissonance, learn
from srnn_drake.core.errors import ConfigError
from srnn_drake.core.params import LearnerParams, NetworkParams

NETWORK = NetworkParams()
GRID = StateGrid(NETWORK.grid_size)


def wall_experience(steps=16):
    """The plan crosses a wall at y = 0; the execution stops in front of it."""
    y = np.linspace(-0.6, 0.4, steps + 1)
    plan = np.column_stack([np.zeros(steps + 1), y])
    executed = plan.copy()
    stop = int(np.argmax(y > -0.05))
    executed[stop:] = [0.0, -0.05]
    return plan, executed, stop


def test_identical_trajectories_change_no_weight():
    plan, _, _ = wall_experience()
    for mode in ("sampled", "expected"):
        result = learn(plan, plan, GRID, NETWORK, LearnerParams(preset="paper", replay_mode=mode),
                       np.random.default_rng(0))
        assert not result.learned
        assert result.change.nnz == 0
        np.testing.assert_array_equal(result.alpha, 0.0)


def test_dissonance_clip_threshold_and_metric():
    mental = np.zeros((4, 2))
    executed = np.array([[0, 0], [1.0, 0], [0.1, 0], [0.2, 0]])
    np.testing.assert_allclose(dissonance(mental, executed, LearnerParams(preset="paper")),
                               [0.3, 0.0, 0.04])
    l2 = dissonance(mental, executed, LearnerParams(preset="paper", metric="l2"))
    np.testing.assert_allclose(l2, [0.3, 0.1, 0.2])


@pytest.mark.parametrize("mode", ["sampled", "expected"])
def test_stop_before_wall_inhibits_blocked_neurons_only(mode):
    plan, executed, stop = wall_experience()
    weights = recurrent_weights(GRID, NETWORK)
    before = weights.copy()
    result = learn(plan, executed, GRID, NETWORK, LearnerParams(preset="paper", replay_mode=mode),
                   np.random.default_rng(4), stop_step=stop)
    assert result.learned
    result.change.apply(weights)
    change = weights - before
    incoming = change.sum(axis=0)
    blocked = np.linalg.norm(GRID.positions - [0.0, 0.3], axis=1) < 0.15
    assert incoming[blocked].sum() < 0
    assert incoming[blocked].mean() < incoming[~blocked].mean()
    # Neurons farther than the 3-sigma truncation from both paths never change.
    reach = 3 * NETWORK.recurrent_width * GRID.spacing
    far = np.abs(GRID.positions[:, 0]) > reach
    assert far.sum() >= 15
    assert np.all(change[far, :] == 0.0) and np.all(change[:, far] == 0.0)


def test_expected_update_is_the_mean_of_sampled_replays():
    plan, executed, stop = wall_experience()
    params = LearnerParams(preset="paper", replays=20)
    expected = learn(plan, executed, GRID, NETWORK,
                     LearnerParams(preset="paper", replay_mode="expected"),
                     np.random.default_rng(0),
                     stop).change.dense()
    rng = np.random.default_rng(1)
    runs = 300
    mean = sum(learn(plan, executed, GRID, NETWORK, params, rng, stop).change.dense()
               for _ in range(runs)) / runs
    # Compare the per-neuron incoming sums (the sampled noise averages out there).
    np.testing.assert_allclose(mean.sum(axis=0), expected.sum(axis=0),
                               atol=0.15 * np.abs(expected.sum(axis=0)).max())
    assert np.corrcoef(mean.ravel(), expected.ravel())[0, 1] > 0.9


def test_eta_scales_the_change_and_disabled_learner_changes_nothing():
    plan, executed, stop = wall_experience()
    paper = dict(preset="paper", replay_mode="expected")
    base = learn(plan, executed, GRID, NETWORK, LearnerParams(**paper),
                 np.random.default_rng(0), stop).change
    scaled = learn(plan, executed, GRID, NETWORK, LearnerParams(**paper, eta=10.0),
                   np.random.default_rng(0), stop).change
    np.testing.assert_allclose(scaled.dense(), 10.0 * base.dense())
    off = learn(plan, executed, GRID, NETWORK, LearnerParams(enabled=False),
                np.random.default_rng(0), stop)
    assert off.change.nnz == 0 and off.learned


def test_data_pairs_after_stop():
    np.testing.assert_array_equal(data_step_mask(5, 2, "keep"), [1, 1, 1, 1, 1])
    np.testing.assert_array_equal(data_step_mask(5, 2, "drop"), [1, 1, 0, 0, 0])
    np.testing.assert_array_equal(data_step_mask(5, 2, "first"), [1, 1, 1, 0, 0])
    np.testing.assert_array_equal(data_step_mask(5, None, "drop"), [1, 1, 1, 1, 1])


def test_weight_change_coalesces_pairs():
    change = WeightChange.from_pairs(np.array([0, 0, 1, 2]), np.array([1, 1, 2, 0]),
                                     np.array([0.5, 0.25, 1.0, -1.0]), 3)
    np.testing.assert_allclose(change.dense(), [[0, 0.75, 0], [0, 0, 1.0], [-1.0, 0, 0]])
    np.testing.assert_allclose(change.incoming_mean(), [-1 / 3, 0.25, 1 / 3])
    cancelled = WeightChange.from_pairs(np.array([0, 0]), np.array([1, 1]),
                                        np.array([1.0, -1.0]), 3)
    assert cancelled.nnz == 0


def test_mismatched_shapes_are_rejected():
    with pytest.raises(ValueError, match="same shape"):
        learn(np.zeros((5, 2)), np.zeros((4, 2)), GRID, NETWORK, LearnerParams(),
              np.random.default_rng(0))


def test_segment_peak_gating_learns_on_every_diverged_step():
    mental = np.zeros((5, 2))
    executed = np.array([[0, 0], [0.005, 0], [0.05, 0], [0.1, 0], [0.3, 0]])
    per_step = dissonance(mental, executed, LearnerParams(preset="paper"))
    np.testing.assert_allclose(per_step, [0, 0, 0, 0.09])
    peak = dissonance(mental, executed, LearnerParams(preset="paper", gating="segment_peak"))
    np.testing.assert_allclose(peak, [0, 0.0025, 0.01, 0.09])
    quiet = executed.copy()
    quiet[4] = [0.1, 0]
    assert not dissonance(mental, quiet, LearnerParams(preset="paper", gating="segment_peak")).any()


def test_presets_fill_unset_switches_and_explicit_values_win():
    paper = LearnerParams(preset="paper").resolved()
    assert (paper.eta, paper.metric, paper.replay_mode, paper.data_after_stop,
            paper.gating, paper.responsibility_width) == (
        1.0, "squared_l2", "sampled", "keep", "per_step", 0.0)
    default = LearnerParams().resolved()
    assert default.preset == "default" and default.eta > 1 and default.replay_mode == "expected"
    mixed = LearnerParams(preset="paper", eta=5.0).resolved()
    assert mixed.eta == 5.0 and mixed.metric == "squared_l2"
    with pytest.raises(ValueError, match="learner.preset"):
        LearnerParams(preset="best").validate()


def test_constant_gating_learns_every_step_regardless_of_dissonance():
    plan, executed, stop = wall_experience()
    params = LearnerParams(gating="constant", constant_alpha=0.01)
    np.testing.assert_allclose(dissonance(plan, plan, params), 0.01)
    result = learn(plan, executed, GRID, NETWORK, params, np.random.default_rng(0), stop)
    gated = learn(plan, executed, GRID, NETWORK, LearnerParams(), np.random.default_rng(0), stop)
    assert result.learned and result.change.nnz > 0
    np.testing.assert_allclose(result.alpha, 0.01)
    assert not np.array_equal(result.alpha, gated.alpha)
    with pytest.raises(ConfigError, match="constant_alpha"):
        LearnerParams(gating="constant", constant_alpha=0.5).validate()


def test_model_reach_keeps_only_the_plan_near_the_stop():
    from srnn_drake.core.learning import model_step_mask

    mental = np.column_stack([np.linspace(0.0, 0.8, 17), np.zeros(17)])
    mask = model_step_mask(mental, stop=np.array([0.2, 0.0]), stop_step=4, reach=0.21)
    # Rows 1..4 (up to the stop) and the later rows within 0.21 of (0.2, 0): x <= 0.41.
    np.testing.assert_array_equal(mask, mental[1:, 0] <= 0.41 + 1e-12)


def test_model_reach_zero_is_the_paper_and_inhibit_only_rule():
    from srnn_drake.core.grid import StateGrid

    grid, network = StateGrid(15), NetworkParams()
    mental = np.column_stack([np.linspace(-0.5, 0.5, 17), np.zeros(17)])
    executed = mental.copy()
    executed[6:] = executed[5]
    rng = np.random.default_rng(0)
    inhibit_only = LearnerParams(preset="inhibit_only")
    base = learn(mental, executed, grid, network, inhibit_only, rng, stop_step=5)
    off = learn(mental, executed, grid, network,
                LearnerParams(model_reach=0.0, stop_alpha=0.0), rng, 5)
    local = learn(mental, executed, grid, network, LearnerParams(stop_alpha=0.0), rng, 5)
    np.testing.assert_array_equal(base.change.dense(), off.change.dense())
    assert LearnerParams().resolved().model_reach == 1.5
    # Beyond the reach plus the truncated learning width (3 x 1.5 spacings).
    far = grid.positions[:, 0] > executed[5, 0] + 1.5 * grid.spacing * (1 + 3) + 1e-9
    # The far end of the blocked plan is inhibited by the inhibit-only rule only.
    assert base.change.dense()[:, far].sum() < 0.0
    assert local.change.dense()[:, far].sum() == 0.0


def test_a_tracking_stop_learns_the_whole_rest_of_the_plan():
    """learner.tracking_model_reach (0: no locality) replaces model_reach for a segment
    that ended in a tracking stop: the far end of the blocked plan is inhibited, which a
    contact stop's local model term leaves alone; equal reaches give equal changes."""
    from srnn_drake.core.params import PlannerParams
    from srnn_drake.core.srnn import Srnn

    srnn = Srnn(NetworkParams(), PlannerParams(), LearnerParams(), [[0.6, 0.0]],
                np.random.default_rng(0))
    mental = np.column_stack([np.linspace(-0.5, 0.5, 17), np.zeros(17)])
    executed = mental.copy()
    executed[6:] = executed[5]
    contact = srnn.learn(mental, executed, np.random.default_rng(1), 5).change.dense()
    tracking = srnn.learn(mental, executed, np.random.default_rng(1), 5,
                          tracking=True).change.dense()
    far = srnn.grid.positions[:, 0] > executed[5, 0] + 1.5 * srnn.grid.spacing * 4 + 1e-9
    assert contact[:, far].sum() == 0.0
    assert tracking[:, far].sum() < 0.0
    local = Srnn(NetworkParams(), PlannerParams(), LearnerParams(tracking_model_reach=1.5),
                 [[0.6, 0.0]], np.random.default_rng(0))
    same = local.learn(mental, executed, np.random.default_rng(1), 5, tracking=True)
    np.testing.assert_array_equal(same.change.dense(), contact)


def test_evidence_width_shrinks_with_earlier_stops_near_this_one():
    from srnn_drake.core.learning import evidence_width

    stop = np.array([0.2, 0.0])
    near = stop + np.array([[0.01, 0.0], [0.0, -0.02], [0.03, 0.03]])
    far = np.array([[0.9, 0.9]])
    assert evidence_width(0.2, stop, None, 0.2, 0.05) == 0.2
    assert evidence_width(0.2, stop, far, 0.2, 0.05) == 0.2
    assert evidence_width(0.2, stop, np.vstack([near, far]), 0.2, 0.05) == pytest.approx(0.1)
    assert evidence_width(0.2, stop, np.repeat(near, 10, axis=0), 0.2, 0.05) == 0.05
    # Off (radius 0): no evidence counts.
    assert evidence_width(0.2, stop, near, 0.0, 0.05) == 0.2


def test_evidence_radius_zero_is_the_default_and_evidence_concentrates_the_change():
    from srnn_drake.core.grid import StateGrid

    grid, network = StateGrid(15), NetworkParams()
    mental = np.column_stack([np.linspace(-0.5, 0.5, 17), np.zeros(17)])
    executed = mental.copy()
    executed[6:] = executed[5]
    stops = np.repeat(executed[5][None], 8, axis=0)
    rng = np.random.default_rng(0)
    base = learn(mental, executed, grid, network, LearnerParams(), rng, 5)
    off = learn(mental, executed, grid, network,
                LearnerParams(evidence_radius=0.0, evidence_floor=0.3), rng, 5, stops)
    np.testing.assert_array_equal(base.change.dense(), off.change.dense())
    # No earlier stop near this one: the default width.
    alone = learn(mental, executed, grid, network, LearnerParams(evidence_radius=1.5), rng, 5,
                  np.array([[0.9, 0.9]]))
    np.testing.assert_array_equal(base.change.dense(), alone.change.dense())
    sharp = learn(mental, executed, grid, network, LearnerParams(evidence_radius=1.5), rng, 5,
                  stops)
    # The same total change, on fewer neurons: more of it on the neurons the
    # trajectories pass, none beyond the narrowed truncation.
    def share_on_path(change):
        incoming = np.abs(change.dense()).sum(axis=0)
        on_path = np.abs(grid.positions[:, 1]) < 0.5 * grid.spacing
        return incoming[on_path].sum() / incoming.sum()
    assert sharp.change.nnz < base.change.nnz
    assert share_on_path(sharp.change) > share_on_path(base.change) + 0.2
    with pytest.raises(ConfigError, match="learner.evidence_radius must be >= 0"):
        LearnerParams(evidence_radius=-1.0).validate()
    with pytest.raises(ConfigError, match="learner.evidence_floor must be > 0"):
        LearnerParams(evidence_floor=0.0).validate()


def test_stop_alpha_learns_from_a_stop_that_barely_diverged():
    """A plan stopped a few millimetres into the safety margin: below the threshold,
    inhibit_only learns nothing from it (the same plan again, segment after segment);
    with stop_alpha the steps from the stop on learn, and only there."""
    from srnn_drake.core.grid import StateGrid

    grid, network = StateGrid(15), NetworkParams()
    x = np.concatenate([np.linspace(0.2, 0.5, 12), 0.5 + np.array([2, 4, 6, 8, 9]) * 1e-3])
    mental = np.column_stack([x, np.zeros(17)])
    executed = mental.copy()
    executed[12:] = executed[11] + np.array([0.001, 0.0])  # stopped 1-8 mm short of the plan
    rng = np.random.default_rng(0)
    off = learn(mental, executed, grid, network, LearnerParams(preset="inhibit_only"), rng, 12)
    assert not off.learned and off.change.nnz == 0
    on = learn(mental, executed, grid, network, LearnerParams(), rng, 12)
    assert LearnerParams().resolved().stop_alpha == pytest.approx(0.03)
    assert on.learned and np.all(on.alpha[:10] == 0.0) and np.all(on.alpha[11:] >= 0.03)
    # Net inhibition of the neurons the plan entered after the stop.
    ahead = np.linalg.norm(grid.positions - mental[16], axis=1) <= 0.5 * grid.spacing
    assert on.change.dense()[:, ahead].sum() < 0.0
    with pytest.raises(ConfigError, match=r"learner.stop_alpha must be in \[0, alpha_max"):
        LearnerParams(stop_alpha=0.5).validate()
