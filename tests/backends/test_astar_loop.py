"""The A* baseline in the kinematic loop: same scenario, same metrics, its own run folder."""

import json

import numpy as np
import pytest

from srnn_drake.core.astar import OccupancyGrid
from srnn_drake.core.errors import ModelFileError
from srnn_drake.core.metrics import planned_hits
from srnn_drake.backends.kinematic import run_kinematic
from srnn_drake.run_folder import write_run_folder
from srnn_drake.scenario import load_scenario


def astar_scenario(duration: float, text: str = "{method: astar}"):
    scenario = load_scenario(scenario_name="e1", scenario_text=text)
    scenario.simulation_duration = duration
    return scenario


def test_astar_learns_the_e1_obstacle_from_a_few_contacts(tmp_path):
    srnn_keys = set(run_kinematic(astar_scenario(8.0, "{}")).summary)
    result = run_kinematic(astar_scenario(80.0))
    s = result.summary
    assert s["method"] == "astar" and s["segments"] == 100
    assert set(s) - {"astar"} == srnn_keys  # the same metrics as the SRNN's
    # Hits the unknown obstacle, marks every contact, stops colliding for good.
    assert 1 <= s["collisions"] <= 5
    assert s["astar"]["contacts_marked"] == s["collisions"]
    assert s["last_collision_time_s"] < 30.0
    assert s["via_points_reached"] >= 20 and s["laps"] >= 5
    late = [r for r in result.records if r.start_time > 30.0]
    assert not any(planned_hits(r.plan, result.scenario.obstacles, 0.03) for r in late)
    # Plans start at the actual position and move at the configured speed.
    for record in result.records:
        np.testing.assert_array_equal(record.plan[0], record.executed[0])
        steps = np.linalg.norm(np.diff(record.plan, axis=0), axis=1)
        assert steps.max() <= result.scenario.astar.speed + 1e-9
    # Blocked cells lie around the obstacle, not along the free edges.
    grid: OccupancyGrid = result.occupancy
    blocked = grid.centers[grid.blocked]
    assert np.linalg.norm(blocked - [0.6, 0.0], axis=1).max() < 0.6
    assert s["weight_change_near_obstacles"] == {"share": None, "near_mean": None}

    folder = write_run_folder(result, tmp_path / "run")
    assert not (folder / "model.npz").exists()
    occupancy = np.load(folder / "occupancy.npz")
    np.testing.assert_array_equal(occupancy["blocked"].ravel(), grid.blocked)
    assert occupancy["contacts"].shape == (s["collisions"], 2)
    assert (folder / "figures" / "occupancy.png").exists()
    assert json.loads((folder / "summary.json").read_text())["method"] == "astar"


def test_astar_runs_are_deterministic_and_seed_only_moves_the_noise():
    text = "{method: astar, kinematic: {noise: 0.002}}"
    a, b = (run_kinematic(astar_scenario(16.0, text)) for _ in range(2))
    np.testing.assert_array_equal(np.array([r.executed for r in a.records]),
                                  np.array([r.executed for r in b.records]))
    other = astar_scenario(16.0, text)
    other.random_seed = 1
    c = run_kinematic(other)
    assert not np.array_equal(a.records[2].executed, c.records[2].executed)


def test_astar_starts_from_a_saved_occupancy_grid(tmp_path):
    first = run_kinematic(astar_scenario(40.0, "{method: astar, visualization: {figures: false}}"))
    assert first.summary["collisions"] >= 1
    folder = write_run_folder(first, tmp_path / "e1")
    text = f"{{method: astar, astar: {{initial_occupancy: {folder / 'occupancy.npz'}}}}}"
    second = run_kinematic(astar_scenario(40.0, text))
    assert second.summary["collisions"] == 0  # the obstacle is avoided from the start
    assert second.summary["astar"]["contacts_marked"] == 0
    assert second.summary["astar"]["contacts_total"] == first.summary["collisions"]
    np.testing.assert_array_equal(second.occupancy.depth, first.occupancy.depth)
    coarse = f"{{method: astar, astar: {{cell_size: 0.1, initial_occupancy: " \
             f"{folder / 'occupancy.npz'}}}}}"
    with pytest.raises(ModelFileError, match="needs 20 x 20"):
        run_kinematic(astar_scenario(8.0, coarse))
