"""3-D scenarios on the kinematic backend (issue 25): validation, point tool, timeline, runs."""

from pathlib import Path

import numpy as np
import pytest

from srnn_drake.backends.kinematic import run_kinematic
from srnn_drake.backends.point_tool import execute
from srnn_drake.core.errors import ConfigError
from srnn_drake.core.geometry import Obstacle
from srnn_drake.core.model_io import load_model, save_model
from srnn_drake.scenario import load_scenario

# The checkout's scenario file (an editable install may map the packaged one elsewhere).
SCENARIOS = str(Path(__file__).resolve().parents[2] / "diagrams" / "online_adaptation.yaml")


def scenario(name="e1_3d", text="{}", duration=8.0, seed=0):
    s = load_scenario(filename=SCENARIOS, scenario_name=name, scenario_text=text)
    s.simulation_duration = duration
    s.random_seed = seed
    return s


@pytest.mark.parametrize("name", ["e1_3d", "e2_3d", "crowd_corner_3d"])
def test_the_packaged_3d_scenarios_load_as_3d(name):
    s = scenario(name)
    assert s.dim == 3 and s.depth == 1.0 and np.asarray(s.via_points).shape[1] == 3


@pytest.mark.parametrize("text, match", [
    ("{via_points: [[0.6, 0.0, 0.3], [0.0, 0.0, 0.0]]}",
     r"via_points\[0\] = \[0.6, 0.0, 0.3\] lies inside obstacles\[0\]"),
    ("{via_points: [[0.6, -0.6, 0.7], [0.0, 0.0, 0.0]]}",
     r"via_points\[0\] .* must be \[x, y, z\] within \[-1, 1\] x \[-1, 1\] x \[-0.5, 0.5\]"),
    ("{via_points: [[0.6, -0.6], [0.0, 0.0]]}", r"via_points\[0\] .* must be \[x, y, z\]"),
    ("{obstacles: [{center: [0.0, 0.0, 0.0], size: [0.2, 0.2]}]}",
     r"obstacles\[0\].size = \[0.2, 0.2\] must be 3 edge lengths > 0"),
    ("{obstacles: [{center: [-0.6, -0.6, -0.3], size: [0.2, 0.2, 0.2]}]}",
     r"via_points\[0\] .* lies inside obstacles\[0\]"),
    ("{events: [{time: 8.0, move_obstacle: 0, center: [0.6, 0.0]}]}",
     r"events\[0\].center = \[0.6, 0.0\] must be \[x, y, z\]"),
    ("{network: {weight_storage: banded}}", "banded is 2-D only"),
])
def test_bad_3d_scenarios_are_one_line_errors_naming_the_field(text, match):
    with pytest.raises(ConfigError, match=match) as error:
        s = scenario(text=text, duration=16.0)
        run_kinematic(s)
    assert "\n" not in str(error.value)


def test_3d_scenarios_run_on_drake_with_the_replay_and_in_live_mode():
    three_d = scenario()
    three_d.check_backend("drake")
    three_d.visualization.meshcat = True
    three_d.check_backend("drake")  # the replay draws the box (docs/replay.md, "In 3-D")
    three_d.check_backend("live")
    box = load_scenario(scenario_name="e1",
                        scenario_text="{obstacles: [{center: [0.6, 0.0], size: [0.3, 0.3]}]}")
    box.check_backend("drake")
    with pytest.raises(ConfigError, match="live mode has no box obstacles"):
        box.check_backend("live")


def test_the_point_tool_stops_at_a_sphere_and_stays_in_the_box():
    sphere = Obstacle(center=[0.6, 0.0, 0.3], radius=0.2)
    plan = np.column_stack([np.full(17, 0.6), np.linspace(-0.5, 0.0, 17), np.full(17, 0.3)])
    run = execute(plan, plan[0], 0.05, [sphere], clearance=0.033)
    assert run.stop_step is not None and run.obstacle == 0
    stop = run.executed[run.stop_step]
    assert np.linalg.norm(stop - sphere.center) == pytest.approx(0.233, abs=1e-9)
    deep = np.column_stack([np.zeros(5), np.zeros(5), np.linspace(0.0, 0.9, 5)])
    held = execute(deep, deep[0], 0.05, [], 0.033, bounds=np.array([1.0, 1.0, 0.5]))
    assert held.executed[:, 2].max() == 0.5


def test_timeline_events_move_add_and_remove_obstacles_in_3d():
    events = ("{events: [{time: 2.0, move_obstacle: 0, center: [0.0, 0.6, -0.2]}, "
              "{time: 4.0, add_obstacle: {center: [0.0, -0.6, 0.0], size: [0.2, 0.2, 0.2]}}, "
              "{time: 6.0, remove_obstacle: 0}]}")
    timeline = scenario(text=events).timeline()
    assert [p.start for p in timeline.phases] == pytest.approx([0.0, 2.4, 4.0, 6.4])
    assert timeline.phases[1].obstacles[0].center == [0.0, 0.6, -0.2]
    assert timeline.phases[2].obstacles[1].size == [0.2, 0.2, 0.2]
    assert timeline.phases[3].obstacles[0] is None
    result = run_kinematic(scenario(text=events))
    assert result.summary["segments"] == 10


def test_a_3d_kinematic_run_is_bit_identical_per_seed_and_learns_at_the_sphere(tmp_path):
    a = run_kinematic(scenario(duration=12.0))
    b = run_kinematic(scenario(duration=12.0))
    assert a.records[0].plan.shape == (17, 3)
    assert np.array_equal(a.weights, b.weights)
    for ra, rb in zip(a.records, b.records):
        assert np.array_equal(ra.plan, rb.plan) and np.array_equal(ra.executed, rb.executed)
    s = a.summary
    assert s["collisions"] >= 1 and s["via_points_reached"] >= 1
    assert set(s["detours"]) == {"left", "right", "near", "far"}
    # Every stop is on the sphere grown by the tool radius (contact).
    for r in a.records:
        if r.stop_step is not None:
            gap = np.linalg.norm(r.executed[r.stop_step] - [0.6, 0.0, 0.3]) - 0.2
            assert gap == pytest.approx(a.scenario.tool_radius, abs=1e-6)
    # The learned inhibition sits at the obstacle.
    assert s["weight_change_near_obstacles"]["share"] > 0.5
    # The model file round-trips with its 3-D grid; a 2-D scenario refuses it.
    path = save_model(tmp_path / "m.npz", a.weights, a.scenario.network, a.stops,
                      a.srnn.grid.dims)
    saved = load_model(path, 15, (15, 15, 8))
    assert np.array_equal(saved.weights, a.weights) and saved.stops.shape[1] == 3
    with pytest.raises(Exception, match="15 x 15 x 8 grid; the scenario expects 15 x 15"):
        load_model(path, 15, (15, 15))


def test_the_3d_astar_baseline_runs_on_the_same_task():
    result = run_kinematic(scenario(text="{method: astar}", duration=8.0))
    assert result.records[-1].plan.shape == (17, 3)
    assert result.occupancy.arrays()["blocked"].shape == (20, 40, 40)


@pytest.mark.parametrize("mode", ["auto", "at_end"])
def test_a_stopped_segment_is_learned_before_the_next_plan_in_3d(monkeypatch, mode):
    """learner.learn_stopped: "auto" is "before_plan" in a 3-D box (the Drake learner's
    order); "at_end" plans first, as in the plane."""
    import srnn_drake.backends.kinematic as kinematic

    calls = []
    plan, learn = kinematic.SrnnMethod.plan, kinematic.SrnnMethod.learn
    monkeypatch.setattr(kinematic.SrnnMethod, "plan", lambda self, *a: (
        calls.append("plan"), plan(self, *a))[1])
    monkeypatch.setattr(kinematic.SrnnMethod, "learn", lambda self, p, execution, *a: (
        calls.append("learn stopped" if execution.stop_step is not None else "learn"),
        learn(self, p, execution, *a))[1])
    scenario = load_scenario(scenario_name="e1_3d",
                             scenario_text=f"{{learner: {{learn_stopped: {mode}}}}}")
    scenario.simulation_duration = 24.0
    run_kinematic(scenario)
    first = calls.index("learn stopped")  # the run stops at the sphere
    if mode == "auto":
        assert calls[first + 1] == "plan"
    else:
        assert calls[first - 1] == "plan" and calls[first + 1] == "plan"
    assert calls.count("plan") == calls.count("learn") + calls.count("learn stopped") + 1

