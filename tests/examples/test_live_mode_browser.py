"""``examples/live_mode.py --docs DIR`` run as a user would, with headless Chromium.

The example moves obstacle 0 with the page's sliders to (0, -0.6), waits for
the process to report the move and a safety stop after it, and writes
``DIR/live_mode.png``. The test checks what it prints, its exit code and the
picture. ``tests/station/test_live_browser.py`` drives live mode itself; this
test covers the example's own claim.
"""

import os
import re
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from matplotlib.image import imread

from srnn_drake.station.browser import FindChromium

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "live_mode.py"
TARGET, OLD_CENTER, RADIUS = np.array([0.0, -0.6]), np.array([0.6, 0.0]), 0.2
TOOL_RADIUS = 0.1 / 3  # StationConfig().tool_radius (m) in units of 0.30 m
TIMEOUT = 240  # s; the run itself takes about a minute on 2 loaded cores

pytestmark = [
    pytest.mark.skipif(FindChromium() is None and not os.environ.get("CI"),
                       reason="needs Debian's chromium (.ci/run installs it)"),
    pytest.mark.skipif(not EXAMPLE.exists(), reason="examples/ is not installed"),
]

MOVED = re.compile(r"^obstacle 0 moved to \(0\.00, -0\.60\) radius [\d.]+ at ([\d.]+) s$")
STOP = re.compile(r"^safety stop at ([\d.]+) s, contact at \((-?[\d.]+), (-?[\d.]+)\)$")
PAGE = re.compile(r"^the page shows (\d+) s, (\d+) collisions ")


def _Run(out: Path) -> tuple[int, list[str], str]:
    """Exit code, stdout lines and stderr of the example; its process group dies on timeout."""
    env = dict(os.environ, MPLBACKEND="Agg")
    env.pop("DRAKE_ALLOW_NETWORK", None)  # the example allows meshcat for its child
    process = subprocess.Popen([sys.executable, str(EXAMPLE), "--docs", str(out)],
                               cwd=out, env=env, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        stdout, stderr = process.communicate(timeout=TIMEOUT)
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)  # the example, its live run and chromium
        stdout, stderr = process.communicate()
        pytest.fail(f"live_mode.py took over {TIMEOUT} s:\n{stdout}\n{stderr}")
    return process.returncode, stdout.splitlines(), stderr


def test_live_mode_example_moves_the_obstacle_and_stops_there(tmp_path):
    code, lines, err = _Run(tmp_path)
    shown = "\n".join(lines) + "\n" + err
    assert code == 0, shown
    moved = [i for i, line in enumerate(lines) if MOVED.match(line)]
    assert len(moved) == 1, shown
    assert not any("not moved" in line for line in lines), shown
    moved_at = float(MOVED.match(lines[moved[0]]).group(1))
    stops = [STOP.match(line) for line in lines[moved[0] + 1:]]
    stops = [m for m in stops if m and float(m.group(1)) > moved_at]
    assert stops, f"no safety stop after the move at {moved_at} s:\n{shown}"
    contact = np.array([float(stops[0].group(2)), float(stops[0].group(3))])
    gap = np.hypot(*(contact - TARGET)) - RADIUS
    assert -0.01 < gap < TOOL_RADIUS + 0.05, (contact, shown)  # on the moved obstacle's rim
    assert np.hypot(*(contact - OLD_CENTER)) - RADIUS > 0.3, (contact, shown)
    # The picture was taken once the page had drawn that stop (it lags the process).
    page = [m for m in map(PAGE.match, lines) if m]
    assert len(page) == 1, shown
    first_after = lines.index(stops[0].group(0))
    stops_so_far = sum(bool(STOP.match(line)) for line in lines[:first_after + 1])
    assert int(page[0].group(1)) > float(stops[0].group(1)), shown
    assert int(page[0].group(2)) >= stops_so_far, shown
    png = tmp_path / "live_mode.png"
    assert lines[-1] == str(png), shown
    image = imread(png)[..., :3]
    assert image.shape == (800, 1280, 3)
    colours = np.unique((image * 255).astype(np.uint8).reshape(-1, 3), axis=0)
    assert len(colours) > 200 and image.std() > 0.05, (len(colours), image.std())
