"""Lifelong switches in the kinematic loop: off values change nothing; recovery after a change."""


import numpy as np
import pytest

from srnn_drake.backends.kinematic import run_kinematic
from srnn_drake.core.metrics import record_via_at
from srnn_drake.core.model_io import save_model
from srnn_drake.scenario import apply_overrides, load_scenario
from srnn_drake.study.lifelong import INHIBIT_ONLY

OFF = ("{learner: {forget_rate: 0.0, forget_after: 10.0, forget_spare: 1.5, "
       "forget_spare_for: 10.0, forget_goal: 1.5}}")


def run(name, text="{}", duration=40.0, seed=0, model=None, base="{}"):
    s = apply_overrides(load_scenario(scenario_name=name, scenario_text=base), [text])
    s.simulation_duration, s.random_seed, s.initial_model = duration, seed, model
    s.visualization.figures = False
    return run_kinematic(s)


@pytest.mark.parametrize("text", [OFF, "{learner: {forget_spare: 1.5, forget_goal: 1.5}}"])
def test_forgetting_off_is_bit_identical_to_the_default(text, untimed):
    default, off = run("crowd_corner"), run("crowd_corner", text)
    np.testing.assert_array_equal(off.weights, default.weights)
    assert untimed(off) == untimed(default)


def test_astar_clear_after_zero_is_bit_identical_to_the_default(untimed):
    default = run("crowd_corner", "{method: astar}")
    off = run("crowd_corner", "{method: astar, astar: {clear_after: 0.0}}")
    assert untimed(off) == untimed(default)
    np.testing.assert_array_equal(off.occupancy.depth, default.occupancy.depth)


def first_reach(result, via_index):
    via = np.asarray(result.scenario.via_points, dtype=float)
    for record in result.records:
        for row in record.reached_rows:
            if record_via_at(record, row, via) == via_index:
                return record.start_time + row * result.scenario.planner.step_duration
    return None


def test_removed_obstacle_forgetting_reaches_the_via_point_at_its_old_place(tmp_path):
    """E1 trained for 60 s, then its obstacle removed and a via point put where it was."""
    e1 = run("e1", duration=60.0)
    assert e1.summary["collisions"] >= 1
    model = str(save_model(tmp_path / "model.npz", e1.weights, e1.scenario.network))
    default = run("e3_via_at_old", duration=120.0, model=model, base=INHIBIT_ONLY)
    lifelong = run("e3_via_at_old", "{learner: {preset: lifelong}}", duration=120.0,
                   model=model, base=INHIBIT_ONLY)
    assert first_reach(default, 2) is None
    assert default.summary["via_points_skipped_per_via"][2] >= 2
    reached = first_reach(lifelong, 2)
    assert reached is not None and reached < 60.0
    assert lifelong.summary["via_points_reached"] > default.summary["via_points_reached"]


def test_default_outcome_dissonance_reaches_the_via_point_at_the_old_place(tmp_path):
    """The default (tolerance-disc outcome dissonance) from a default E1 model: the
    new via point inside E1's learned inhibition is reached; inhibit_only skips it."""
    e1 = run("e1", duration=60.0)
    assert e1.summary["collisions"] >= 1
    model = str(save_model(tmp_path / "model.npz", e1.weights, e1.scenario.network))
    default = run("e3_via_at_old", duration=120.0, model=model)
    before = run("e3_via_at_old", duration=120.0, model=model, base=INHIBIT_ONLY)
    assert first_reach(before, 2) is None
    reached = first_reach(default, 2)
    assert reached is not None and reached < 60.0
    assert default.summary["via_points_reached"] > before.summary["via_points_reached"]


def test_stop_memory_is_returned_and_continues_from_the_saved_model(tmp_path):
    e1 = run("e1", duration=40.0)
    stopped = [r.executed[r.stop_step] for r in e1.records if r.stop_step is not None]
    np.testing.assert_array_equal(e1.stops, stopped)
    model = save_model(tmp_path / "model.npz", e1.weights, e1.scenario.network, e1.stops)
    again = run("e1", duration=8.0, model=str(model))
    np.testing.assert_array_equal(again.stops[:len(stopped)], stopped)


def early_stops(result):
    """Segments whose safety stop fired at their first step."""
    return sum(1 for r in result.records if r.stop_step is not None and r.stop_step <= 1)


@pytest.mark.parametrize("text", ["{learner: {preset: default, model_reach: 0.0, "
                                  "outcome_rate: 0.0, outcome_radius: 1.5, stop_alpha: 0.0}}",
                                  "{learner: {preset: lifelong, forget_rate: 0.0, "
                                  "model_reach: 0.0}}",
                                  "{learner: {evidence_radius: 0.0, evidence_floor: 0.3}}",
                                  "{learner: {outcome_rate: 0.0, outcome_after: 5.0, "
                                  "outcome_radius: 3.0}}"])
def test_switch_off_values_are_bit_identical_to_the_inhibit_only_learner(text, untimed):
    """Each lifelong switch at its off value is the learner before issue 12's fourth
    round (preset inhibit_only, the paper's start after a stop)."""
    default = run("crowd_apex", seed=1, base=INHIBIT_ONLY)
    off = run("crowd_apex", text, seed=1, base=INHIBIT_ONLY)
    np.testing.assert_array_equal(off.weights, default.weights)
    assert untimed(off) == untimed(default)


def test_not_ahead_start_frees_the_rim_trap():
    """crowd_apex seed 8 (40 s; seeds 0-11 scanned with the default 80 samples: seeds 7, 8
    and 10 trapped with 47-49 early stops, all three freed to 0-1; seed 2 goes the other
    way, 15 -> 47): the default stops at step 1 nearly every segment after its first
    contact (the start neuron lies inside the obstacle); starting behind it does not."""
    default = run("crowd_apex", seed=8, base=INHIBIT_ONLY)
    freed = run("crowd_apex", "{planner: {start_after_stop: not_ahead}}", seed=8,
                base=INHIBIT_ONLY)
    assert early_stops(default) >= 30
    assert early_stops(freed) <= 2
    assert freed.summary["via_points_reached"] > default.summary["via_points_reached"]
