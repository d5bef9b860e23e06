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
        self.objects, self.transforms = [], {}

    def SetObject(self, path, *args):
        self.objects.append(path)

    def SetTransform(self, path, X, *args):
        self.transforms[path] = X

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


# --- a 3-D box (workspace.depth > 0): positions (u, v, w), the map as voxels ---------------

BOX = Workspace(center=[0.65, 0.0, 0.45], half_size=0.20, depth=1.0)  # e1_3d's box
GRID3 = np.array([[0.0, 0.0, 0.0], [0.5, 0.0, 0.25], [0.0, 0.5, -0.25], [0.5, 0.5, 0.0]])


def _scene3(meshcat):
    return ReplayScene(meshcat, BOX, [[-0.6, -0.6, -0.3], [0.6, 0.6, 0.3]],
                       neuron_positions=GRID3, neuron_spacing=0.25,
                       layout=ReplayLayout(plan_points=5, trail_points=4, stop_markers=2,
                                           stop_hold=1.0))


def test_a_box_draws_its_twelve_edges_and_no_map_before_learning(meshcat):
    scene = _scene3(meshcat)
    assert scene.dim == 3
    for axis in "uvw":
        for i in range(4):
            assert meshcat.HasPath(f"/replay/box/{axis}{i}")
    assert not meshcat.HasPath("/replay/square/0")
    assert not meshcat.HasPath("/replay/map/0")  # voxels are created when first needed


def test_a_box_places_plan_trail_stops_and_via_points_at_their_three_coordinates():
    fake = _RecordingMeshcat()
    scene = _scene3(fake)
    np.testing.assert_allclose(fake.transforms["/replay/via/1"].translation(),
                               BOX.to_world(np.array([0.6, 0.6, 0.3])))
    # Edge u0 runs along x_axis at v = -1, w = -depth / 2.
    np.testing.assert_allclose(fake.transforms["/replay/box/u0"].translation(),
                               BOX.to_world(np.array([0.0, -1.0, -0.5])))
    scene.Start(0.0)
    plan = np.linspace([0.0, 0.0, -0.4], [0.4, 0.2, 0.4], 9)
    tool, contact = np.array([0.1, 0.2, 0.3]), np.array([0.2, 0.2, -0.1])
    scene.Update(ReplayFrame(0.0, tool, plan=plan, active_via=1))
    scene.Update(ReplayFrame(0.2, tool, stop_time=0.15, stop_point=contact))
    ends = [fake.track(f"/replay/plan/{j}", "position")[-1][1] for j in (0, 2, 4)]
    np.testing.assert_allclose(ends, BOX.to_world(plan[[0, 4, 8]]))
    np.testing.assert_allclose(fake.track("/replay/trail/0", "position")[-1][1],
                               BOX.to_world(tool))
    np.testing.assert_allclose(fake.track("/replay/stop/0", "position")[-1][1],
                               BOX.to_world(contact))
    np.testing.assert_allclose(fake.track("/replay/active_via", "position")[-1][1],
                               BOX.to_world(np.array([0.6, 0.6, 0.3])))


def test_voxels_are_created_once_where_inhibited_and_only_changed_ones_are_sent():
    fake = _RecordingMeshcat(fps=10.0)
    scene = _scene3(fake)
    scene.Start(0.0)
    scene.Update(ReplayFrame(0.0, np.zeros(3), incoming_change=np.zeros(4)))
    assert not [p for p in fake.objects if "/map/" in p]  # nothing learned: nothing made
    # Neuron 0 the strongest (level 4 of 4), 1 at a quarter (sqrt 0.5: level 2), 2 under the
    # floor (0.05 < 0.08), 3 gained.
    change = np.array([-1.0, -0.25, -0.05, 0.3])
    scene.Update(ReplayFrame(1.0, np.zeros(3), incoming_change=change))
    assert sorted(p for p in fake.objects if "/map/" in p) == ["/replay/map/0/4",
                                                               "/replay/map/1/2"]
    np.testing.assert_allclose(fake.transforms["/replay/map/1"].translation(),
                               BOX.to_world(GRID3[1]))
    assert fake.track("/replay/map/0/4", "visible") == [(0.0, False), (1.0, True)]
    sent = len(fake.keys)
    scene.Update(ReplayFrame(1.2, np.zeros(3), incoming_change=change))  # the same map
    assert not [k for k in fake.keys[sent:] if "/map/" in k[0]]
    # Neuron 1 strengthens to the largest: its level-2 cube hides, a level-4 cube shows;
    # neuron 0 is untouched.
    sent = len(fake.keys)
    scene.Update(ReplayFrame(2.0, np.zeros(3), incoming_change=np.array([-1.0, -1.0, -0.05,
                                                                          0.3])))
    assert sorted({k[0] for k in fake.keys[sent:] if "/map/" in k[0]}) == [
        "/replay/map/1/2", "/replay/map/1/4"]
    assert fake.track("/replay/map/1/2", "visible")[-1] == (2.0, False)
    assert fake.track("/replay/map/1/4", "visible") == [(0.0, False), (2.0, True)]
    # Back to the old level: the cube made before is reused, not made again.
    scene.Update(ReplayFrame(3.0, np.zeros(3), incoming_change=change))
    assert fake.objects.count("/replay/map/1/2") == 1
    assert fake.track("/replay/map/1/2", "visible")[-1] == (3.0, True)


def test_drawer_reads_three_coordinates_in_a_box():
    fake = _RecordingMeshcat()
    drawer = ReplayDrawer(_scene3(fake), prior=np.zeros((4, 4)), period=0.1)
    simulator = Simulator(drawer)
    context = simulator.get_mutable_context()
    assert drawer.GetInputPort("tool_position").size() == 3
    assert drawer.GetInputPort("contact_point").size() == 3
    drawer.GetInputPort("tool_position").FixValue(context, [0.1, 0.2, 0.3])
    drawer.GetInputPort("contact_point").FixValue(context, [np.nan] * 3)
    drawer.GetInputPort("stop_time").FixValue(context, [np.nan])
    weights = np.zeros((4, 4))
    weights[:, 2] = -0.5
    drawer.GetInputPort("weights").FixValue(context, weights)
    simulator.AdvanceTo(0.15)
    np.testing.assert_allclose(fake.track("/replay/trail/0", "position")[-1][1],
                               BOX.to_world(np.array([0.1, 0.2, 0.3])))
    assert "/replay/map/2/4" in fake.objects


def test_live_controls_have_a_z_slider_in_a_box(meshcat):
    from srnn_drake.core.geometry import Obstacle
    from srnn_drake.station.controls import MeshcatControls

    controls = MeshcatControls(meshcat, [Obstacle(center=[0.6, 0.0, 0.3], radius=0.2), None],
                               depth=1.0)
    names = meshcat.GetSliderNames()
    assert {"obstacle 0 z", "obstacle 1 z", "obstacle 0 radius"} <= set(names)
    meshcat.SetSliderValue("obstacle 1 z", -0.4)
    state = controls.Read()
    assert state.sliders[0].center == pytest.approx([0.6, 0.0, 0.3])
    assert state.sliders[1].center == pytest.approx([0.0, 0.0, -0.4])
    meshcat.SetSliderValue("obstacle 1 z", -0.9)  # clipped to the box's depth
    assert controls.Read().sliders[1].center[2] == pytest.approx(-0.5)
    controls.Close()
