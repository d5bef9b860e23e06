import json

import numpy as np

from srnn_drake.core.metrics import record_via_at
from srnn_drake.core.model_io import load_model, save_model
from srnn_drake.backends.kinematic import run_kinematic
from srnn_drake.scenario import load_scenario

WALL = "{obstacles: [{center: [0.6, 0.0], radius: 0.2}]}"
VIA3 = np.zeros((3, 2))  # record_via_at only needs the number of via points


def scenario(duration=40.0, text="{}", seed=0):
    s = load_scenario(scenario_name="e1", scenario_text=text)
    s.simulation_duration = duration
    s.random_seed = seed
    return s


def metrics(result):
    return {k: v for k, v in result.summary.items()
            if k not in ("wall_time_s", "cpu_time_s", "plan_ms_median", "learn_ms_median",
                         "learn_ms_median_learning_segments")}


def test_same_seed_bit_identical_results():
    a = run_kinematic(scenario())
    b = run_kinematic(scenario())
    assert json.dumps(metrics(a)) == json.dumps(metrics(b))
    np.testing.assert_array_equal(a.weights, b.weights)
    c = run_kinematic(scenario(seed=1))
    assert not np.array_equal(a.records[3].plan, c.records[3].plan)


def test_loop_runs_segments_and_hits_the_obstacle():
    result = run_kinematic(scenario(duration=40.0))
    s = result.summary
    assert s["segments"] == 50 and s["sim_time_s"] == 40.0
    assert s["collisions"] >= 1 and s["first_collision_time_s"] > 0
    assert s["via_points_reached"] >= 1
    # Planning starts mean + 3 std before the segment end: a few ms, below one step.
    assert np.all(result.planning_leads < 0.05)
    for record in result.records[1:]:
        np.testing.assert_array_equal(record.executed[0], record.plan[0])


def test_no_learning_leaves_weights_unchanged_paper_learner_changes_them():
    off = run_kinematic(scenario(text="{learner: {enabled: false}}"))
    np.testing.assert_array_equal(off.weights, off.initial_weights)
    assert off.summary["learning_segments"] >= 1  # dissonance still measured
    on = run_kinematic(scenario())
    changed = on.weights - on.initial_weights
    assert np.any(changed != 0)
    # Learning only touches the obstacle's side of the workspace.
    incoming = np.abs(changed).sum(axis=0).reshape(15, 15)
    assert incoming[:, :4].sum() < 0.05 * incoming.sum()


def test_saved_model_continues_the_run(tmp_path):
    first = run_kinematic(scenario(duration=16.0))
    path = save_model(tmp_path / "model.npz", first.weights, first.scenario.network)
    np.testing.assert_array_equal(load_model(path, 15).weights, first.weights)
    follow = scenario(duration=8.0, text=f"{{initial_model: {path}}}")
    second = run_kinematic(follow)
    np.testing.assert_array_equal(second.initial_weights, first.weights)


def test_the_paper_learner_does_not_adapt_on_e1():
    """The paper's rule as written: collisions go on (docs/learning.md says why)."""
    result = run_kinematic(scenario(duration=120.0, text="{learner: {preset: paper}}"))
    assert result.summary["collisions"] > 20


def test_default_preset_adapts_on_a_shortened_e1():
    """Seeded: the default learner stops colliding within a few experiences."""
    for seed in (0, 1, 2):
        s = run_kinematic(scenario(duration=120.0, seed=seed)).summary
        assert 1 <= s["collisions"] <= 5, s
        assert s["last_collision_time_s"] < 30.0, s
        assert s["via_points_reached"] >= 20, s
        assert s["weight_change_near_obstacles"]["near_mean"] < 0


def enclosed_via_point(timeout):
    """Via point 1 sits inside a closed ring of eight obstacles."""
    ring = ", ".join(f"{{center: [{0.3 * np.cos(a):.4f}, {0.3 * np.sin(a):.4f}], radius: 0.15}}"
                     for a in np.arange(8) * np.pi / 4)
    return scenario(duration=40.0, text=f"{{via_points: [[-0.7, 0.7], [0.0, 0.0], [0.7, 0.7]], "
                                        f"obstacles: [{ring}], via_timeout: {timeout}}}")


def test_an_enclosed_via_point_is_skipped_after_the_timeout():
    result = run_kinematic(enclosed_via_point(5.0))
    s = result.summary
    assert s["segments"] == 50
    skipped = [(r.start_time + row * 0.05, record_via_at(r, row, VIA3))
               for r in result.records for row in r.skipped_rows]
    reached = [(r.start_time + row * 0.05, record_via_at(r, row, VIA3))
               for r in result.records for row in r.reached_rows]
    assert 1 not in [via for _, via in reached]
    assert [via for _, via in skipped].count(1) >= 2
    assert s["via_points_skipped"] == len(skipped) == sum(s["via_points_skipped_per_via"])
    assert s["via_points_skipped_per_via"][1] == [via for _, via in skipped].count(1)
    # Each skip comes the first step the active via point has been active 5 s.
    events = sorted([(0.0, None)] + skipped + reached)
    for (before, _), (at, via) in zip(events, events[1:]):
        if (at, via) in skipped:
            assert 5.0 <= at - before < 5.0 + 0.05 + 1e-9
    # Without a timeout the task waits for via point 1 for the rest of the run.
    stalled = run_kinematic(enclosed_via_point("null"))
    assert stalled.summary["via_points_skipped"] == 0
    first = next(i for i, r in enumerate(stalled.records) if r.active_via == 1)
    assert all(r.active_via == 1 for r in stalled.records[first:])
    assert first < 10
