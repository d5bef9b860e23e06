"""Reachability of a 3-D box in front of the arm, with the station's own IK.

The box is the workspace square extended along its normal (the tool axis,
world +x by default): a point is ``(u, v, d)`` in normalized units, at
``workspace.to_world([u, v]) + half_size * d * normal``.  A point is
*reachable with margin* when the station's ``ToolIk`` (``MakeIk``, the solver
the CartesianTracker uses) puts the tool tip there with the tool along the
normal to the tracker's tolerances, every joint stays ``joint_margin`` from
its limit, no two arm geometries the station checks come closer than
``self_distance`` (SceneGraph signed distance, the station's own collision
filters), and moving the tip at the plan speed needs no joint faster than its
velocity limit (``ReachRules``).  See docs/threed_reachability.md.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder

from srnn_drake.core.workspace import Workspace
from srnn_drake.station.config import StationConfig
from srnn_drake.station.ik import TRACKING_TOLERANCES, ToolIk
from srnn_drake.station.station import (AddLwr, FilterWristCollisions, MakeControlPlant,
                                        MakeIk)


@dataclass
class ReachRules:
    """What "reachable with margin" means (the rules, stated once).

    - ``position_tolerance`` / ``orientation_tolerance``: the tracker's IK
      tolerances (``TRACKING_TOLERANCES``: 1 um, 1e-5 rad), checked at the
      returned joint positions.
    - ``joint_margin``: 5 deg from every joint limit, the rule the station
      already holds the 2-D square to (docs/station.md, test_station.py).
    - iterations: the tracker's budget (see the fields).
    - joint speeds: the station IK's own solution, differentiated by finite
      differences along x, y, z, at the plan speed (see the fields).
    - ``self_distance``: 1 cm between any two arm geometries that the station
      does not filter (``SafetyConfig.margin``: the stop's distance rule).
      The station stops on any self-contact, so 0 is the hard bound.
    """

    position_tolerance: float = TRACKING_TOLERANCES["position_tolerance"]
    orientation_tolerance: float = TRACKING_TOLERANCES["orientation_tolerance"]
    joint_margin: float = math.radians(5.0)
    self_distance: float = 0.01
    #: Joint speed at ``tool_speed`` in the worst direction, as a fraction of
    #: each joint's velocity limit, at most ``speed_fraction``.  0.144 m/s is
    #: the 2-D default plan speed (0.48 units/s, docs/station.md).  The
    #: stretched arm (the far face of a box) runs into this before its IK
    #: fails; today's plane needs at most 0.52 of a limit.
    tool_speed: float = 0.144
    speed_fraction: float = 1.0
    #: Central-difference step (m) of the speed check: +-5 mm, where the
    #: tracker's null-space tolerance (1e-3 rad) adds at most 0.1 rad/m,
    #: ~0.015 rad/s at the plan speed.  A point whose +-5 mm neighbours the IK
    #: does not reach counts as unreachable.
    speed_step: float = 0.005
    #: Iterations of a warm-started solve: the tracker's (``ToolIk.solve``'s
    #: default, 100).  The first point of a line starts from the nominal pose
    #: and gets the station's start-pose budget (300, ``MakeStation``).
    max_iterations: int = 100
    first_iterations: int = 300

    def tracked(self, position_error, orientation_error):
        """Whether (elementwise) the IK reached a point to the tracker's tolerances."""
        return ((position_error <= self.position_tolerance)
                & (orientation_error <= self.orientation_tolerance))


@dataclass
class ReachMap:
    """Reachability of the points ``plane[i]`` x ``depths[j]`` (arrays ``(P, D)``)."""

    workspace: Workspace
    rules: ReachRules
    plane: np.ndarray  # (P, 2) normalized in-plane points
    depths: np.ndarray  # (D,) normalized offsets along the normal
    q: np.ndarray  # (P, D, 7) IK solutions
    position_error: np.ndarray  # (P, D) m, at q
    orientation_error: np.ndarray  # (P, D) rad, at q
    joint_margin: np.ndarray  # (P, D) rad, smallest distance to a joint limit
    binding_joint: np.ndarray  # (P, D) int, joint index (0-based) of that margin
    self_distance: np.ndarray  # (P, D) m, smallest arm-arm signed distance
    iterations: np.ndarray  # (P, D) IK iterations (0: not solved, see reach_map)
    speed_ratio: np.ndarray  # (P, D) worst joint speed / limit at rules.tool_speed (inf: n/a)
    seconds: float = 0.0  # wall time of the map
    solves: int = 0

    @property
    def ik_ok(self) -> np.ndarray:
        """IK reached the point to the tracker's tolerances."""
        return self.rules.tracked(self.position_error, self.orientation_error)

    @property
    def reachable(self) -> np.ndarray:
        """(P, D) bool: IK ok, joint margin, self distance and joint speed kept."""
        r = self.rules
        return (self.ik_ok & (self.joint_margin >= r.joint_margin)
                & (self.self_distance >= r.self_distance)
                & (self.speed_ratio <= r.speed_fraction))

    def points_world(self) -> np.ndarray:
        """(P, D, 3) world points (m)."""
        return box_points_world(self.workspace, self.plane, self.depths)

    def depth_column_ok(self) -> np.ndarray:
        """(D,) bool: every plane point reachable with margin at that depth."""
        return self.reachable.all(axis=0)


def box_points_world(workspace: Workspace, plane: np.ndarray,
                     depths: np.ndarray) -> np.ndarray:
    """World points (P, D, 3) of plane points (P, 2) at normalized depths (D,)."""
    base = workspace.to_world(np.asarray(plane, float))  # (P, 3)
    offset = workspace.half_size * np.asarray(depths, float)[:, None] * workspace.normal
    return base[:, None, :] + offset[None, :, :]


class SelfCollision:
    """Smallest signed distance between arm geometries, the station's filters applied.

    A plant with a SceneGraph holding the arm and the tool only (no scene),
    filtered like the station's: Drake's adjacent-body filter, the URDF's
    wrist group, and ``FilterWristCollisions`` (wrist links 5-7 + tool).
    """

    def __init__(self, config: StationConfig, max_distance: float = 0.2) -> None:
        builder = DiagramBuilder()
        plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=0.0)
        arm = AddLwr(plant, config)
        plant.Finalize()
        FilterWristCollisions(plant, scene_graph, arm,
                              whole_arm=not config.scene.arm_self_collision)
        self._diagram = builder.Build()
        self._context = self._diagram.CreateDefaultContext()
        self._plant = plant
        self._plant_context = plant.GetMyContextFromRoot(self._context)
        self._sg_context = scene_graph.GetMyContextFromRoot(self._context)
        self._port = scene_graph.get_query_output_port()
        self._inspector = scene_graph.model_inspector()
        self._max_distance = max_distance

    def pairs(self) -> list[tuple[str, str]]:
        """Names of the geometry pairs that are checked (not filtered)."""
        inspector = self._inspector
        return [(inspector.GetName(a), inspector.GetName(b))
                for a, b in inspector.GetCollisionCandidates()]

    def min_distance(self, q: np.ndarray) -> tuple[float, tuple[str, str] | None]:
        """(smallest signed distance (m), capped at ``max_distance``; its pair names)."""
        self._plant.SetPositions(self._plant_context, q)
        query = self._port.Eval(self._sg_context)
        best, names = self._max_distance, None
        for pair in query.ComputeSignedDistancePairwiseClosestPoints(
                max_distance=self._max_distance):
            if pair.distance < best:
                best = pair.distance
                names = (self._inspector.GetName(pair.id_A),
                         self._inspector.GetName(pair.id_B))
        return best, names

    def closest_pair(self, qs: np.ndarray) -> tuple[str, str]:
        """Names of the closest pair over the configurations ``qs`` (..., n)."""
        qs = np.asarray(qs, float).reshape(-1, self._plant.num_positions())
        best = min((self.min_distance(q) for q in qs), key=lambda r: r[0])
        return best[1] or ("none within max_distance", "")


@dataclass
class ReachTools:
    """The solver, the plant it runs on and the self-collision checker."""

    config: StationConfig = field(default_factory=StationConfig)

    def __post_init__(self) -> None:
        self.plant = MakeControlPlant(self.config)
        self.ik: ToolIk = MakeIk(self.config, self.plant)
        self.lower = self.plant.GetPositionLowerLimits()
        self.upper = self.plant.GetPositionUpperLimits()
        self.velocity_limit = self.plant.GetVelocityUpperLimits()
        self.collision = SelfCollision(self.config)


#: Radius of the arm's link capsules (models/lwr/lwr4plus.urdf).
LINK_RADIUS = 0.07


def lowest_arm_z(tools: ReachTools, qs: np.ndarray) -> float:
    """Lowest world z (m) of the arm's surface over ``qs`` (..., n): the lowest
    origin of links 2-7 minus the capsule radius.  The model has no table or
    floor; this says how far below the base (z = 0) the elbow swings."""
    plant = tools.plant
    context = plant.CreateDefaultContext()
    bodies = [plant.GetBodyByName(f"link_{i}") for i in range(2, 8)]
    lowest = np.inf
    for q in np.asarray(qs, float).reshape(-1, plant.num_positions()):
        plant.SetPositions(context, q)
        for body in bodies:
            lowest = min(lowest, body.EvalPoseInWorld(context).translation()[2])
    return float(lowest - LINK_RADIUS)


def speed_ratio(tools: ReachTools, p_W: np.ndarray, q: np.ndarray,
                rules: ReachRules) -> float:
    """Worst joint speed / velocity limit when the tip moves at ``rules.tool_speed``.

    dq/dp of the station's IK solution ``q`` at ``p_W`` by central
    differences (+-``rules.speed_step`` along world x, y, z, each solved
    from ``q`` to the tracker's tolerances); for joint i the worst unit
    direction gives |row i of dq/dp|.  inf when a solve fails.
    """
    ik = tools.ik
    tolerances = dict(TRACKING_TOLERANCES, max_iterations=rules.max_iterations)
    dq_dp = np.zeros((q.shape[0], 3))
    for k in range(3):
        step = np.zeros(3)
        step[k] = rules.speed_step
        ahead = ik.solve(p_W + step, q, **tolerances)
        behind = ik.solve(p_W - step, q, **tolerances)
        if max(ahead.position_error, behind.position_error) > rules.position_tolerance:
            return math.inf
        dq_dp[:, k] = (ahead.q - behind.q) / (2 * rules.speed_step)
    speeds = rules.tool_speed * np.linalg.norm(dq_dp, axis=1)
    return float(np.max(speeds / tools.velocity_limit))


def _errors(ik: ToolIk, q: np.ndarray, p_W: np.ndarray,
            axis: np.ndarray) -> tuple[float, float]:
    """(tip position error (m), tool-axis angle error (rad)) at q."""
    X = ik.tool_pose(q)
    z = X.rotation().matrix()[:, 2]
    return (float(np.linalg.norm(p_W - X.translation())),
            float(math.acos(max(-1.0, min(1.0, float(z @ axis))))))


def _warm_seed(history: list[np.ndarray], nominal: np.ndarray, tools: "ReachTools"
               ) -> np.ndarray:
    """The IK seed along a depth line: the nominal pose, the last solution, or the
    linear extrapolation of the last two (within the joint limits)."""
    if not history:
        return nominal
    if len(history) == 1:
        return history[-1]
    return np.clip(2 * history[-1] - history[-2], tools.lower, tools.upper)


def reach_map(depths: np.ndarray, *, config: StationConfig | None = None,
              plane: np.ndarray | None = None, grid: int = 15,
              rules: ReachRules | None = None,
              tools: ReachTools | None = None,
              stop_after: int | None = None) -> ReachMap:
    """Reachability of the box ``plane x depths`` with the station's ToolIk.

    ``depths``: normalized offsets along the workspace normal (0 = today's
    plane, > 0 away from the robot for the default plane).  ``plane``:
    normalized in-plane points (default ``workspace.grid(grid)``).

    Each plane point is solved from the IK's nominal pose (as the station
    does), then the solver is warm-started along its depth line, outwards
    from the depth nearest 0 in both directions, by linear extrapolation of
    the last two reachable solutions (the tracker's seeding).  The solution
    does not depend on the seed where it converges (null-space objective),
    only the iteration count does.  Margins are computed vectorized at the end.

    ``stop_after``: stop a half-line after that many consecutive points
    failed the IK; the rest count as unreachable, unsolved (for scans of
    candidate boxes, where only the interval around the plane matters).
    """
    t0 = time.perf_counter()
    config = config or (tools.config if tools is not None else StationConfig())
    tools = tools or ReachTools(config)
    rules = rules or ReachRules()
    ws = config.workspace
    depths = np.asarray(depths, float)
    plane = ws.grid(grid) if plane is None else np.asarray(plane, float)
    points = box_points_world(ws, plane, depths)
    P, D = points.shape[:2]
    n = tools.plant.num_positions()
    axis = ws.normal
    q = np.zeros((P, D, n))
    pos_err, rot_err = np.full((P, D), np.inf), np.full((P, D), np.inf)
    iters = np.zeros((P, D), int)
    self_dist = np.full((P, D), -np.inf)
    speeds = np.full((P, D), np.inf)
    ik = tools.ik
    budget = {True: dict(TRACKING_TOLERANCES, max_iterations=rules.first_iterations),
              False: dict(TRACKING_TOLERANCES, max_iterations=rules.max_iterations)}
    start = int(np.argmin(np.abs(depths)))
    order = [list(range(start, D)), list(range(start, -1, -1))]
    for i in range(P):
        for k, line in enumerate(order):
            history: list[np.ndarray] = []
            failures = 0
            for j in line:
                if stop_after is not None and failures >= stop_after:
                    break
                if k == 1 and j == start:
                    # The shared start point, already solved (a seed if it converged).
                    history = [q[i, j]] if iters[i, j] and rules.tracked(
                        pos_err[i, j], rot_err[i, j]) else []
                    continue
                result = ik.solve(points[i, j], _warm_seed(history, ik.q_nominal, tools),
                                  **budget[not history])
                q[i, j] = result.q
                iters[i, j] = result.iterations
                pos_err[i, j], rot_err[i, j] = _errors(ik, result.q, points[i, j], axis)
                self_dist[i, j] = tools.collision.min_distance(result.q)[0]
                if rules.tracked(pos_err[i, j], rot_err[i, j]):
                    speeds[i, j] = speed_ratio(tools, points[i, j], result.q, rules)
                    history = (history + [result.q])[-2:]
                    failures = 0
                else:
                    failures += 1
    to_lower, to_upper = q - tools.lower, tools.upper - q
    margins = np.minimum(to_lower, to_upper)
    return ReachMap(workspace=ws, rules=rules, plane=plane, depths=depths, q=q,
                    position_error=pos_err, orientation_error=rot_err,
                    joint_margin=margins.min(axis=2), binding_joint=margins.argmin(axis=2),
                    self_distance=self_dist, iterations=iters, speed_ratio=speeds,
                    seconds=time.perf_counter() - t0, solves=int((iters > 0).sum()))


#: The plane grid's spacing (15 x 15 over [-1, 1]): the depth layers use it too.
GRID_SPACING = 2.0 / 14


def box_grid_depths(box: tuple[float, float], spacing: float = GRID_SPACING) -> np.ndarray:
    """The most depth layers at ``spacing`` that fit in ``box`` = (near, far),
    starting at ``near`` (normalized units)."""
    near, far = box
    count = int(np.floor((far - near) / spacing + 1e-9)) + 1
    return near + spacing * np.arange(count)


def reachable_interval(reach: ReachMap) -> tuple[float, float] | None:
    """The widest run of consecutive depths (containing the one nearest 0)
    at which every plane point is reachable with margin: (near, far), or None."""
    ok = reach.depth_column_ok()
    start = int(np.argmin(np.abs(reach.depths)))
    if not ok[start]:
        return None
    lo = hi = start
    while lo > 0 and ok[lo - 1]:
        lo -= 1
    while hi < len(ok) - 1 and ok[hi + 1]:
        hi += 1
    return float(reach.depths[lo]), float(reach.depths[hi])


#: The box chosen for the default workspace (docs/threed_reachability.md): the
#: 60 x 60 cm square extended away from the robot, every point of its
#: 15 x 15 x 2 grid at the plane spacing reachable with margin.  Normalized
#: units along the workspace normal: centre offset from today's plane and
#: half-extent (``workspace.depth``); the layers sit at d = 0 and 2/14.
BOX_DEPTH_OFFSET = 1.0 / 14
BOX_DEPTH_HALF = 1.0 / 14
BOX_DEPTH_LAYERS = 2


def box_depths(offset: float = BOX_DEPTH_OFFSET, half: float = BOX_DEPTH_HALF,
               spacing: float = GRID_SPACING) -> np.ndarray:
    """The depth layers (normalized) of a box ``offset +- half`` at ``spacing``."""
    return box_grid_depths((offset - half, offset + half), spacing)


#: The deep box recommended for 3-D runs (docs/threed_reachability.md): a
#: 40 x 40 cm square, z in [0.25, 0.65] m, extended 20 cm away from the robot;
#: its 15 x 15 x 8 grid (spacing 2/14 units = 2.86 cm) is reachable with margin.
DEEP_BOX_CENTER = (0.55, 0.0, 0.45)
DEEP_BOX_HALF_SIZE = 0.20
DEEP_BOX_DEPTH_OFFSET = 0.5
DEEP_BOX_DEPTH_HALF = 0.5
DEEP_BOX_LAYERS = 8


def deep_box_config() -> StationConfig:
    """A StationConfig whose workspace is the deep box's square."""
    config = StationConfig()
    config.workspace.center = list(DEEP_BOX_CENTER)
    config.workspace.half_size = DEEP_BOX_HALF_SIZE
    return config
