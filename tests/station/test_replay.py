"""ReplayScene / ReplayDrawer: objects set once, then only keyframes in the recording."""

import numpy as np
import pytest
from pydrake.geometry import Meshcat, MeshcatParams
from pydrake.systems.analysis import Simulator

from srnn_drake.core.plan import MentalPlan
from srnn_drake.core.workspace import Workspace
from srnn_drake.station.replay import OpenControls, ReplayFrame, ReplayLayout, ReplayScene
from srnn_drake.systems.replay_drawer import ReplayDrawer


@pytest.fixture
def meshcat(monkeypatch):
    monkeypatch.setenv("DRAKE_ALLOW_NETWORK", "meshcat")  # a localhost server, no downloads
    return Meshcat(MeshcatParams(host="localhost", port=0))


def _scene(meshcat, **kw):
    grid = np.array([[0.0, 0.0], [0.5, 0.0], [0.0, 0.5]])
    return ReplayScene(meshcat, Workspace(), [[-0.6, -0.6], [0.6, 0.6]], neuron_positions=grid,
                       neuron_spacing=0.5, layout=ReplayLayout(plan_points=5, trail_points=4,
                                                               stop_markers=2, stop_hold=1.0),
                       **kw)


class _RecordingMeshcat:
    """Stands in for Meshcat: keeps every timed property set, as the recording would."""

    def __init__(self, fps=16.0):
        self.keys, self._fps = [], fps

    def SetObject(self, *args):
        pass

    def SetTransform(self, *args):
        pass

    def SetProperty(self, path, prop, value, time=None):
        self.keys.append((path, prop, value, time))

    def get_mutable_recording(self):
        fps = self._fps
        return type("Animation", (), {"frames_per_second": lambda self: fps})()

    def track(self, path, prop):
        return [(t, v) for p, q, v, t in self.keys if p == path and q == prop]


def test_objects_exist_once(meshcat):
    _scene(meshcat)
    for path in ("/replay/plan/4", "/replay/trail/3", "/replay/stop/1", "/replay/map/2",
                 "/replay/active_via", "/replay/via/1"):
        assert meshcat.HasPath(path), path
    assert not meshcat.HasPath("/replay/plan/5")


def test_the_same_drawing_updates_a_live_viewer(meshcat):
    """Without a recording the same timed calls are accepted and sent live (a live mode's case)."""
    scene = _scene(meshcat)
    scene.Start(0.0)
    for t in (0.0, 0.2):
        scene.Update(ReplayFrame(t, np.array([t, 0.0]), plan=np.full((17, 2), t), active_via=1,
                                 stop_time=0.1, incoming_change=np.array([-1.0, 0.0, 0.0])))
    assert meshcat.HasPath("/replay/stop/0")


def test_stops_show_for_their_hold_and_the_map_only_where_inhibited():
    fake = _RecordingMeshcat(fps=10.0)
    scene = _scene(fake)
    scene.Start(0.0)
    plan = np.linspace([0.0, 0.0], [0.2, 0.1], 17)
    scene.Update(ReplayFrame(0.0, np.zeros(2), plan=plan, active_via=0))
    scene.Update(ReplayFrame(0.5, np.array([0.1, 0.0]), plan=plan, stop_time=0.45,
                             stop_point=np.array([0.12, 0.0]),
                             incoming_change=np.array([-1.0, -0.01, 0.2])))
    scene.Update(ReplayFrame(1.0, np.array([0.2, 0.0]), stop_time=0.45))  # the same stop
    scene.Update(ReplayFrame(1.6, np.array([0.3, 0.0]), stop_time=0.45))
    assert fake.track("/replay/stop/0", "visible") == [(0.0, False), (0.5, True), (1.6, False)]
    assert fake.track("/replay/stop/1", "visible") == [(0.0, False)]  # one stop, one marker
    assert fake.track("/replay/stop/0", "position")[0][1][1] == pytest.approx(0.12 * 0.3)
    assert fake.track("/replay/map/0", "visible") == [(0.0, False), (0.5, True)]
    for k in (1, 2):  # too small a loss, and a gain: not drawn
        assert fake.track(f"/replay/map/{k}", "visible") == [(0.0, False)]
    for j, t in enumerate((0.0, 0.5, 1.0, 1.6)):  # each trail slot shown once, when filled
        assert fake.track(f"/replay/trail/{j}", "visible") == [(0.0, False), (t, True)]
    assert len(fake.track("/replay/trail/0", "position")) == 4  # moved at every tick


def test_drawer_reads_ports_at_its_period():
    fake = _RecordingMeshcat()
    drawer = ReplayDrawer(_scene(fake), prior=np.zeros((3, 3)), period=0.1)
    simulator = Simulator(drawer)
    context = simulator.get_mutable_context()
    drawer.GetInputPort("tool_position").FixValue(context, [0.1, 0.2])
    drawer.GetInputPort("contact_point").FixValue(context, [np.nan, np.nan])
    drawer.GetInputPort("stop_time").FixValue(context, [np.nan])
    drawer.GetInputPort("mental_plan").FixValue(
        context, MentalPlan(np.linspace([0.0, 0.0], [0.2, 0.1], 17), start_time=0.0))
    weights = np.zeros((3, 3))
    weights[:, 1] = -0.5  # neuron 1's incoming weights fell
    drawer.GetInputPort("weights").FixValue(context, weights)
    simulator.AdvanceTo(0.35)
    assert [t for t, _ in fake.track("/replay/trail/0", "position")] == pytest.approx(
        [0.0, 0.1, 0.2, 0.3])  # 10 Hz, from the initialization on
    assert fake.track("/replay/active_via", "visible") == [(0.0, False)]  # no task connected
    assert fake.track("/replay/map/1", "visible") == [(0.0, False), (0.0, True)]
    drawer.GetInputPort("stop_time").FixValue(context, [0.3])
    drawer.GetInputPort("contact_point").FixValue(context, [0.4, 0.4])
    simulator.AdvanceTo(0.45)
    assert fake.track("/replay/stop/0", "visible")[-1] == (pytest.approx(0.4), True)


def test_open_controls_adds_one_script_before_body_end():
    html = OpenControls("<html><body><p>x</p></body></html>")
    assert html == "<html><body><p>x</p><script>viewer.gui.open();</script>\n</body></html>"


def test_changes_jump_instead_of_gliding_between_keyframes():
    fake = _RecordingMeshcat(fps=16.0)
    scene = _scene(fake)
    scene.Start(0.0)
    first = np.linspace([0.0, 0.0], [0.2, 0.0], 5)
    scene.Update(ReplayFrame(0.0, np.zeros(2), plan=first, incoming_change=np.zeros(3)))
    scene.Update(ReplayFrame(4.0, np.zeros(2), plan=first + 0.1,
                             incoming_change=np.array([-1.0, 0.0, 0.0])))
    scene.Update(ReplayFrame(8.0, np.zeros(2), plan=first + 0.1,
                             incoming_change=np.array([-1.0, -0.5, 0.0])))
    plan_end = fake.track("/replay/plan/4", "position")
    assert [t for t, _ in plan_end] == [0.0, 4.0 - 1 / 16, 4.0]  # held, then the new plan
    assert plan_end[1][1] == plan_end[0][1] != plan_end[2][1]
    assert len(fake.track("/replay/plan/4", "visible")) == 2  # hidden at start, shown once
    tile = fake.track("/replay/map/1", "scale")
    assert [t for t, _ in tile] == [0.0, 8.0 - 1 / 16, 8.0]
    assert tile[1][1] == [1.0, 0.0, 0.0] and tile[2][1] == [1.0, 0.75, 0.75]  # sqrt(.5): 9/12
    assert len(fake.track("/replay/map/2", "scale")) == 1  # never changed: no frames
