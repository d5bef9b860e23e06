"""The story of a run drawn in Meshcat: plan, executed trail, stops, active via point, map.

``ReplayScene`` creates every object once (``SetObject``) and afterwards only
moves, scales or hides them, each call with ``time_in_recording``: while
Meshcat records, the change lands in the animation that ``StaticHtml()``
exports; when it does not (a live viewer), the same call updates the browser
at once.  So the replay and a live view share one drawing.  Nothing here runs
per millisecond: ``Update`` is called at a few hertz by ``ReplayDrawer``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from pydrake.geometry import Box, Meshcat, Rgba, Sphere
from pydrake.math import RigidTransform, RotationMatrix

from srnn_drake.core.workspace import Workspace
from srnn_drake.station.replay_text import PLACARD_SIZE, ReplayText

#: Colours the browser test looks for (RGBA); keep them far apart in hue.
PLAN_RGBA = (0.10, 0.35, 1.00, 1.0)
TRAIL_RGBA = (0.00, 0.80, 0.85, 1.0)  # not the arm's orange
STOP_RGBA = (1.00, 0.90, 0.00, 1.0)
VIA_RGBA = (0.10, 0.70, 0.20, 1.0)
SQUARE_RGBA = (0.25, 0.25, 0.25, 1.0)
ACTIVE_VIA_RGBA = (0.10, 0.90, 0.30, 0.35)
MAP_RGBA = (0.60, 0.10, 0.80, 0.70)
#: 3-D voxel colours, weakest to strongest inhibition: one purple, lighter to darker, and
#: see-through, so that the plan and the path inside the learned region still show.
VOXEL_RGBA = ((0.85, 0.60, 1.00, 0.25), (0.72, 0.38, 0.95, 0.35), (0.60, 0.18, 0.85, 0.45),
              (0.45, 0.00, 0.65, 0.55))
OBSTACLE_RGBA = (0.80, 0.15, 0.10, 0.9)  # the station's obstacle cylinders

#: The camera looks through the see-through board from behind it, so the board reads as the
#: 2-D figures draw it (normalized +x to the right, +y up) and nothing stands between the
#: camera and the plan: the arm is behind the plane. Offsets in (x_axis, y_axis, normal)
#: units (m), chosen from screenshots at 1280 x 800: the square left of the controls.
CAMERA_OFFSET = np.array([-0.08, 0.18, 0.88])  # from the target
TARGET_SHIFT = np.array([-0.02, -0.03, 0.0])  # target from the workspace centre
#: A 3-D box seen from behind the board as in 2-D, but from above and from its right: the depth
#: axis (the normal) then runs down-left on the screen instead of into it, the box's top and
#: right faces show, and the via points at two depths no longer overlap (docs/replay.md,
#: "In 3-D"). Same units as CAMERA_OFFSET, from the box's centre.
CAMERA_OFFSET_3D = np.array([0.30, 0.30, 0.56])
TARGET_SHIFT_3D = np.array([-0.04, -0.03, 0.0])

# Tiles smaller than this fraction of the largest change are hidden.
_MAP_FLOOR = 0.08
# Tile sizes are quantized to this many levels, so small drifts add no frames.
_MAP_LEVELS = 12
# A voxel's side (a fraction of the grid spacing): gaps between neighbours let the camera see
# into the learned region and the plan inside it.
_VOXEL_SIDE = 0.55


@dataclass
class ReplayLayout:
    """How much the replay shows; defaults suit E1 (16-step plans, 0.2 s ticks)."""

    plan_points: int = 17
    trail_points: int = 30  # executed positions kept, one per tick (6 s at 5 Hz)
    stop_markers: int = 6  # stops shown at once
    stop_hold: float = 3.0  # seconds a stop marker stays


@dataclass
class ReplayFrame:
    """What one drawing tick sees (normalized units)."""

    time: float
    tool: np.ndarray  # (2,) in the plane, (3,) (u, v, w) in a 3-D box
    plan: np.ndarray | None = None  # (T+1, 2 or 3), the current mental plan
    active_via: int | None = None
    stop_time: float | None = None  # the latest safety stop's time (None: no stop yet)
    stop_point: np.ndarray | None = None  # where it fired (None: at the tool)
    incoming_change: np.ndarray | None = None  # (K,) mean incoming-weight change
    learning_segments: int | None = None  # learning segments so far (None: no learner)


class ReplayScene:
    """Meshcat objects for the plan, trail, stops, active via point and learned map.

    In the plane (``workspace.depth`` 0) positions are (u, v) and the map is a
    tile per neuron on the board; in a 3-D box they are (u, v, w), the box's
    twelve edges are drawn, and the map is voxels: a small cube per neuron
    whose inhibition passes the tiles' threshold, created when first needed and
    afterwards only shown, hidden or recoloured.

    Drawing bookkeeping (last positions, which stop is shown) lives on this
    object, as Drake's MeshcatVisualizer keeps its own: it is a side effect
    of visualization, not simulation state.  One scene per simulation.
    """

    def __init__(self, meshcat: Meshcat, workspace: Workspace,
                 via_points: Sequence[Sequence[float]], *,
                 neuron_positions: np.ndarray | None = None, neuron_spacing: float = 0.0,
                 board_depth: float = 0.05, board_thickness: float = 0.02,
                 layout: ReplayLayout | None = None,
                 root: str = "/replay") -> None:
        self._meshcat = meshcat
        self._ws = workspace
        self.dim = 3 if workspace.depth > 0 else 2
        self._via = np.asarray(via_points, dtype=float).reshape(-1, self.dim)
        self._layout = layout or ReplayLayout()
        self._root = root
        # Object x axis = plane normal, so the map's boxes lie flat on the board.
        self._rotation = RotationMatrix(np.column_stack(
            [workspace.normal, workspace.x_axis, workspace.y_axis]).astype(float))
        if self.dim == 2:
            # Paths sit a few mm on the camera's side of the plane (towards the board), where
            # the tool stick cannot hide them; the map lies on the board's back, where no
            # obstacle hides it.
            self._front = 0.008 * workspace.normal
            self._board = (board_depth + board_thickness + 0.002) * workspace.normal
            # Stop markers stand just off the board's back: no obstacle hides a contact point.
            self._pin = (board_depth + board_thickness + 0.012) * workspace.normal
        else:  # in a box everything is drawn where it is
            self._front = self._board = self._pin = np.zeros(3)
        self._neurons = None if neuron_positions is None else np.asarray(neuron_positions)
        self._trail: list[np.ndarray] = []
        self._stops: list[float | None] = [None] * self._layout.stop_markers
        self._last_stop: float | None = None
        self._next_marker = 0
        self._plan_key: bytes | None = None
        self._plan_points = np.zeros((0, self.dim))
        self._active: int | None = None
        self._map_levels = None if self._neurons is None else np.zeros(len(self._neurons), int)
        self._map_scale = 0.0
        # 3-D: the (neuron, level) cubes created so far, and the voxel's side (m).
        self._voxels: set[tuple[int, int]] = set()
        self._voxel_side = _VOXEL_SIDE * neuron_spacing * workspace.half_size
        self._start = 0.0  # the recording's first time (Start)
        self._stop_count = 0
        self._CreateObjects(neuron_spacing)
        self._text = ReplayText(meshcat, workspace, self._Legend(), root=f"{root}/text",
                                depth=board_depth + board_thickness + 0.002,
                                pose=self._PlacardPose() if self.dim == 3 else None)

    def _CreateObjects(self, spacing: float) -> None:
        m, L, root = self._meshcat, self._layout, self._root
        half = self._ws.half_size
        if self.dim == 2:
            # The square's border: four thin bars (lines would be one pixel wide).
            for i, (centre, along) in enumerate((([0, -1], 0), ([0, 1], 0), ([-1, 0], 1),
                                                 ([1, 0], 1))):
                size = [0.003, 0.003, 0.003]
                size[1 + along] = 2 * half + 0.003
                m.SetObject(f"{root}/square/{i}", Box(*size), Rgba(*SQUARE_RGBA))
                m.SetTransform(f"{root}/square/{i}",
                               self._Pose(np.array(centre, float), self._front))
        else:
            self._CreateBoxEdges()
        for i, p in enumerate(self._via):
            m.SetObject(f"{root}/via/{i}", Sphere(0.012), Rgba(*VIA_RGBA))
            m.SetTransform(f"{root}/via/{i}", self._Pose(p, self._front))
        m.SetObject(f"{root}/active_via", Sphere(0.035), Rgba(*ACTIVE_VIA_RGBA))
        for j in range(L.plan_points):
            m.SetObject(f"{root}/plan/{j}", Sphere(0.008), Rgba(*PLAN_RGBA))
        for j in range(L.trail_points):
            fade = 0.9 * (1.0 - j / L.trail_points) + 0.1
            m.SetObject(f"{root}/trail/{j}", Sphere(0.007 - 0.003 * j / L.trail_points),
                        Rgba(*TRAIL_RGBA[:3], fade))
        for j in range(L.stop_markers):
            if self.dim == 2:
                m.SetObject(f"{root}/stop/{j}", Sphere(0.02), Rgba(*STOP_RGBA))
            else:
                self._CreateXrayMarker(f"{root}/stop/{j}")
        if self._neurons is not None and self.dim == 2:
            side = 0.92 * spacing * half
            for k, p in enumerate(self._neurons):
                path = f"{root}/map/{k}"
                # A thin square tile flat on the board (the box's x axis is the normal).
                m.SetObject(path, Box(0.002, side, side), Rgba(*MAP_RGBA))
                m.SetTransform(path, self._Pose(p, self._board))

    def _CreateBoxEdges(self) -> None:
        """The 3-D box's twelve edges as 3 mm bars, ``box/<axis><i>``."""
        half, extent = self._ws.half_size, np.array([1.0, 1.0, 0.5 * self._ws.depth])
        for axis in range(3):  # along x_axis, y_axis, normal: object axes 1, 2, 0
            size = [0.003, 0.003, 0.003]
            size[(axis + 1) % 3] = 2 * extent[axis] * half + 0.003
            others = [a for a in range(3) if a != axis]
            for i, signs in enumerate(((-1, -1), (-1, 1), (1, -1), (1, 1))):
                centre = np.zeros(3)
                centre[others] = np.array(signs) * extent[others]
                path = f"{self._root}/box/{'uvw'[axis]}{i}"
                self._meshcat.SetObject(path, Box(*size), Rgba(*SQUARE_RGBA))
                self._meshcat.SetTransform(path, self._Pose(centre, self._front))

    def _CreateXrayMarker(self, path: str) -> None:
        """A stop marker drawn over everything (3-D): a contact lies on the obstacle's surface,
        often on its far side from the camera, and in a box there is no board to pin it to.

        three.js draws opaque objects first, then transparent ones by ``renderOrder``: the
        marker is made (barely) transparent, drawn last and without the depth test.
        """
        self._meshcat.SetObject(path, Sphere(0.02), Rgba(*STOP_RGBA[:3], 0.95))
        self._meshcat.SetProperty(f"{path}/<object>", "material.depthTest", False)
        self._meshcat.SetProperty(f"{path}/<object>", "renderOrder", 10.0)

    def _PlacardPose(self) -> RigidTransform:
        """The legend's lower-left corner in a 3-D box: left of the box as the camera sees it,
        in the box's middle plane, turned to face the camera."""
        ws = self._ws
        axes = ws.basis3()
        toward = axes @ CAMERA_OFFSET_3D
        facing = toward - (toward @ axes[:, 1]) * axes[:, 1]  # level: keep y_axis up
        facing /= np.linalg.norm(facing)
        right = np.cross(axes[:, 1], facing)
        rotation = RotationMatrix(np.column_stack([right, axes[:, 1], facing]))
        w, h = PLACARD_SIZE
        corner = (np.asarray(ws.center, float) - (1.45 * ws.half_size + w) * right
                  - 0.5 * h * axes[:, 1])
        return RigidTransform(rotation, corner)

    def _Legend(self) -> list:
        """The placard's rows: what each colour means."""
        L = self._layout
        rows = [("current mental plan", PLAN_RGBA),
                (f"path, last {L.trail_points} ticks", TRAIL_RGBA),
                (f"safety stop (for {L.stop_hold:g} s)", STOP_RGBA),
                ("via point (ring: active)", VIA_RGBA),
                ("obstacle (unknown)", OBSTACLE_RGBA)]
        if self._neurons is not None:
            rows.append(("learned inhibition" if self.dim == 2
                         else "learned inhibition (darker: more)", MAP_RGBA))
        return rows

    def Start(self, time: float = 0.0) -> None:
        """Hides what has nothing to show yet (the first keyframe of every animated track)."""
        self._text.Start(time)
        names = [f"stop/{j}" for j in range(self._layout.stop_markers)]
        names += [f"trail/{j}" for j in range(self._layout.trail_points)]
        names += ["active_via"] + [f"plan/{j}" for j in range(self._layout.plan_points)]
        for name in names:
            self._SetVisible(f"{self._root}/{name}", False, time)
        if self._neurons is not None and self.dim == 2:
            for k in range(len(self._neurons)):
                self._meshcat.SetProperty(f"{self._root}/map/{k}", "scale", [1.0, 0.0, 0.0],
                                          time)
                self._SetVisible(f"{self._root}/map/{k}", False, time)
        self._start = time

    def Update(self, frame: ReplayFrame) -> None:
        """Draws one tick: only what changed since the last one is sent."""
        t = frame.time
        if frame.plan is not None:
            self._DrawPlan(np.asarray(frame.plan, dtype=float), t)
        if frame.active_via is not None and frame.active_via != self._active:
            if self._active is None:
                self._SetVisible(f"{self._root}/active_via", True, t)
            else:
                self._Hold(f"{self._root}/active_via", "position",
                           self._Front(self._via[self._active]), t)
            self._active = frame.active_via
            self._Place(f"{self._root}/active_via", self._via[self._active], t)
        self._DrawTrail(np.asarray(frame.tool, dtype=float), t)
        self._DrawStops(frame, t)
        counters = {"time": int(np.floor(t + 1e-9)), "collisions": self._stop_count}
        if frame.learning_segments is not None:
            counters["learning segments"] = frame.learning_segments
        self._text.Show(counters, t)
        if frame.incoming_change is not None and self._neurons is not None:
            change = np.asarray(frame.incoming_change, dtype=float)
            if self.dim == 2:
                self._DrawMap(change, t)
            else:
                self._DrawVoxels(change, t)

    def _DrawPlan(self, plan: np.ndarray, t: float) -> None:
        key = plan.tobytes()
        if key == self._plan_key:
            return
        first = self._plan_key is None
        self._plan_key = key
        n = self._layout.plan_points
        # Resample to the pool's size so any plan length draws with every sphere.
        s = np.linspace(0.0, len(plan) - 1.0, n)
        points = np.column_stack([np.interp(s, np.arange(len(plan)), plan[:, i])
                                  for i in range(plan.shape[1])])
        for j, p in enumerate(points):
            path = f"{self._root}/plan/{j}"
            if not first:
                self._Hold(path, "position", self._Front(self._plan_points[j]), t)
            self._Place(path, p, t)
            if first:
                self._SetVisible(path, True, t)
        self._plan_points = points

    def _DrawTrail(self, tool: np.ndarray, t: float) -> None:
        filled = len(self._trail)
        self._trail.insert(0, tool)
        del self._trail[self._layout.trail_points:]
        for j, p in enumerate(self._trail):
            self._Place(f"{self._root}/trail/{j}", p, t)
        if len(self._trail) > filled:  # one more slot has a position to show
            self._SetVisible(f"{self._root}/trail/{filled}", True, t)

    def _DrawStops(self, frame: ReplayFrame, t: float) -> None:
        for j, shown in enumerate(self._stops):
            if shown is not None and t - shown >= self._layout.stop_hold:
                self._SetVisible(f"{self._root}/stop/{j}", False, t)
                self._stops[j] = None
        if frame.stop_time is None or frame.stop_time == self._last_stop:
            return
        self._last_stop = frame.stop_time
        self._stop_count += 1
        j = self._next_marker
        self._next_marker = (j + 1) % len(self._stops)
        path = f"{self._root}/stop/{j}"
        self._Place(path, frame.tool if frame.stop_point is None else frame.stop_point, t,
                    self._pin)
        self._SetVisible(path, True, t)
        self._stops[j] = t

    def _MapFractions(self, change: np.ndarray) -> np.ndarray | None:
        """Each neuron's inhibition over the largest so far (None while nothing is learned)."""
        inhibition = np.maximum(-change, 0.0)
        self._map_scale = max(self._map_scale, float(inhibition.max()))
        if self._map_scale <= 0.0:
            return None
        return inhibition / self._map_scale

    def _DrawMap(self, change: np.ndarray, t: float) -> None:
        fraction = self._MapFractions(change)
        if fraction is None:
            return
        levels = np.where(fraction < _MAP_FLOOR, 0,
                          np.ceil(np.sqrt(fraction) * _MAP_LEVELS)).astype(int)
        for k in np.flatnonzero(levels != self._map_levels):
            path = f"{self._root}/map/{k}"
            old, size = float(self._map_levels[k]) / _MAP_LEVELS, float(levels[k]) / _MAP_LEVELS
            self._Hold(path, "scale", [1.0, old, old], t)
            self._meshcat.SetProperty(path, "scale", [1.0, size, size], t)
            if (levels[k] == 0) != (self._map_levels[k] == 0):
                self._SetVisible(path, bool(levels[k]), t)
        self._map_levels = levels

    def _DrawVoxels(self, change: np.ndarray, t: float) -> None:
        """The map in 3-D: neuron k's cube of its level's colour, ``map/<k>/<level>``.

        The threshold is the tiles' (``_MAP_FLOOR`` of the largest inhibition so far);
        above it ``len(VOXEL_RGBA)`` levels in equal steps of sqrt(fraction), as the tiles'
        sizes. A colour change hides one cube and shows another (visibility is what a
        recording and a live viewer both animate), so only changed voxels cost bytes.
        """
        fraction = self._MapFractions(change)
        if fraction is None:
            return
        floor, count = np.sqrt(_MAP_FLOOR), len(VOXEL_RGBA)
        steps = np.ceil((np.sqrt(fraction) - floor) / (1.0 - floor) * count)
        levels = np.where(fraction < _MAP_FLOOR, 0, np.clip(steps, 1, count)).astype(int)
        for k in np.flatnonzero(levels != self._map_levels):
            old, new = int(self._map_levels[k]), int(levels[k])
            if old:
                self._SetVisible(f"{self._root}/map/{k}/{old}", False, t)
            if new:
                self._CreateVoxel(k, new)
                self._SetVisible(f"{self._root}/map/{k}/{new}", True, t)
        self._map_levels = levels

    def _CreateVoxel(self, k: int, level: int) -> None:
        """Neuron k's cube of colour ``level`` (1-based), hidden until shown, once."""
        if (k, level) in self._voxels:
            return
        path = f"{self._root}/map/{k}/{level}"
        side = self._voxel_side
        self._meshcat.SetObject(path, Box(side, side, side), Rgba(*VOXEL_RGBA[level - 1]))
        if not any((k, other) in self._voxels for other in range(1, len(VOXEL_RGBA) + 1)):
            self._meshcat.SetTransform(f"{self._root}/map/{k}",
                                       self._Pose(self._neurons[k], self._board))
        self._voxels.add((k, level))
        self._SetVisible(path, False, self._start)  # the track's first keyframe: hidden

    def _SetVisible(self, path: str, visible: bool, t: float) -> None:
        self._meshcat.SetProperty(path, "visible", visible, t)

    def _Place(self, path: str, point: np.ndarray, t: float,
               shift: np.ndarray | None = None) -> None:
        # A position alone: half the bytes of a transform, and spheres need no rotation.
        self._meshcat.SetProperty(path, "position", self._Front(point, shift), t)

    def _Front(self, point: np.ndarray, shift: np.ndarray | None = None) -> list[float]:
        world = self._ws.to_world(np.asarray(point, dtype=float))
        world = world + (self._front if shift is None else shift)
        return [float(v) for v in world]

    def _Hold(self, path: str, prop: str, value: list[float], t: float) -> None:
        # three.js interpolates between keyframes: keep the old value until one
        # recording frame before a change, so plans, markers and tiles jump
        # at the time they changed instead of gliding there from the last one.
        step = 1.0 / self._meshcat.get_mutable_recording().frames_per_second()
        if t - step > 0.0:
            self._meshcat.SetProperty(path, prop, value, t - step)

    def _Pose(self, point: np.ndarray, shift: np.ndarray) -> RigidTransform:
        return RigidTransform(self._rotation,
                              self._ws.to_world(np.asarray(point, dtype=float)) + shift)


def FrameCamera(meshcat: Meshcat, workspace: Workspace) -> None:
    """A view through the board from behind it: the whole square (box), the arm behind it.

    A 3-D box is seen obliquely (``CAMERA_OFFSET_3D``) so that its depth shows.
    """
    axes = np.column_stack([workspace.x_axis, workspace.y_axis, workspace.normal])
    three_d = workspace.depth > 0
    target = (np.asarray(workspace.center, dtype=float)
              + axes @ (TARGET_SHIFT_3D if three_d else TARGET_SHIFT))
    meshcat.SetCameraPose(target + axes @ (CAMERA_OFFSET_3D if three_d else CAMERA_OFFSET),
                          target)


def OpenControls(html: str) -> str:
    """``StaticHtml()`` text with the controls panel open at load (Meshcat starts it closed)."""
    script = "<script>viewer.gui.open();</script>\n</body>"
    head, sep, tail = html.rpartition("</body>")
    return head + script + tail if sep else html
