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


def test_objects_exist_once_and_stops_expire(meshcat):
    scene = _scene(meshcat)
    for path in ("/replay/plan/4", "/replay/trail/3", "/replay/stop/1", "/replay/map/2",
                 "/replay/active_via", "/replay/via/1"):
        assert meshcat.HasPath(path), path
    assert not meshcat.HasPath("/replay/plan/5")
    meshcat.StartRecording(frames_per_second=10, set_visualizations_while_recording=False)
    scene.Start(0.0)
    plan = np.linspace([0.0, 0.0], [0.2, 0.1], 17)
    scene.Update(ReplayFrame(0.0, np.zeros(2), plan=plan, active_via=0))
    scene.Update(ReplayFrame(0.5, np.array([0.1, 0.0]), plan=plan, stop_time=0.45,
                             incoming_change=np.array([-1.0, -0.01, 0.2])))
    assert scene._stops[0] == 0.5 and scene._stops[1] is None
    assert list(scene._map_levels) == [12, 0, 0]  # only the inhibited neuron shows
    scene.Update(ReplayFrame(1.0, np.array([0.2, 0.0]), stop_time=0.45))  # the same stop
    assert scene._stops == [0.5, None]
    scene.Update(ReplayFrame(1.6, np.array([0.3, 0.0]), stop_time=0.45))
    assert scene._stops == [None, None]  # held stop_hold seconds, then hidden
    assert len(scene._trail) == 4  # the trail keeps its length


def test_drawer_reads_ports_at_its_period(meshcat):
    scene = _scene(meshcat)
    drawer = ReplayDrawer(scene, prior=np.zeros((3, 3)), period=0.1)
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
    assert len(scene._trail) == 4 and scene._active is None  # task not connected
    assert list(scene._map_levels) == [0, 12, 0]
    drawer.GetInputPort("stop_time").FixValue(context, [0.3])
    drawer.GetInputPort("contact_point").FixValue(context, [0.4, 0.4])
    simulator.AdvanceTo(0.45)
    assert scene._stops[0] is not None


def test_open_controls_adds_one_script_before_body_end():
    html = OpenControls("<html><body><p>x</p></body></html>")
    assert html == "<html><body><p>x</p><script>viewer.gui.open();</script>\n</body></html>"
