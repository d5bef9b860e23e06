"""``srnn-drake live --scenario e1_3d`` driven from headless Chromium (the 3-D form of
``test_live_browser.py``).

The test loads the printed URL, reads where the tool is (the newest bead of the drawn
trail), and moves obstacle 0 (the sphere) into the middle of the loop's edge farthest from
the tool with the page's own x, y and z slider controllers. It waits until the process
reports a safety stop after the move, takes a screenshot, then ends the run with SIGINT.
The run folder must record the move in three coordinates, the reported contact must lie on
the moved sphere, and the picture must show the sphere at its new place.
"""

import io
import json
import os
import signal
import time

import matplotlib.image
import numpy as np
import pytest

from srnn_drake.core.geometry import Obstacle, surface_distance
from srnn_drake.scenario import load_scenario
from srnn_drake.station.browser import (Chromium, FindChromium, MoveObstacleFromPage, NearShare,
                                        ProjectPoints, StartLive)

pytestmark = pytest.mark.skipif(FindChromium() is None and not os.environ.get("CI"),
                                reason="needs Debian's chromium (.ci/run installs it)")

SCENARIO = load_scenario(scenario_name="e1_3d")
OLD = SCENARIO.obstacles[0]
# Middles of the loop's other edges (via points at w = -0.3 and +0.3), where the sphere may go.
TARGETS = np.array([[0.0, -0.6, 0.0], [0.0, 0.6, 0.0], [-0.6, 0.0, -0.3]])
CONTROLS_LEFT = 1030  # the open controls panel covers the frame right of this column
NUMBER = r"(-?\d\.\d{3})"


@pytest.fixture(scope="module")
def live(tmp_path_factory):
    out = tmp_path_factory.mktemp("live3d") / "run"
    ws = SCENARIO.station.workspace
    with Chromium(1280, 800) as browser:
        process, lines, names, tool_W = StartLive(browser, "e1_3d", out)
        try:
            tool = ws.to_normalized(np.array([tool_W]), dim=3)[0]
            order = np.argsort(-np.linalg.norm(TARGETS - tool, axis=1))
            moved, target = MoveObstacleFromPage(browser, lines, TARGETS[order], "xyz")
            stop, match = lines.Wait(
                rf"safety stop at [\d.]+ s, contact at \({NUMBER}, {NUMBER}, {NUMBER}\)", 90,
                start=moved)
            contact = np.array([float(v) for v in match.groups()])
            time.sleep(1.5)  # the page draws behind the run; the stop's segment ends
            png = browser.Screenshot()
            (out.parent / "live3d.png").write_bytes(png)  # kept beside the run, for a look
            frame = matplotlib.image.imread(io.BytesIO(png))[..., :3]
            pixels = {name: np.array(ProjectPoints(browser, ws.to_world(np.array([p]))))
                      for name, p in (("new", target), ("old", OLD.center))}
        finally:
            process.send_signal(signal.SIGINT)
            process.wait(timeout=60)  # stdout stays with the reader thread
            err = process.stderr.read()
    return dict(out=out, names=names, target=target, contact=contact, frame=frame,
                pixels=pixels, lines=lines.lines, returncode=process.returncode, err=err,
                log=browser.log)


def test_the_panel_has_xyz_sliders_for_every_slot(live):
    names = set(live["names"])
    for slot in range(4):  # the sphere and three spare slots
        assert {f"obstacle {slot} {a}" for a in ("x", "y", "z", "radius")} <= names
    assert live["log"].errors == []


def test_sigint_ends_it_cleanly_with_the_move_in_the_run_folder(live):
    assert live["returncode"] == 130, live["err"]
    summary = json.loads((live["out"] / "summary.json").read_text())
    assert summary["live"]["ended_by"] == "signal"
    moves = [c for c in summary["live"]["changes"] if c["action"] == "move"]
    assert moves and moves[-1]["center"] == pytest.approx(live["target"])


def test_the_stop_after_the_move_is_at_the_moved_sphere(live):
    moved = Obstacle(center=list(live["target"]), radius=OLD.radius)
    # The reported contact is SceneGraph's witness point on the obstacle (printed to 1e-3).
    assert abs(float(surface_distance(live["contact"][None], moved)[0])) < 0.005
    assert float(surface_distance(live["contact"][None], OLD)[0]) > 0.3


def test_the_picture_shows_the_sphere_at_its_new_place(live):
    frame = live["frame"].copy()
    frame[:, CONTROLS_LEFT:] = 0.0
    r, g, b = frame[..., 0], frame[..., 1], frame[..., 2]
    # The obstacle's red, paler behind the translucent voxels of what was learned there:
    # red over green and blue, green and blue alike (not the arm's orange, not a purple).
    red = (r > 0.5) & (r - g > 0.2) & (r > 1.3 * b) & (np.abs(g - b) < 0.1)
    assert NearShare(red, live["pixels"]["new"], 8) == 1.0
    assert NearShare(red, live["pixels"]["old"], 8) == 0.0
