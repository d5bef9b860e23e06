"""Live mode for the docs: a screenshot of the running viewer, and its real-time factor.

``--docs DIR`` starts ``srnn-drake live`` (E1), opens its URL in headless
Chromium (Debian's ``chromium``) at 1280 x 800 with the controls panel open,
moves obstacle 0 to the bottom edge with the page's sliders once the tool is
away from it, waits until the process reports the move and then a safety
stop, waits until the page (which lags the run) shows a time past that stop,
and writes ``DIR/live_mode.png`` (it stops with an error if the move is
refused or does not come); the process is then ended
with SIGINT.  ``--speed S`` runs S simulated seconds of E1 three ways and
prints simulated / wall time: the live driver paced at real time, the live
driver unpaced (0.1 s chunks), and one ``AdvanceTo`` (``run_drake``), the
latter two without Meshcat.

Examples::

    python examples/live_mode.py --docs docs      # regenerates docs/live_mode.png
    python examples/live_mode.py --speed 30
"""

import argparse
import json
import os
import queue
import re
import signal
import subprocess
import sys
import tempfile
import threading
import time
from math import floor
from pathlib import Path

import numpy as np

from srnn_drake.backends.drake import run_drake
from srnn_drake.backends.live import SPARE_SLOTS, run_live
from srnn_drake.core.geometry import Obstacle
from srnn_drake.core.workspace import Workspace
from srnn_drake.scenario import load_scenario
from srnn_drake.station.browser import Chromium
from srnn_drake.station.controls import PARKED_DEFAULT, ControlState


class IdlePanel:
    """A control panel nobody touches (for timing the driver)."""

    def __init__(self, obstacles: list[Obstacle]) -> None:
        self._sliders = list(obstacles) + [PARKED_DEFAULT] * SPARE_SLOTS

    def Read(self) -> ControlState:
        return ControlState(list(self._sliders))

    def Show(self, slot: int, obstacle: Obstacle) -> None:
        pass

    def Close(self) -> None:
        pass


TARGET = (0.0, -0.6)  # the middle of the bottom edge


def _WaitLine(lines: "queue.Queue[str]", pattern: str, timeout: float) -> re.Match:
    """The first stdout line matching ``pattern``; raises on a refused move or timeout."""
    deadline = time.monotonic() + timeout
    while True:
        try:
            line = lines.get(timeout=max(deadline - time.monotonic(), 0.01))
        except queue.Empty:
            raise SystemExit(f"live_mode.py: no line matching {pattern!r} in {timeout} s")
        print(line, end="")
        if "not moved" in line:
            raise SystemExit(f"live_mode.py: the move was refused: {line.strip()}")
        match = re.search(pattern, line)
        if match:
            return match


def Screenshot(docs: Path) -> Path:
    """``docs/live_mode.png`` of a live E1 run after the arm hit the moved obstacle.

    The move waits until the tool is 0.6 units from the target (a move onto the tool
    is refused), and sets x before y (the obstacle
    passes the square's centre, where no via point is); the stop waited for comes
    after the process has reported the move, and the picture is taken once the page
    (which lags the run) shows a time past that stop.
    """
    env = dict(os.environ, DRAKE_ALLOW_NETWORK="meshcat")
    runs = tempfile.TemporaryDirectory(prefix="srnn-live-")
    with Chromium(1280, 800) as browser:  # started first: it takes a few seconds
        process = subprocess.Popen(
            [sys.executable, "-m", "srnn_drake", "live", "--duration", "120", "--out",
             str(Path(runs.name) / "run")], env=env, stdout=subprocess.PIPE, text=True)
        lines: queue.Queue[str] = queue.Queue()
        threading.Thread(target=lambda: [lines.put(x) for x in process.stdout],
                         daemon=True).start()
        try:
            url = _WaitLine(lines, r"http://localhost:\d+", 60).group(0)
            browser.Open(url, offline=False)
            browser.Evaluate(
                "new Promise(done => { const wait = () => {"
                " if (!viewer.gui_controllers['stop']) { setTimeout(wait, 50); return; }"
                " done(null); }; wait(); })")
            browser.Evaluate("viewer.gui.open(), null")  # the server cannot open it
            while np.hypot(*(_Tool(browser) - TARGET)) < 0.6:
                time.sleep(0.2)
            # One script for both sliders: the page runs its scripts behind its queue of
            # drawing messages (seconds), and two would leave the obstacle at x = 0, y = 0
            # (where the arm hits it) for that long.
            browser.Evaluate("".join(f"viewer.gui_controllers['obstacle 0 {axis}']"
                                     f".setValue({value}), " for axis, value in zip("xy", TARGET))
                             + "null")
            _WaitLine(lines, r"obstacle 0 moved to \(0\.00, -0\.60\)", 30)
            stop = float(_WaitLine(lines, r"safety stop at ([\d.]+) s", 90).group(1))
            stopped = time.monotonic()
            # The headless page draws behind the run (by 10-20 s on 2 loaded cores): wait
            # until its time counter is past that stop, so the picture shows it.
            shown = _WaitPage(browser, floor(stop) + 1, 120)
            path = docs / "live_mode.png"
            path.write_bytes(browser.Screenshot())
            behind = stop + time.monotonic() - stopped - shown[0]
            print(f"the page shows {shown[0]} s, {shown[1]} collisions "
                  f"(about {behind:.0f} s behind the run)")
        finally:
            process.send_signal(signal.SIGINT)
            process.wait(timeout=60)
    summary = Path(runs.name) / "run" / "summary.json"
    if summary.exists():
        live = json.loads(summary.read_text())["live"]
        print(f"live run with the browser connected: {live['sim_time_advanced_s']:.1f} s "
              f"simulated in {live['wall_time_running_s']:.1f} s")
    runs.cleanup()
    return path


#: The page's counters (time, collisions): the visible digit of each place (COUNTERS).
PAGE_COUNTERS = """(() => [['time', 4], ['collisions', 3]].map(([label, places]) => {
  let text = '';
  for (let place = 0; place < places; place++) for (let d = 0; d < 10; d++) {
    const digit = viewer.scene_tree.find(['replay', 'text', label, String(place), String(d)]);
    if (digit.object.visible) text += d; }
  return Number(text); }))()"""


def _WaitPage(browser: Chromium, seconds: int, timeout: float) -> tuple[int, int]:
    """(time, collisions) on the page once its time counter reaches ``seconds``."""
    deadline = time.monotonic() + timeout
    while True:
        shown = tuple(browser.Evaluate(PAGE_COUNTERS))
        if shown[0] >= seconds:
            return shown
        if time.monotonic() > deadline:
            raise SystemExit(f"live_mode.py: the page still shows {shown[0]} s after "
                             f"{timeout} s, not {seconds} s")
        time.sleep(0.5)


def _Tool(browser: Chromium) -> np.ndarray:
    """The tool's normalized position, read from the newest bead of the drawn trail."""
    tool_W = browser.Evaluate(
        "viewer.scene_tree.find(['replay', 'trail', '0']).object.position.toArray()")
    return Workspace().to_normalized(np.array([tool_W]))[0]


def Speed(duration: float) -> dict[str, float]:
    """Simulated / wall time of ``duration`` s of E1: paced live, unpaced live, one AdvanceTo."""
    scenario = load_scenario(scenario_name="e1")
    scenario.simulation_duration = duration
    out = {}
    for name, rate in (("live, paced at 1.0", 1.0), ("live, unpaced", 0.0)):
        result, _ = run_live(scenario, None, controls=IdlePanel(scenario.obstacles),
                             realtime_rate=rate, say=lambda line: None)
        live = result.summary["live"]
        out[name] = live["sim_time_advanced_s"] / live["wall_time_running_s"]
    out["one AdvanceTo (run_drake)"] = run_drake(scenario).summary["realtime_factor"]
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--docs", type=Path, default=None, help="write DIR/live_mode.png")
    parser.add_argument("--speed", type=float, default=None, metavar="S",
                        help="time S simulated seconds three ways")
    args = parser.parse_args()
    if args.docs is not None:
        print(Screenshot(args.docs))
    if args.speed is not None:
        for name, factor in Speed(args.speed).items():
            print(f"{name:>28}: {factor:.2f} x real time")
    return 0


if __name__ == "__main__":
    sys.exit(main())
