"""``srnn-drake live`` driven from headless Chromium, as a person would drive it.

The test loads the printed URL, looks where the tool is (the newest bead of
the drawn trail), and moves obstacle 0 from the right edge to the middle of
the edge farthest from the tool with the page's own slider controllers
(dat.GUI ``setValue``, which sends the value to the server over Meshcat's
websocket). It waits until the process reports a safety stop after the
move, then ends it with SIGINT. The run folder must record the move and a
stop next to the new place.
"""

import json
import os
import signal
import time

import numpy as np
import pytest
import yaml

from srnn_drake.core.workspace import Workspace
from srnn_drake.station.browser import Chromium, FindChromium, MoveObstacleFromPage, StartLive

pytestmark = pytest.mark.skipif(FindChromium() is None and not os.environ.get("CI"),
                                reason="needs Debian's chromium (.ci/run installs it)")

RADIUS, OLD_CENTER = 0.2, np.array([0.6, 0.0])
# Middles of the other edges of E1's square loop, where the obstacle may go.
TARGETS = np.array([[0.0, -0.6], [0.0, 0.6], [-0.6, 0.0]])
TOOL_RADIUS = 0.1 / 3  # StationConfig().tool_radius (m) in units of 0.30 m


@pytest.fixture(scope="module")
def live(tmp_path_factory):
    out = tmp_path_factory.mktemp("live") / "run"
    with Chromium(1280, 800) as browser:  # started first: it takes a few seconds
        process, lines, names, tool_W = StartLive(browser, "smoke", out)
        try:
            tool = Workspace().to_normalized(np.array([tool_W]))[0]
            order = np.argsort(-np.linalg.norm(TARGETS - tool, axis=1))
            moved, target = MoveObstacleFromPage(browser, lines, TARGETS[order], "xy")
            lines.Wait(r"safety stop at", 60, start=moved)
            time.sleep(1.5)  # the stop's segment (0.8 s at real time) ends and is recorded
            screenshot = browser.Screenshot()
        finally:
            process.send_signal(signal.SIGINT)
            process.wait(timeout=60)  # stdout stays with the reader thread
            err = process.stderr.read()
    return dict(out=out, names=names, target=target, tool=tool, lines=lines.lines,
                returncode=process.returncode,
                err=err, screenshot=screenshot, log=browser.log)


def test_the_panel_has_every_control(live):
    names = live["names"]
    for slot in range(4):  # the scenario's obstacle and three spare slots
        assert {f"obstacle {slot} {a}" for a in ("x", "y", "radius")} <= set(names)
    assert {"add obstacle", "remove obstacle", "reset network", "pause", "stop"} <= set(names)
    assert live["log"].errors == []


def test_sigint_ends_it_cleanly_with_the_run_folder(live):
    assert live["returncode"] == 130, live["err"]
    assert "ended by signal" in live["err"]
    summary = json.loads((live["out"] / "summary.json").read_text())
    assert summary["complete"] is False and summary["live"]["ended_by"] == "signal"
    assert summary["segments"] >= 1
    assert not list(live["out"].parent.glob(".run.partial-*"))


def test_the_slider_move_is_in_the_run_folder(live):
    summary = json.loads((live["out"] / "summary.json").read_text())
    moves = [c for c in summary["live"]["changes"] if c["action"] == "move"]
    target = live["target"]
    assert moves and moves[-1]["slot"] == 0 and moves[-1]["center"] == pytest.approx(target)
    events = yaml.safe_load((live["out"] / "scenario.yaml").read_text())["events"]
    assert events[-1]["move_obstacle"] == 0
    assert events[-1]["center"] == pytest.approx(target)


def test_the_safety_stop_responds_at_the_new_place(live):
    summary = json.loads((live["out"] / "summary.json").read_text())
    moved_at = [c for c in summary["live"]["changes"] if c["action"] == "move"][-1]["time"]
    log = np.load(live["out"] / "log.npz")
    after = [(s, e) for s, e, t in zip(log["stop_step"], log["executed"], log["stop_time"])
             if s >= 0 and t > moved_at]
    assert after, f"no stop after the move at {moved_at} s in the run folder"
    for step, executed in after:
        point = executed[step]
        gap = np.hypot(*(point - live["target"])) - RADIUS
        assert -0.01 < gap < TOOL_RADIUS + 0.05, (point, live["target"])
        assert np.hypot(*(point - OLD_CENTER)) - RADIUS > 0.3
