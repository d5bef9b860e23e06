"""The timeline on the Drake backend: obstacles change in the running simulation."""

import pytest

from srnn_drake.backends.drake import run_drake
from srnn_drake.backends.kinematic import run_kinematic
from srnn_drake.run import run_backend
from srnn_drake.scenario import apply_overrides, load_scenario

# A* on a fresh grid plans the straight line from (-0.6, 0) to (0.6, 0); the
# obstacle sits on it at (0, 0) until 0.8 s, before the tool gets there
# (~1.3 s), and is then moved to (0.4, 0).
LINE = ("{method: astar, simulation_duration: 4.0, via_timeout: null, "
        "via_points: [[-0.6, 0.0], [0.6, 0.0]], station: {initial_position: [-0.6, 0.0]}, "
        "obstacles: [{center: [0.0, 0.0], radius: 0.1}], "
        "events: [{time: 0.8, move_obstacle: 0, center: [0.4, 0.0]}]}")


@pytest.fixture(scope="module")
def runs():
    scenario = apply_overrides(load_scenario(scenario_name="e1"), [LINE])
    return {"drake": run_drake(scenario), "kinematic": run_kinematic(scenario)}


@pytest.mark.parametrize("backend", ["drake", "kinematic"])
def test_the_moved_obstacle_is_hit_at_its_new_place_and_not_at_its_old_one(runs, backend):
    result = runs[backend]
    stops = [r for r in result.records if r.collided]
    assert stops, "the tool never met the moved obstacle"
    for record in stops:
        x, y = record.executed[record.stop_step]
        # In front of the new place (0.4 - radius - tool radius - margin), past the old one.
        assert 0.2 < x < 0.3 and abs(y) < 0.05, (x, y)
        assert record.collided_obstacle == 0 and record.stop_time > 0.8
    assert [p["collisions"] for p in result.summary["phases"]] == [0, len(stops)]


def test_the_safety_stop_distance_stays_sane(runs):
    summary = runs["drake"].summary
    assert summary["max_penetration_mm"] < 1.0
    assert 0.0 < summary["min_obstacle_distance_mm"] < 12.0  # the 1 cm margin, and a bit


@pytest.mark.parametrize("backend", ["drake", "kinematic"])
def test_replaced_via_points_become_the_task_at_the_boundary(backend):
    """From 1.6 s the loop is one via point above the line: the tool goes there."""
    scenario = apply_overrides(load_scenario(scenario_name="e1"), [LINE, (
        "{events: [{time: 1.5, via_points: [[0.0, 0.6]]}]}")])
    result = run_backend(scenario, backend)
    late = [r for r in result.records if r.start_time >= 1.6]
    assert {r.active_via for r in late} == {0}
    first = result.summary["phases"][1]["first_reached_s"][0]
    assert first is not None and first < 2.4, first
    assert result.summary["phases"][0]["via_points_reached"] >= 1  # the start point


@pytest.mark.parametrize("backend", ["drake", "kinematic"])
def test_via_points_replaced_at_time_zero_are_the_task_from_the_start(backend):
    scenario = apply_overrides(load_scenario(scenario_name="e1"), [LINE, (
        "{simulation_duration: 2.4, events: [{time: 0.0, via_points: [[-0.6, 0.6]]}]}")])
    result = run_backend(scenario, backend)
    assert "phases" not in result.summary  # one phase: the events at 0 are folded in
    assert result.summary["via_points_reached"] >= 1
    assert abs(result.records[-1].executed[-1] - [-0.6, 0.6]).max() < 0.15
