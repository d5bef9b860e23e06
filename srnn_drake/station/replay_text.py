"""Text in the Meshcat scene: the replay's legend and its time / collisions / learning counters.

Meshcat (as pydrake exposes it) draws no text, but it sends a textured ``.obj``
mesh with its picture, also into ``StaticHtml()``. So the text is drawn with
matplotlib into PNG textures on flat quads: one placard (legend and counter
labels) and, per counter digit, ten digit quads of which one is visible. The
counters change only by visibility, with ``time_in_recording``, so the same
calls animate a replay and update a live view.
"""

from __future__ import annotations

import io
import tempfile
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle
from pydrake.geometry import Mesh, Meshcat, Rgba
from pydrake.math import RigidTransform, RotationMatrix

from srnn_drake.core.workspace import Workspace

#: Legend rows: (label, RGBA); the colours are the scene's (station.replay).
Legend = list[tuple[str, tuple[float, float, float, float]]]

#: The counters, top to bottom: (label, digits, unit).
COUNTERS = (("time", 4, "s"), ("collisions", 3, ""), ("learning segments", 3, ""))
#: Placard size (m) and pixels per metre of its texture.
PLACARD_SIZE = (0.32, 0.40)
_PX_PER_M = 2000
_COUNTER_ROW = 0.045  # m between counter rows
_DIGIT = (0.02, 0.034)  # one digit quad (m)


def _Png(draw, size_m: tuple[float, float]) -> bytes:
    """A PNG of ``size_m`` metres at ``_PX_PER_M``, drawn by ``draw(figure)``."""
    w, h = (s * _PX_PER_M / 100 for s in size_m)
    figure = Figure(figsize=(w, h), dpi=100)
    figure.patch.set_facecolor("white")
    draw(figure)
    out = io.BytesIO()
    figure.savefig(out, format="png", facecolor="white")
    return out.getvalue()


def _Quad(folder: Path, name: str, png: bytes, size: tuple[float, float]) -> Mesh:
    """A textured rectangle of ``size`` (m) in its x-y plane, facing +z, lower left at 0."""
    (folder / f"{name}.png").write_bytes(png)
    (folder / f"{name}.mtl").write_text(
        f"newmtl m\nKa 1 1 1\nKd 1 1 1\nKs 0 0 0\nmap_Kd {name}.png\n")
    w, h = size
    (folder / f"{name}.obj").write_text(
        f"mtllib {name}.mtl\nv 0 0 0\nv {w} 0 0\nv {w} {h} 0\nv 0 {h} 0\n"
        "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\nusemtl m\n"
        "f 1/1/1 2/2/1 3/3/1\nf 1/1/1 3/3/1 4/4/1\n")
    return Mesh(str(folder / f"{name}.obj"))


def _DrawPlacard(figure: Figure, legend: Legend) -> None:
    """Legend rows (a colour swatch and its label), then the counters' labels."""
    w, h = PLACARD_SIZE
    figure.text(0.05, 1 - 0.022 / h, "legend", fontsize=22, weight="bold", va="top")
    for i, (label, rgba) in enumerate(legend):
        y = 1 - (0.06 + 0.032 * i) / h
        figure.add_artist(Rectangle((0.04, y - 0.008 / h), 0.016 / w, 0.016 / h,
                                    transform=figure.transFigure, facecolor=rgba[:3],
                                    edgecolor="black", linewidth=0.8))
        figure.text(0.04 + 0.024 / w, y, label, fontsize=19, va="center")
    for i, (label, _, unit) in enumerate(COUNTERS):
        y = _CounterY(i) / h
        figure.text(0.04, y, label, fontsize=22, va="center")
        figure.text(0.96, y, unit, fontsize=22, va="center", ha="right")


def _CounterY(row: int) -> float:
    """Height (m, from the placard's bottom) of counter ``row``'s centre."""
    return 0.03 + _COUNTER_ROW * (len(COUNTERS) - 1 - row)


def _DrawDigit(figure: Figure, digit: int) -> None:
    figure.text(0.5, 0.5, str(digit), fontsize=30, weight="bold", ha="center", va="center",
                family="monospace")


class ReplayText:
    """The placard left of the board (as the replay's camera sees it) and its counters."""

    def __init__(self, meshcat: Meshcat, workspace: Workspace, legend: Legend, *,
                 depth: float, root: str = "/replay/text",
                 pose: RigidTransform | None = None) -> None:
        """``depth`` (m, along the plane normal): where the placard faces the camera, left of
        the square; ``pose`` (the placard's lower-left corner, its face along +z) instead."""
        self._meshcat, self._root = meshcat, root
        w, h = PLACARD_SIZE
        if pose is None:
            # Quad x along the plane's x axis, y along its y axis, facing +normal (the camera).
            rotation = RotationMatrix(np.column_stack(
                [workspace.x_axis, workspace.y_axis, workspace.normal]).astype(float))
            corner = (np.asarray(workspace.center, float) + depth * workspace.normal
                      + workspace.half_size * (-1.45 * np.asarray(workspace.x_axis, float))
                      - w * np.asarray(workspace.x_axis, float)
                      - 0.5 * h * np.asarray(workspace.y_axis, float))
        else:
            rotation, corner = pose.rotation(), pose.translation()
        self._shown: dict[str, int | None] = {}
        with tempfile.TemporaryDirectory(prefix="srnn-text-") as folder:
            folder = Path(folder)
            placard = _Quad(folder, "placard", _Png(lambda f: _DrawPlacard(f, legend),
                                                   PLACARD_SIZE), PLACARD_SIZE)
            meshcat.SetObject(f"{root}/placard", placard, Rgba(1, 1, 1, 1))
            meshcat.SetTransform(f"{root}/placard", RigidTransform(rotation, corner))
            digits = [_Quad(folder, f"digit{d}", _Png(lambda f, d=d: _DrawDigit(f, d),
                                                      _DIGIT), _DIGIT) for d in range(10)]
            for row, (label, count, _) in enumerate(COUNTERS):
                for slot in range(count):
                    x = w - 0.035 - _DIGIT[0] * (count - slot)
                    y = _CounterY(row) - _DIGIT[1] / 2
                    offset = rotation.multiply(np.array([x, y, 0.001]))
                    for d in range(10):
                        path = self._Path(label, slot, d)
                        meshcat.SetObject(path, digits[d], Rgba(1, 1, 1, 1))
                        meshcat.SetTransform(path, RigidTransform(rotation, corner + offset))
                    self._shown[f"{label}/{slot}"] = None

    def Start(self, time: float) -> None:
        """Hides every digit (the first keyframe of each digit's track)."""
        for label, count, _ in COUNTERS:
            for slot in range(count):
                for d in range(10):
                    self._meshcat.SetProperty(self._Path(label, slot, d), "visible", False,
                                              time)

    def Show(self, values: dict[str, int], time: float) -> None:
        """Counters (label -> value, clipped to their digits) as of ``time``."""
        for label, count, _ in COUNTERS:
            if label not in values:
                continue
            value = int(min(max(values[label], 0), 10 ** count - 1))
            text = str(value).rjust(count)
            for slot, char in enumerate(text):
                key = f"{label}/{slot}"
                wanted = None if char == " " else int(char)
                if wanted == self._shown[key]:
                    continue
                if self._shown[key] is not None:
                    self._meshcat.SetProperty(self._Path(label, slot, self._shown[key]),
                                              "visible", False, time)
                if wanted is not None:
                    self._meshcat.SetProperty(self._Path(label, slot, wanted), "visible",
                                              True, time)
                self._shown[key] = wanted

    def _Path(self, label: str, slot: int, digit: int) -> str:
        return f"{self._root}/{label.replace(' ', '_')}/{slot}/{digit}"
