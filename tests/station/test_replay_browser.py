"""A short run's replay.html in headless Chromium: what is drawn is where it should be.

The expected regions come from the run itself (log.npz: plans, tool path,
learned map) projected through the page's own camera; the colours are the
replay's.  Offline from file://, no console errors, no requests but the page
and its inlined data.
"""

import io
import os

import matplotlib.image
import numpy as np
import pytest

from srnn_drake.core.grid import StateGrid
from srnn_drake.core.workspace import Workspace
from srnn_drake.station.browser import (Chromium, FindChromium, NearShare, ProjectPoints,
                                        ReplayDuration, RunReplay, ShowReplayAt)

# CI (.ci/run installs chromium) must run these tests, never skip them.
pytestmark = pytest.mark.skipif(FindChromium() is None and not os.environ.get("CI"),
                                reason="needs Debian's chromium (.ci/run installs it)")

EARLY, STOP, LATE = 1.0, 7.5, 9.5  # before / just after the first contact (7.3 s) / after
# the first learning (8 s)
BOARD_GAP, BOARD_THICKNESS = 0.05, 0.02  # StationConfig().scene defaults (m)
MAP_DEPTH = BOARD_GAP + BOARD_THICKNESS + 0.002  # the map lies on the board's back
STOP_DEPTH = BOARD_GAP + BOARD_THICKNESS + 0.012  # stop markers just off it
PATH_DEPTH = 0.008  # plan and trail: on the camera's side of the plane


@pytest.fixture(scope="module")
def replay(tmp_path_factory):
    """Ten seconds of E1 (one contact, one learning segment) and two screenshots."""
    out = tmp_path_factory.mktemp("replay") / "run"
    log = RunReplay("smoke", 10, out)
    ws = Workspace()
    with Chromium(1280, 800) as browser:
        browser.Open((out / "replay.html").as_uri())
        duration = ReplayDuration(browser)
        controls_open = browser.Evaluate("!viewer.gui.closed")
        frames, pixels = {}, {}
        for t in (EARLY, STOP, LATE):
            ShowReplayAt(browser, t)
            frames[t] = matplotlib.image.imread(io.BytesIO(browser.Screenshot()))[..., :3]
            pixels[t] = _Projections(browser, ws, log, t)
        page = browser.log
    return dict(log=log, duration=duration, frames=frames, pixels=pixels, page=page,
                controls_open=controls_open)


def _Projections(browser, ws, log, t):
    """Pixels of the board, obstacle, plan, tool, latest stop and inhibited neurons at t."""
    u = np.linspace(-0.95, 0.95, 9)
    board = np.array([[a, b] for a in u for b in u])
    segment = int(np.searchsorted(log["start_time"], t, side="right") - 1)
    change = log["weight_change_incoming_mean"]
    grid = StateGrid(int(round(np.sqrt(change.size)))).positions
    inhibited = grid[change <= 0.5 * change.min()]
    angles = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    obstacle = np.array([0.6, 0.0]) + 0.1 * np.column_stack([np.cos(angles), np.sin(angles)])
    tool = log["tool_position"][np.argmin(np.abs(log["time"] - t))]
    stopped = np.flatnonzero((log["stop_step"] >= 0) & (log["stop_time"] <= t))
    stop = (log["executed"][stopped[-1], log["stop_step"][stopped[-1]]][None] if stopped.size
            else np.zeros((0, 2)))

    def project(points, depth):
        return np.array(ProjectPoints(browser, ws.to_world(points) + depth * ws.normal))

    return dict(board=project(board, BOARD_GAP), map=project(inhibited, MAP_DEPTH),
                obstacle=project(obstacle, BOARD_GAP),  # its end cap, nearest the camera
                plan=project(log["plan"][segment], PATH_DEPTH), tool=project(tool[None], 0.0),
                stop=project(stop, STOP_DEPTH) if stop.size else stop,
                centre=project(np.zeros((1, 2)), 0.0)[0])


CONTROLS_LEFT = 1030  # the open controls panel covers the frame right of this column
LEGEND = (slice(240, 540), slice(0, 400))  # rows, columns: the placard left of the board


def _Mask(frame, colour):
    """Pixels of a replay colour, in the 3-D view only (not the controls panel)."""
    frame = frame.copy()
    frame[:, CONTROLS_LEFT:] = 0.0
    if colour != "text":
        frame[LEGEND] = 0.0  # its colour swatches
    r, g, b = frame[..., 0], frame[..., 1], frame[..., 2]
    if colour == "board":  # see-through beige over the bluish background: a little warmer
        return (r > 0.45) & (r - b > 0.004) & (r - b < 0.3) & (g - b > -0.01)
    # Seen through the board, the colours are paler than the scene's.
    if colour == "obstacle":  # red, not the arm's orange
        return (r > 0.5) & (g < 0.5 * r) & (b < 0.5 * r)
    if colour == "plan":  # blue, not the trail's cyan
        return (b > 0.45) & (r < 0.55 * b) & (g < 0.75 * b)
    if colour == "map":  # purple
        return (b > 0.35) & (r > 0.45 * b) & (r < 1.1 * b) & (g < 0.5 * r)
    if colour == "stop":  # yellow
        return (r > 0.7) & (g > 0.6) & (b < 0.4 * g)
    if colour == "text":  # the legend's black text (the placard is white)
        return (r < 0.4) & (np.abs(r - b) < 0.05) & (np.abs(g - b) < 0.05)
    raise ValueError(colour)


def test_page_is_offline_and_clean(replay):
    page = replay["page"]
    assert page.errors == []
    assert page.remote_requests == [], page.remote_requests
    end = replay["log"]["time"][-1]  # the last logged sample (100 Hz)
    assert abs(replay["duration"] - end) < 0.1  # the whole run is in the animation
    assert replay["controls_open"]


@pytest.mark.parametrize("t", [EARLY, LATE])
def test_board_and_obstacle_where_the_camera_puts_them(replay, t):
    frame, px = replay["frames"][t], replay["pixels"][t]
    inside = (px["board"] >= 0).all(axis=1) & (px["board"][:, 0] < CONTROLS_LEFT)
    assert inside.all()  # the whole square in view
    assert NearShare(_Mask(frame, "board"), px["board"], 2) > 0.6
    assert NearShare(_Mask(frame, "obstacle"), px["obstacle"], 2) > 0.6
    # The square spans a good part of the frame (it filled ~150 px before).
    assert np.ptp(px["board"][:, 0]) > 250 and np.ptp(px["board"][:, 1]) > 350


@pytest.mark.parametrize("t", [EARLY, LATE])
def test_plan_beads_lie_on_the_logged_plan(replay, t):
    frame, px = replay["frames"][t], replay["pixels"][t]
    plan = _Mask(frame, "plan")
    assert NearShare(plan, px["plan"], 5) > 0.15  # the wrist hides the beads behind the tool
    # Blue only near the plan: every blue pixel within the plan's box (+ 25 px).
    ys, xs = np.nonzero(plan)
    lo, hi = px["plan"].min(axis=0) - 25, px["plan"].max(axis=0) + 25
    assert ((xs >= lo[0]) & (xs <= hi[0]) & (ys >= lo[1]) & (ys <= hi[1])).mean() > 0.95


def test_learned_map_appears_after_learning_where_the_weights_changed(replay):
    early, late = (_Mask(replay["frames"][t], "map") for t in (EARLY, LATE))
    assert early.sum() == 0  # nothing learned yet
    assert late.sum() > 500
    assert NearShare(late, replay["pixels"][LATE]["map"], 4) > 0.5


def test_frames_differ_where_the_arm_moved(replay):
    a, b = replay["frames"][EARLY], replay["frames"][LATE]
    change = np.abs(a - b).max(axis=-1) > 0.1
    for t in (EARLY, LATE):
        assert NearShare(change, replay["pixels"][t]["tool"], 15) == 1.0
    assert change[:80, :400].mean() < 0.01  # the background far from the arm stays put


def test_the_board_reads_as_the_figures_draw_it(replay):
    # E1's obstacle is on the right edge (x = 0.6): right of the square's centre on screen.
    for t in (EARLY, LATE):
        px = replay["pixels"][t]
        assert px["obstacle"][:, 0].min() > px["centre"][0] + 50
        red = np.argwhere(_Mask(replay["frames"][t], "obstacle"))
        assert red.size and np.median(red[:, 1]) > px["centre"][0] + 50


def test_the_stop_marker_and_the_plan_show_at_the_stop(replay):
    frame, px = replay["frames"][STOP], replay["pixels"][STOP]
    assert len(px["stop"]) == 1
    assert NearShare(_Mask(frame, "stop"), px["stop"], 6) == 1.0
    assert _Mask(frame, "stop").sum() > 150  # a marker, not a sliver behind the obstacle
    assert NearShare(_Mask(frame, "plan"), px["plan"], 5) > 0.35
    assert NearShare(_Mask(replay["frames"][EARLY], "stop"), px["stop"], 6) == 0.0



def test_legend_and_counters_are_on_screen(replay):
    text = {t: _Mask(replay["frames"][t], "text")[LEGEND] for t in (EARLY, STOP, LATE)}
    assert text[EARLY].sum() > 400  # the legend's words and the counters' labels
    px = replay["pixels"][EARLY]
    assert px["board"][:, 0].min() > LEGEND[1].stop  # beside the board, not on it
    # The counters change (time, collisions, learning) where the legend is.
    for a, b in ((EARLY, STOP), (STOP, LATE)):
        assert (text[a] != text[b]).sum() > 20
