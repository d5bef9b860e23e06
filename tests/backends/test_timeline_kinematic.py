"""The timeline on the kinematic backend: the tool meets obstacles where they are now."""

import numpy as np
import pytest

from srnn_drake.backends.kinematic import run_kinematic
from srnn_drake.core.errors import ConfigError
from srnn_drake.scenario import apply_overrides, load_scenario

# A* on a fresh grid plans the straight line between the two via points, so
# the tool crosses (0, 0) on every leg until it meets something there.
LINE = ("{method: astar, simulation_duration: 16.0, via_timeout: null, "
        "via_points: [[-0.6, 0.0], [0.6, 0.0]], station: {initial_position: [-0.6, 0.0]}, "
        "obstacles: [{center: [0.0, 0.7], radius: 0.1}]}")
MOVE = "{events: [{time: 6.0, move_obstacle: 0, center: [0.0, 0.0]}]}"


def _scenario(*overrides: str):
    return apply_overrides(load_scenario(scenario_name="e1"), [LINE, *overrides])


def test_an_obstacle_moved_mid_run_is_hit_at_its_new_place_only():
    result = run_kinematic(_scenario(MOVE))
    stops = [r for r in result.records if r.collided]
    assert stops, "the moved obstacle was never hit"
    assert min(r.stop_time for r in stops) >= 6.4  # the boundary at or after 6 s
    for r in stops:
        contact = r.executed[r.stop_step]
        assert abs(np.hypot(*contact) - (0.1 + result.scenario.tool_radius)) < 1e-6
        assert r.collided_obstacle == 0
    phases = result.summary["phases"]
    assert [p["collisions"] for p in phases] == [0, len(stops)]
    assert result.summary["per_obstacle"][0]["collisions"] == len(stops)


def test_an_obstacle_removed_mid_run_is_no_longer_hit():
    """The network without learning keeps running into an obstacle on its way."""
    start_there = ("{method: srnn, learner: {enabled: false}, "
                   "obstacles: [{center: [0.0, 0.0], radius: 0.1}]}")
    remove = "{events: [{time: 8.0, remove_obstacle: 0}]}"
    kept = run_kinematic(_scenario(start_there))
    removed = run_kinematic(_scenario(start_there, remove))
    assert max(r.stop_time for r in kept.records if r.collided) > 10.0
    assert removed.summary["collisions"] >= 1
    assert max(r.stop_time for r in removed.records if r.collided) < 8.0


def test_replaced_via_points_become_the_task_and_weight_maps_are_kept_per_phase():
    scenario = apply_overrides(load_scenario(scenario_name="e1"), [
        "{simulation_duration: 40.0, events: [{time: 20.0, via_points: "
        "[[-0.6, -0.6], [0.0, -0.6]]}]}"])
    result = run_kinematic(scenario)
    late = [r for r in result.records if r.start_time >= 20.0]
    assert {r.active_via for r in late} <= {0, 1}
    assert result.summary["phases"][1]["first_reached_s"][0] is not None
    assert result.extra_logs["phase_weight_change"].shape == (2, 225)


def test_a_scenario_file_event_outside_the_run_is_a_config_error():
    with pytest.raises(ConfigError, match=r"events\[0\]\.time must be in \[0, "):
        load_scenario(scenario_name="e1",
                      scenario_text="{events: [{time: 500.0, remove_obstacle: 0}]}")
    with pytest.raises(ConfigError, match=r"events\[0\]\.teleport: unknown field; allowed: "):
        apply_overrides(load_scenario(scenario_name="e1"),
                        ["{events: [{time: 1.0, teleport: 0}]}"])


def test_the_packaged_e3_timeline_changes_at_300_600_and_900_s():
    timeline = load_scenario(scenario_name="e3_timeline").timeline()
    assert timeline.change_times == pytest.approx([300.0, 600.0, 900.0])
    assert [len(p.present()) for p in timeline.phases] == [1, 1, 0, 1]
    assert [0.0, 0.6] in timeline.at(600.0).via_points.tolist()  # where the obstacle was
    assert timeline.at(900.0).present_indices() == [1]  # put back: a new index


def test_a_run_folder_with_events_reruns_bit_identically(tmp_path):
    from srnn_drake.run_folder import write_run_folder

    first = run_kinematic(_scenario(MOVE))
    write_run_folder(first, tmp_path / "run")
    again = run_kinematic(load_scenario(filename=str(tmp_path / "run" / "scenario.yaml")))
    assert again.scenario.events == first.scenario.events
    for a, b in zip(first.records, again.records, strict=True):
        np.testing.assert_array_equal(a.executed, b.executed)
