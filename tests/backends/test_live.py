"""Live mode's driver without a browser: a scripted control panel on the drake backend."""

import copy
import re

import numpy as np
import pytest
from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed

from srnn_drake.backends.live import LiveWorld, run_live, with_spare_slots
from srnn_drake.builder import BuildOnlineLoop
from srnn_drake.core.errors import ConfigError
from srnn_drake.core.geometry import Obstacle
from srnn_drake.core.timeline import Event
from srnn_drake.scenario import Scenario, load_scenario
from srnn_drake.station.controls import ADD, PAUSE, REMOVE, RESET, STOP, ControlState

MOVED = Obstacle(center=[0.0, -0.6], radius=0.2)  # from the right edge to the bottom one


class ScriptedPanel:
    """The control panel's interface, driven by (read number, what) steps.

    The driver reads once per 0.1 s chunk (and once per pause tick), so read k
    of a run without pauses happens at k * 0.1 s simulated.
    """

    def __init__(self, scenario, steps, spare=3):
        self.sliders = [copy.deepcopy(o) for o in scenario.obstacles]
        self.sliders += [Obstacle(center=[0.0, 0.0], radius=0.15)] * spare
        self.steps = list(steps)
        self.reads = 0
        self.shown = []
        self.closed = False

    def Read(self):
        clicks = {}
        while self.steps and self.steps[0][0] <= self.reads:
            _, what = self.steps.pop(0)
            if isinstance(what, tuple):
                slot, obstacle = what
                self.sliders[slot] = obstacle
            else:
                clicks[what] = clicks.get(what, 0) + 1
        self.reads += 1
        return ControlState(list(self.sliders), clicks)

    def Show(self, slot, obstacle):
        self.shown.append((slot, obstacle))
        self.sliders[slot] = obstacle

    def Close(self):
        self.closed = True


def _smoke(duration):
    scenario = load_scenario(scenario_name="smoke")
    scenario.simulation_duration = duration
    return scenario


@pytest.fixture(scope="module")
def moved_run():
    """12 s of E1 with the obstacle moved to the bottom edge at 1.0 s (mid-segment)."""
    scenario = _smoke(12.0)
    panel = ScriptedPanel(scenario, [(10, (0, MOVED))])  # read 10: at 1.0 s
    result, ended = run_live(scenario, None, controls=panel, realtime_rate=0.0,
                             say=lambda line: None)
    return scenario, panel, result, ended


def test_an_added_obstacle_stops_the_tool_at_once_not_at_the_segment_boundary(moved_run):
    scenario, _, first, ended = moved_run
    assert ended == "duration" and first.summary["complete"] is True
    # Up to 1.0 s both runs are the same: put a small obstacle at 1.0 s where the
    # tool will be at 1.4 s, inside the segment 0.8-1.6 s.
    t, tool = first.extra_logs["time"], first.extra_logs["tool_position"]
    ahead = Obstacle(center=tool[np.argmin(np.abs(t - 1.4))].tolist(), radius=0.08)
    scenario = _smoke(2.4)
    panel = ScriptedPanel(scenario, [(10, (1, ahead)), (10, ADD)])
    result, _ = run_live(scenario, None, controls=panel, realtime_rate=0.0,
                         say=lambda line: None)
    assert [c["action"] for c in result.summary["live"]["changes"]] == ["add"]
    stop = result.records[1]
    # Applied at the 1.6 s boundary instead, the stop would come at 1.6 s or later.
    assert stop.stop_step is not None and 1.0 < stop.stop_time < 1.4
    p = stop.executed[stop.stop_step]
    assert np.hypot(*(p - ahead.center)) - ahead.radius < scenario.tool_radius + 0.05


def test_the_safety_stop_fires_at_the_new_place(moved_run):
    _, _, result, _ = moved_run
    stops = [r for r in result.records if r.stop_step is not None]
    assert stops, "no safety stop in 12 s"
    tool = result.scenario.tool_radius
    for record in stops:
        p = record.executed[record.stop_step]
        gap_new = np.hypot(*(p - MOVED.center)) - MOVED.radius
        gap_old = np.hypot(*(p - [0.6, 0.0])) - 0.2
        assert -0.01 < gap_new < tool + 0.05, (p, gap_new)
        assert gap_old > 0.1  # not where the obstacle was


def test_the_move_is_recorded_as_a_timeline_event(moved_run):
    _, _, result, _ = moved_run
    (change,) = result.summary["live"]["changes"]
    assert change == {"time": 1.0, "action": "move", "slot": 0, "center": [0.0, -0.6],
                      "radius": 0.2}
    (event,) = result.scenario.events
    assert (event.time, event.move_obstacle, event.center) == (1.0, 0, [0.0, -0.6])
    # The run folder's scenario.yaml reloads: the move from the 1.6 s boundary.
    reloaded = yaml_load_typed(schema=Scenario, data=yaml_dump_typed(result.scenario))
    phases = reloaded.timeline().phases
    assert [p.start for p in phases] == [0.0, 1.6]
    assert phases[1].obstacles[0].center == [0.0, -0.6]


def test_add_remove_pause_reset_and_stop():
    scenario = _smoke(4.0)
    # Reads 6-9 are paused (no advance): read k >= 10 is at 0.6 + (k - 10) * 0.1 s.
    panel = ScriptedPanel(scenario, [
        (2, (1, Obstacle(center=[-0.6, 0.0], radius=0.1))), (2, ADD),
        (5, (0, Obstacle(center=[0.6, -0.6], radius=0.2))),  # on a via point: refused
        (6, PAUSE), (10, PAUSE), (16, REMOVE), (17, RESET), (24, STOP)])
    lines = []
    result, ended = run_live(scenario, None, controls=panel, realtime_rate=0.0,
                             say=lines.append)
    assert ended == "stop button" and result.summary["complete"] is False
    assert panel.closed
    actions = [(c["action"], c["slot"]) for c in result.summary["live"]["changes"]]
    assert actions == [("add", 1), ("remove", 1), ("reset_network", None)]
    assert panel.shown == [(0, Obstacle(center=[0.6, 0.0], radius=0.2))]  # slider put back
    assert any("not moved: it would cover via point 1" in line for line in lines)
    # Four paused reads did not advance the simulation (2.4 s without the pause).
    assert result.summary["live"]["sim_time_advanced_s"] == pytest.approx(2.0, abs=1e-6)
    # Stopped at 2.0 s: two finished segments. The remove (1.2 s) would take effect
    # at 1.6 s, after the last finished segment starts (0.8 s): not a rerunnable event.
    assert result.summary["segments"] == 2
    assert [e.add_obstacle is not None for e in result.scenario.events] == [True]


def test_world_numbers_obstacles_as_the_timeline_does():
    scenario = _smoke(8.0)
    world = LiveWorld(scenario, 3)
    a, b = Obstacle([0.0, 0.2], 0.1), Obstacle([-0.2, 0.0], 0.1)
    world.add(0.1, 1, a)
    world.remove(1.0, 0)
    world.add(1.7, 0, b)  # slot 0 again, but a new obstacle: index 2
    world.move(2.5, 0, Obstacle([-0.3, 0.0], 0.1))
    recorded = world.recorded(segments=4)  # 3.2 s: last start 2.4 s
    assert [(e.time, e.remove_obstacle, e.move_obstacle) for e in recorded.events] == [
        (0.1, None, None), (1.0, 0, None), (1.7, None, None)]  # the move at 2.5 s -> 3.2 s
    assert recorded.simulation_duration == pytest.approx(3.2)
    timeline = recorded.timeline()
    assert timeline.slots_at(3.0) == [None, a, b]


def test_world_refuses_a_placement_on_a_via_point_or_the_tool():
    world = LiveWorld(_smoke(8.0), 2)
    assert world.refusal(Obstacle([0.0, 0.0], 0.2), np.array([0.5, 0.5])) is None
    assert "via point 3" in world.refusal(Obstacle([-0.6, 0.5], 0.2), np.array([0.0, 0.0]))
    assert "the tool" in world.refusal(Obstacle([0.0, 0.0], 0.2), np.array([0.1, 0.0]))


def test_spare_slots_are_parked_station_slots():
    scenario = with_spare_slots(_smoke(8.0), 3)
    assert scenario.timeline().slots_at(0.0) == [Obstacle([0.6, 0.0], 0.2), None, None, None]


def test_set_weights_replaces_the_learners_weights():
    loop = BuildOnlineLoop(_smoke(8.0))
    context = loop.diagram.CreateDefaultContext()
    changed = loop.initial_weights * 0.5
    loop.learner.SetWeights(context, changed)
    np.testing.assert_array_equal(loop.final_weights(context), changed)
    loop.learner.SetWeights(context, loop.srnn.initial_weights())
    np.testing.assert_array_equal(loop.final_weights(context), loop.initial_weights)


def test_scenario_events_and_a_missing_panel_are_config_errors():
    scenario = _smoke(8.0)
    scenario.events = [Event(time=1.0, remove_obstacle=0)]
    with pytest.raises(ConfigError, match="^events: live mode"):
        run_live(scenario, None, controls=ScriptedPanel(scenario, []))
    with pytest.raises(ConfigError, match="needs a Meshcat or a control panel"):
        run_live(_smoke(8.0), None)


@pytest.mark.parametrize("argv, message", [
    (["--port", "70000"], "--port must be in [1, 65535], got 70000"),
    (["--duration", "-1"], "simulation_duration must be > 0 s"),
    ([], "Meshcat is disabled by DRAKE_ALLOW_NETWORK"),  # the tests run with it "none"
])
def test_bad_live_input_is_one_line_and_exit_2(tmp_path, capsys, monkeypatch, argv, message):
    from srnn_drake.cli import main

    monkeypatch.setenv("DRAKE_ALLOW_NETWORK", "none")
    out = tmp_path / "run"
    assert main(["live", "--scenario", "smoke", "--out", str(out), *argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err, err
    assert not out.exists()


def test_sigterm_ends_the_cli_cleanly(tmp_path):
    """The real command on a free port (no browser): SIGTERM, exit 130, the folder written."""
    import json
    import os
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "run"
    env = dict(os.environ, DRAKE_ALLOW_NETWORK="meshcat")  # localhost only
    process = subprocess.Popen(
        [sys.executable, "-m", "srnn_drake", "live", "--scenario", "smoke", "--duration",
         "60", "--out", str(out)], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        text=True, cwd=tmp_path)  # cwd: import the installed package, not the source tree
    assert "open http://localhost:" in process.stdout.readline()
    time.sleep(2.0)  # paced at real time: two segments
    process.send_signal(signal.SIGTERM)
    _, err = process.communicate(timeout=60)
    assert process.returncode == 130, err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] is False and summary["live"]["ended_by"] == "signal"
    assert 1 <= summary["segments"] <= 4
    assert 0.8 < summary["realtime_factor"] < 1.05  # paced at real time


def test_reset_puts_the_learned_weights_back_to_the_prior():
    scenario = _smoke(12.0)
    # E1 learns at 8.0 s (contact at 7.3 s); reset at 9.0 s, stop at 9.1 s (before the
    # next learning at the 9.6 s boundary).
    panel = ScriptedPanel(scenario, [(90, RESET), (91, STOP)])
    result, ended = run_live(scenario, None, controls=panel, realtime_rate=0.0,
                             say=lambda line: None)
    assert ended == "stop button"
    assert result.summary["learning_segments"] >= 1  # there was something to undo
    assert [c["action"] for c in result.summary["live"]["changes"]] == ["reset_network"]
    np.testing.assert_array_equal(result.weights, result.initial_weights)


def test_pacing_restarts_after_a_pause():
    """Without ``ResetStatistics`` on resume the Simulator catches up (1 s in ~0.16 s)."""
    import time

    class Stamped(ScriptedPanel):
        def Read(self):
            self.stamps = getattr(self, "stamps", []) + [time.perf_counter()]
            return super().Read()

    scenario = _smoke(1.6)
    panel = Stamped(scenario, [(2, PAUSE), (12, PAUSE)])  # ten reads paused: 1 s of wall
    run_live(scenario, None, controls=panel, realtime_rate=1.0, say=lambda line: None)
    assert panel.stamps[12] - panel.stamps[2] > 0.9
    assert panel.stamps[22] - panel.stamps[12] > 0.9  # 1 s simulated after the resume


def test_live_mode_in_a_3d_box_moves_a_sphere_and_stops_at_it():
    """e1_3d: the sphere moved by its x, y and z sliders at 1.0 s to where the tool will be
    at 2.0 s (from a run without the move); the tool stops at the moved sphere, and the
    record has the 3-D move. Then a sphere is added into one of the three parked slots (which
    share one place) at 2.5 s, and the run goes on to its end."""
    scenario = load_scenario(scenario_name="e1_3d")
    scenario.simulation_duration = 3.2

    def run(steps):
        panel = ScriptedPanel(scenario, steps)
        panel.sliders[1:] = [Obstacle(center=[0.0, 0.0, 0.0], radius=0.1)] * 3
        lines = []
        result, ended = run_live(scenario, None, controls=panel, realtime_rate=0.0,
                                 say=lines.append)
        assert ended == "duration"
        return result, lines

    free, _ = run([])
    t, tool = free.extra_logs["time"], free.extra_logs["tool_position"]
    assert tool.shape[1] == 3
    moved = Obstacle(center=tool[np.argmin(np.abs(t - 2.0))].tolist(), radius=0.1)
    result, lines = run([(10, (0, moved)), (25, ADD)])
    change, added = result.summary["live"]["changes"][:2]
    assert change["action"] == "move" and change["center"] == pytest.approx(moved.center)
    assert added["action"] == "add" and added["center"] == pytest.approx([0.0, 0.0, 0.0])
    assert result.summary["sim_time_s"] == pytest.approx(3.2)
    assert result.scenario.events[-1].center == pytest.approx(moved.center)  # the add (2.5 s)
    # takes effect at 3.2 s, after the last finished segment: not a rerunnable event
    stops = [r.executed[r.stop_step] for r in result.records if r.stop_step is not None]
    assert stops, lines
    # The first stop is at the moved sphere: the tool's tip within its radius, the stop
    # margin and 4 mm of the rim (the tool's stick, behind the tip, may come closer first);
    # every stop is at the new place, not the old one.
    ws = scenario.station.workspace
    reach = scenario.tool_radius + ws.to_units(scenario.station.safety.margin + 0.004)
    gap = np.linalg.norm(stops[0] - moved.center) - moved.radius
    assert -0.01 < gap < reach, (stops[0], moved.center)
    old = scenario.obstacles[0]
    for point in stops:
        assert (np.linalg.norm(point - moved.center) - moved.radius
                < np.linalg.norm(point - old.center) - old.radius - 0.2), point
    assert any(re.search(r"contact at \(-?\d\.\d{3}, -?\d\.\d{3}, -?\d\.\d{3}\)", line)
               for line in lines), lines
