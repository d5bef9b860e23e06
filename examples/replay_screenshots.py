"""Screenshots of a replay for the docs: its first frame and a frame after learning.

Runs E1 on the Drake backend with ``--html`` (``--duration`` seconds), opens
the run's ``replay.html`` offline in headless Chromium (Debian's
``chromium``) at 1280 x 800 and writes ``replay_first_frame.png`` and
``replay_after_learning.png`` into ``--docs``; the latter a few seconds after
the arm got past the obstacle it last hit (the via point it was heading for
is reached), with the learned map on the board.  Prints the replay's size per simulated second.

Example (regenerates the README's pictures)::

    python examples/replay_screenshots.py --docs docs --duration 30
"""

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from srnn_drake.station.browser import ScreenshotReplay


def _AfterLearning(log, end: float) -> float:
    """A time just after the via point aimed at in the last collision was reached."""
    stopped = np.flatnonzero(np.isfinite(log["stop_time"]))
    if stopped.size == 0:
        return end / 2
    last = stopped[-1]
    moved_on = np.flatnonzero((np.arange(len(log["active_via"])) > last)
                              & (log["active_via"] != log["active_via"][last]))
    return min(end - 0.2, float(log["start_time"][moved_on[0]]) + 0.4 if moved_on.size
               else end - 0.2)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--docs", type=Path, default=Path("docs"), help="folder for the PNGs")
    parser.add_argument("--duration", type=float, default=30.0, help="simulated seconds")
    parser.add_argument("--scenario", default="e1", help="packaged scenario name")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="srnn-replay-") as tmp:
        run = Path(tmp) / "run"
        env = dict(os.environ, DRAKE_ALLOW_NETWORK="meshcat")  # localhost only, no downloads
        subprocess.run([sys.executable, "-m", "srnn_drake", "run", "--html", "--quiet",
                        "--scenario", args.scenario, "--duration", str(args.duration),
                        "--out", str(run)], env=env, check=True)
        log = np.load(run / "log.npz")
        end = float(log["time"][-1])  # the last 100 Hz sample: the simulated time
        later = _AfterLearning(log, end)
        html = run / "replay.html"
        shots, page = ScreenshotReplay(html, [0.0, later])
        if page.errors:
            raise SystemExit(f"the replay logged errors: {page.errors}")
        args.docs.mkdir(parents=True, exist_ok=True)
        for name, png in zip(("replay_first_frame.png", "replay_after_learning.png"), shots):
            (args.docs / name).write_bytes(png)
            print(args.docs / name)
        size = html.stat().st_size
        print(f"replay.html: {size} bytes for {end:.1f} s, {size / end / 1e3:.1f} kB per "
              f"simulated second; after-learning frame at {later:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
