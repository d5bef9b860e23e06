"""A short 3-D run's replay.html in headless Chromium: the box, plan, trail, stop and voxels.

As the 2-D test (test_replay_browser.py): the expected places come from the
run's own log.npz (plans, tool path, stops, learned map) in (u, v, w),
projected through the page's own camera; the colours are the replay's. The
run is ``e1_3d`` on the drake backend for 9.6 s (two contacts at about 7.2 s,
learning after them). Offline from file://, no console errors.
"""

import io
import os

import matplotlib.image
import numpy as np
import pytest

from srnn_drake.core.grid import StateGrid
from srnn_drake.scenario import load_scenario
from srnn_drake.station.browser import (Chromium, FindChromium, NearShare, ProjectPoints,
                                        ReplayDuration, RunReplay, ShowReplayAt)

# CI (.ci/run installs chromium) must run these tests, never skip them.
pytestmark = pytest.mark.skipif(FindChromium() is None and not os.environ.get("CI"),
                                reason="needs Debian's chromium (.ci/run installs it)")

DURATION = 9.6
EARLY = 1.0
CONTROLS_LEFT = 1030  # the open controls panel covers the frame right of this column


@pytest.fixture(scope="module")
def replay(tmp_path_factory):
    """9.6 s of e1_3d with --html, and screenshots early, just after the first stop and late."""
    out = tmp_path_factory.mktemp("replay3d") / "run"
    log = RunReplay("e1_3d", DURATION, out)
    stopped = np.flatnonzero(log["stop_step"] >= 0)
    assert stopped.size, "the run must touch the sphere once for this test"
    times = {"early": EARLY, "stop": float(log["stop_time"][stopped[0]]) + 0.25,
             "late": float(log["time"][-1]) - 0.1}
    ws = load_scenario(scenario_name="e1_3d").station.workspace
    with Chromium(1280, 800) as browser:
        browser.Open((out / "replay.html").as_uri())
        duration = ReplayDuration(browser)
        frames, pixels = {}, {}
        for name, t in times.items():
            ShowReplayAt(browser, t)
            frames[name] = matplotlib.image.imread(io.BytesIO(browser.Screenshot()))[..., :3]
            pixels[name] = _Projections(browser, ws, log, t)
        page = browser.log
    return dict(log=log, times=times, duration=duration, frames=frames, pixels=pixels,
                page=page, size=(out / "replay.html").stat().st_size)


def _Projections(browser, ws, log, t):
    """Pixels of the box, via points, plan, trail, latest stop and inhibited neurons at t."""
    def project(points):
        return np.array(ProjectPoints(browser, ws.to_world(np.asarray(points, float))))

    half = 0.5 * ws.depth
    s = np.linspace(-1.0, 1.0, 9)
    edges = np.array([[a, b, c] for a in (-1, 1) for b in (-1, 1) for c in s * half]
                     + [[a, c, b * half] for a in (-1, 1) for b in (-1, 1) for c in s]
                     + [[c, a, b * half] for a in (-1, 1) for b in (-1, 1) for c in s])
    corners = np.array([[a, b, c * half] for a in (-1, 1) for b in (-1, 1) for c in (-1, 1)])
    segment = int(np.searchsorted(log["start_time"], t, side="right") - 1)
    ticks = np.flatnonzero((log["time"] <= t) & (log["time"] > t - 5.0))[::20]  # 5 Hz
    change = log["weight_change_incoming_mean"]
    grid = StateGrid(15, change.size // 225).positions
    stopped = np.flatnonzero((log["stop_step"] >= 0) & (log["stop_time"] <= t))
    stop = (log["executed"][stopped[-1], log["stop_step"][stopped[-1]]][None] if stopped.size
            else np.zeros((0, 3)))
    via = np.array(load_scenario(scenario_name="e1_3d").via_points)
    flat = via.copy()
    flat[:, 2] = 0.0
    tool = log["tool_position"][np.argmin(np.abs(log["time"] - t))]
    return dict(edges=project(edges), corners=project(corners),
                depth_axis=project([[0, 0, -half], [0, 0, half]]), via=project(via),
                via_flat=project(flat), plan=project(log["plan"][segment]),
                trail=project(log["tool_position"][ticks]), tool=project(tool[None]),
                stop=project(stop) if stop.size else stop,
                inhibited=project(grid[change <= 0.5 * change.min()]))


def _Colour(replay, name, colour):
    """The mask of ``colour`` in frame ``name``, right of the box's leftmost corner."""
    left = replay["pixels"][name]["corners"][:, 0].min() - 5
    return _Mask(replay["frames"][name], colour, left)


def _Mask(frame, colour, left):
    """Pixels of a replay colour in the 3-D view: right of ``left`` (the legend's placard
    is left of the box) and left of the controls panel."""
    frame = frame.copy()
    frame[:, CONTROLS_LEFT:] = 0.0
    frame[:, :int(left)] = 0.0
    r, g, b = frame[..., 0], frame[..., 1], frame[..., 2]
    if colour == "plan":  # blue, not the trail's cyan
        return (b > 0.45) & (r < 0.55 * b) & (g < 0.75 * b)
    if colour == "trail":  # cyan, paler through the board
        return (g > 0.5) & (b > 0.5) & (g - r > 0.15) & (np.abs(g - b) < 0.12)
    if colour == "voxel":  # any of the purples: blue and red above green
        return (b > 0.35) & (r < 1.05 * b) & (b - g > 0.15) & (r - g > 0.1)
    if colour == "stop":  # yellow
        return (r > 0.7) & (g > 0.6) & (b < 0.4 * g)
    if colour == "via":  # green
        return (g > 0.4) & (r < 0.6 * g) & (b < 0.6 * g)
    if colour == "edge":  # the box's dark grey bars, a little warmer through the board
        return (r < 0.45) & (np.abs(r - g) < 0.03) & (r - b > -0.02) & (r - b < 0.08)
    raise ValueError(colour)


def test_page_is_offline_and_clean(replay):
    page = replay["page"]
    assert page.errors == []
    assert page.remote_requests == [], page.remote_requests
    assert abs(replay["duration"] - replay["log"]["time"][-1]) < 0.1


def test_the_camera_shows_the_whole_box_and_its_depth(replay):
    px = replay["pixels"]["early"]
    corners = px["corners"]
    assert (corners >= 0).all() and (corners[:, 0] < CONTROLS_LEFT).all()
    assert (corners[:, 1] < 800).all()
    # The depth axis (20 cm) is not seen end-on: it spans a good part of the box's width.
    depth = np.ptp(px["depth_axis"], axis=0)
    width = np.ptp(corners[:, 0])
    assert np.hypot(*depth) > 0.2 * width, (depth, width)
    for name in ("early", "late"):
        assert NearShare(_Colour(replay, name, "edge"), replay["pixels"][name]["edges"], 3) > 0.6


def test_via_points_are_drawn_at_their_depth(replay):
    px = replay["pixels"]["early"]
    assert NearShare(_Colour(replay, "early", "via"), px["via"], 4) == 1.0
    # Flattened onto w = 0 they would be elsewhere on the screen: the depth is drawn.
    assert (np.linalg.norm(px["via"] - px["via_flat"], axis=1) > 15).all()


@pytest.mark.parametrize("name", ["early", "late"])
def test_plan_beads_lie_on_the_logged_plan(replay, name):
    px = replay["pixels"][name]
    plan = _Colour(replay, name, "plan")
    assert NearShare(plan, px["plan"], 5) > 0.3
    ys, xs = np.nonzero(plan)  # blue only near the plan
    lo, hi = px["plan"].min(axis=0) - 25, px["plan"].max(axis=0) + 25
    assert ((xs >= lo[0]) & (xs <= hi[0]) & (ys >= lo[1]) & (ys <= hi[1])).mean() > 0.95


@pytest.mark.parametrize("name", ["early", "stop"])
def test_the_trail_lies_on_the_logged_path(replay, name):
    # Not "late": the last 5 s of path there run under the voxels and the stop marker.
    assert NearShare(_Colour(replay, name, "trail"), replay["pixels"][name]["trail"], 6) > 0.5


def test_the_stop_marker_shows_at_the_contact(replay):
    px = replay["pixels"]["stop"]
    assert len(px["stop"]) == 1
    # The marker is at the contact point, within the tool's radius (about 17 px) of the
    # logged tool position at the stop; drawn over the sphere, whose far side it may be on.
    assert NearShare(_Colour(replay, "stop", "stop"), px["stop"], 22) == 1.0
    assert _Colour(replay, "stop", "stop").sum() > 150
    assert NearShare(_Colour(replay, "early", "stop"), px["stop"], 22) == 0.0


def test_voxels_appear_after_learning_where_the_weights_changed(replay):
    early, late = (_Colour(replay, name, "voxel") for name in ("early", "late"))
    assert early.sum() == 0  # nothing learned yet
    assert late.sum() > 500
    assert NearShare(late, replay["pixels"]["late"]["inhibited"], 6) > 0.5


def test_frames_differ_where_the_arm_moved(replay):
    a, b = replay["frames"]["early"], replay["frames"]["late"]
    change = np.abs(a - b).max(axis=-1) > 0.1
    for name in ("early", "late"):
        assert NearShare(change, replay["pixels"][name]["tool"], 15) == 1.0
    assert change[:80, :400].mean() < 0.01
