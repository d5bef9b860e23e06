"""Headless Chromium driven over the Chrome DevTools protocol, stdlib only.

Used to screenshot a replay (``srnn-drake screenshots``) and by the browser
tests.  The browser is Debian's ``chromium``; the protocol runs over the pipe
that ``--remote-debugging-pipe`` opens on file descriptors 3 (commands in)
and 4 (replies out), messages separated by NUL bytes, so no websocket
library is needed.
"""

from __future__ import annotations

import base64
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO

import numpy as np

from srnn_drake.core.errors import ConfigError

#: Flags that give software WebGL in a container without a display or sandbox.
FLAGS = ("--headless=new", "--no-sandbox", "--use-gl=angle", "--use-angle=swiftshader",
         "--enable-unsafe-swiftshader", "--disable-gpu-sandbox", "--no-first-run",
         "--no-default-browser-check", "--disable-extensions", "--mute-audio",
         "--disable-background-networking", "--disable-component-update",
         "--disable-sync", "--hide-scrollbars")


def FindChromium() -> str | None:
    """Path of the chromium executable, or None when it is not installed."""
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path is not None:
            return path
    return None


@dataclass
class PageLog:
    """What the page did: console errors, exceptions and the URLs it requested."""

    errors: list[str] = field(default_factory=list)
    requests: list[str] = field(default_factory=list)

    @property
    def remote_requests(self) -> list[str]:
        """The requests that were not for the page's own file or inline data."""
        return [u for u in self.requests if not u.startswith(("data:", "file://"))]


class Chromium:
    """One headless browser with one page; use as a context manager.

    ``Open`` loads a URL with the network emulated offline and records console
    errors, uncaught exceptions and every request into ``log``.
    """

    def __init__(self, width: int = 1280, height: int = 800, timeout: float = 60.0) -> None:
        executable = FindChromium()
        if executable is None:
            raise ConfigError("chromium: not installed (Debian: apt-get install chromium)")
        self._timeout = timeout
        self._size = (width, height)
        self._profile = tempfile.TemporaryDirectory(prefix="srnn-chromium-")
        to_child_r, self._to_child = os.pipe()
        self._from_child, from_child_w = os.pipe()

        def fds() -> None:
            os.dup2(to_child_r, 3)
            os.dup2(from_child_w, 4)

        self._process = subprocess.Popen(
            [executable, *FLAGS, "--remote-debugging-pipe",
             f"--user-data-dir={self._profile.name}", f"--window-size={width},{height}",
             "about:blank"],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            pass_fds=(3, 4), preexec_fn=fds)
        os.close(to_child_r)
        os.close(from_child_w)
        self._buffer = b""
        self._next_id = 0
        self._session: str | None = None
        self.log = PageLog()

    def __enter__(self) -> Chromium:
        return self

    def __exit__(self, *exc) -> None:
        self.Close()

    def Close(self) -> None:
        """Ends the browser (politely, then by force) and removes its profile."""
        if self._process.poll() is None:
            try:
                self._Send("Browser.close", session=False, wait=False)
                self._process.wait(timeout=10)
            except (OSError, subprocess.TimeoutExpired):
                self._process.kill()
                self._process.wait()
        for fd in (self._to_child, self._from_child):
            try:
                os.close(fd)
            except OSError:
                pass
        self._profile.cleanup()

    def Open(self, url: str, offline: bool = True) -> None:
        """A new page at ``url`` at the browser's size; returns once loaded.

        ``offline`` emulates a disconnected network (a replay file); a live
        Meshcat page needs its localhost server, so pass False there.
        """
        target = self._Send("Target.createTarget", {"url": "about:blank"}, session=False)
        self._session = self._Send("Target.attachToTarget", {
            "targetId": target["targetId"], "flatten": True}, session=False)["sessionId"]
        for domain in ("Page", "Runtime", "Network", "Log"):
            self._Send(f"{domain}.enable")
        self._Send("Network.emulateNetworkConditions", {
            "offline": offline, "latency": 0, "downloadThroughput": -1, "uploadThroughput": -1})
        width, height = self._size
        self._Send("Emulation.setDeviceMetricsOverride", {
            "width": width, "height": height, "deviceScaleFactor": 1, "mobile": False})
        self._Send("Page.navigate", {"url": url})
        self._WaitEvent("Page.loadEventFired")

    def Evaluate(self, expression: str):
        """The value of a JavaScript expression in the page (promises are awaited)."""
        reply = self._Send("Runtime.evaluate", {
            "expression": expression, "awaitPromise": True, "returnByValue": True})
        if "exceptionDetails" in reply:
            raise RuntimeError(f"page script failed: {reply['exceptionDetails']}")
        return reply["result"].get("value")

    def Screenshot(self) -> bytes:
        """The page as PNG bytes."""
        return base64.b64decode(self._Send("Page.captureScreenshot", {"format": "png"})["data"])

    def _Send(self, method: str, params: dict | None = None, *, session: bool = True,
              wait: bool = True) -> dict:
        self._next_id += 1
        message = {"id": self._next_id, "method": method, "params": params or {}}
        if session and self._session is not None:
            message["sessionId"] = self._session
        os.write(self._to_child, json.dumps(message).encode() + b"\0")
        if not wait:
            return {}
        reply = self._Read(lambda m: m.get("id") == self._next_id)
        if "error" in reply:
            raise RuntimeError(f"{method}: {reply['error']}")
        return reply.get("result", {})

    def _WaitEvent(self, method: str) -> dict:
        return self._Read(lambda m: m.get("method") == method)

    def _Read(self, done) -> dict:
        deadline = time.monotonic() + self._timeout
        while True:
            while b"\0" in self._buffer:
                raw, self._buffer = self._buffer.split(b"\0", 1)
                message = json.loads(raw)
                self._Note(message)
                if done(message):
                    return message
            if time.monotonic() > deadline:
                raise TimeoutError("chromium did not answer in time")
            chunk = os.read(self._from_child, 1 << 20)
            if not chunk:
                raise RuntimeError("chromium closed the DevTools pipe")
            self._buffer += chunk

    def _Note(self, message: dict) -> None:
        method, params = message.get("method"), message.get("params", {})
        if method == "Runtime.consoleAPICalled" and params.get("type") == "error":
            self.log.errors.append(" ".join(str(a.get("value", a.get("description", "")))
                                            for a in params.get("args", [])))
        elif method == "Runtime.exceptionThrown":
            self.log.errors.append(str(params["exceptionDetails"].get("text")))
        elif method == "Log.entryAdded" and params["entry"].get("level") == "error":
            self.log.errors.append(params["entry"].get("text", ""))
        elif method == "Network.requestWillBeSent":
            self.log.requests.append(params["request"]["url"])


def ShowReplayAt(browser: Chromium, seconds: float) -> None:
    """Pauses a loaded Meshcat replay at ``seconds`` and waits until it is drawn."""
    browser.Evaluate(
        "new Promise(done => { const wait = () => {"
        " if (viewer.animator.actions.length == 0) { setTimeout(wait, 50); return; }"
        f" viewer.animator.pause(); viewer.animator.seek({float(seconds)});"
        f" viewer.animator.display_progress({float(seconds)});"
        " viewer.set_dirty(); requestAnimationFrame(() => requestAnimationFrame("
        " () => requestAnimationFrame(done))); }; wait(); })")


def ReplayDuration(browser: Chromium) -> float:
    """Length (s) of the loaded replay's animation."""
    return float(browser.Evaluate("viewer.animator.duration"))


def ScreenshotReplay(html: Path, times: list[float], width: int = 1280,
                     height: int = 800) -> tuple[list[bytes], PageLog]:
    """PNG screenshots of a replay at each time (s), with the page's log."""
    with Chromium(width, height) as browser:
        browser.Open(Path(html).resolve().as_uri())
        shots = []
        for t in times:
            ShowReplayAt(browser, t)
            shots.append(browser.Screenshot())
        return shots, browser.log


def ProjectPoints(browser: Chromium, points_W) -> list[list[float]]:
    """Pixel (column, row) of Drake world points (m) in the current Meshcat view.

    Meshcat's scene is rotated to z-up inside three.js: world points go
    through the scene's matrix, then the camera's projection.
    """
    points = [[float(v) for v in p] for p in points_W]
    return browser.Evaluate(
        "(() => { const c = viewer.camera; const w = viewer.renderer.domElement;"
        " viewer.scene.updateMatrixWorld(); c.updateMatrixWorld();"
        f" return {json.dumps(points)}.map(p => {{"
        " const v = c.position.clone().set(p[0], p[1], p[2])"
        ".applyMatrix4(viewer.scene.matrixWorld).project(c);"
        " return [(v.x + 1) / 2 * w.clientWidth, (1 - v.y) / 2 * w.clientHeight]; }); })()")


def NearShare(mask: np.ndarray, points: np.ndarray, radius: int = 4) -> float:
    """Share of the pixel ``points`` (column, row) with a pixel of ``mask`` within ``radius``.

    How the browser tests check that something is drawn where the log projects it.
    """
    h, w = mask.shape
    hits = 0
    for x, y in np.rint(points).astype(int):
        window = mask[max(0, y - radius):min(h, y + radius + 1),
                      max(0, x - radius):min(w, x + radius + 1)]
        hits += bool(window.any())
    return hits / len(points)


class Lines:
    """A process's stdout, read on a thread; ``Wait`` for a line matching a pattern
    (how the live-mode browser tests follow the run while they drive the page)."""

    def __init__(self, stream: IO[str]) -> None:
        self.lines: list[str] = []
        self._changed = threading.Condition()
        threading.Thread(target=self._Read, args=(stream,), daemon=True).start()

    def _Read(self, stream: IO[str]) -> None:
        for line in stream:
            with self._changed:
                self.lines.append(line.rstrip("\n"))
                self._changed.notify_all()

    def Wait(self, pattern: str, timeout: float, start: int = 0) -> tuple[int, re.Match]:
        """(index, match) of the first line from ``start`` matching ``pattern``, waiting
        up to ``timeout`` s; AssertionError (with every line read) when none comes."""
        deadline = time.monotonic() + timeout
        with self._changed:
            while True:
                for i, line in enumerate(self.lines[start:], start):
                    match = re.search(pattern, line)
                    if match:
                        return i, match
                left = deadline - time.monotonic()
                if left <= 0:
                    raise AssertionError(f"no line matching {pattern!r} in {self.lines}")
                self._changed.wait(left)


def RunReplay(scenario: str, duration: float, out: Path) -> dict[str, np.ndarray]:
    """Runs ``srnn-drake run --html --scenario scenario --duration duration`` into the run
    folder ``out`` (Meshcat on localhost only, from ``out``'s parent so that the installed
    package is imported, not a source tree); returns the run's ``log.npz``. AssertionError
    (with its stderr) if the run fails."""
    env = dict(os.environ, DRAKE_ALLOW_NETWORK="meshcat")  # localhost only, no downloads
    run = subprocess.run(
        [sys.executable, "-m", "srnn_drake", "run", "--html", "--scenario", scenario,
         "--duration", str(duration), "--out", str(out), "--quiet"],
        env=env, capture_output=True, text=True, timeout=300, cwd=Path(out).parent)
    assert run.returncode == 0, run.stderr
    return dict(np.load(Path(out) / "log.npz"))


def StartLive(browser: Chromium, scenario: str, out: Path,
              duration: float = 120.0) -> tuple[subprocess.Popen, Lines, list[str], list[float]]:
    """Starts ``srnn-drake live --scenario scenario`` (Meshcat on localhost only, run folder
    ``out``) and opens its page in ``browser``.

    Returns the process (stdout read by the returned ``Lines``), the names of the panel's
    controllers once they are all there, and where the page draws the tool (the newest trail
    bead, world m). The caller ends the process.
    """
    env = dict(os.environ, DRAKE_ALLOW_NETWORK="meshcat")  # localhost only, no downloads
    process = subprocess.Popen(
        [sys.executable, "-m", "srnn_drake", "live", "--scenario", scenario,
         "--duration", str(duration), "--out", str(out)],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        cwd=Path(out).parent)  # cwd: import the installed package, not a source tree
    try:
        lines = Lines(process.stdout)
        _, url = lines.Wait(r"open (http://localhost:\d+)", 60)
        browser.Open(url.group(1), offline=False)
        names = browser.Evaluate(
            "new Promise(done => { const wait = () => {"
            " if (!viewer.gui_controllers['stop']) { setTimeout(wait, 50); return; }"
            " done(Object.keys(viewer.gui_controllers)); }; wait(); })")
        tool = browser.Evaluate(
            "viewer.scene_tree.find(['replay', 'trail', '0']).object.position.toArray()")
    except BaseException:
        process.kill()
        process.wait(timeout=60)
        raise
    return process, lines, names, tool


def MoveObstacleFromPage(browser: Chromium, lines: Lines, targets: np.ndarray,
                         axes: str) -> tuple[int, np.ndarray]:
    """Moves obstacle 0 with the page's own slider controllers (dat.GUI ``setValue``, sent to
    the server over Meshcat's websocket), one script per target so that it is one move.

    The page draws behind the run, so the tool may have reached a target by the time the
    move arrives: the server then refuses it ("would cover the tool") and the next of
    ``targets`` (rows, one value per axis of ``axes``, e.g. "xy") is tried. Returns the index
    of the line that reported the accepted move and its target.
    """
    seen = 0
    for target in targets:
        browser.Evaluate("".join(f"viewer.gui_controllers['obstacle 0 {axis}']"
                                 f".setValue({value}), " for axis, value in zip(axes, target))
                         + "null")
        where = ", ".join(f"{v:.2f}" for v in target).replace("-0.00", "0.00")
        moved, match = lines.Wait(rf"obstacle 0 (moved to \({re.escape(where)}\)|not moved)",
                                  30, start=seen)
        if "not moved" not in match.group(0):
            return moved, target
        seen = moved + 1
    raise AssertionError(f"every target refused: {lines.lines[-10:]}")
