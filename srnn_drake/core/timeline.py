"""The scenario timeline: obstacles and via points that change while a run goes on.

A scenario's ``events`` list changes the world at given times. Each event
does exactly one thing:

- ``{time: t, move_obstacle: i, center: [x, y]}`` (``radius: r`` too, optionally)
- ``{time: t, resize_obstacle: i, radius: r}``
- ``{time: t, remove_obstacle: i}``
- ``{time: t, add_obstacle: {center: [x, y], radius: r}}``
- ``{time: t, via_points: [[x, y], ...]}``: the via-point loop is replaced;
  its first via point becomes the active one.
- ``{time: t, joint_fault: {joint: J, kind: lock}}``: joint J (a name of the
  arm model, ``joint_1`` ... ``joint_7``) freezes where it is;
  ``{kind: limit, lower: a, upper: b}`` (rad) its range shrinks to [a, b];
  ``{kind: repaired}`` ends the fault of a faulted joint (Drake backend only;
  only the plant changes, docs/faults.md).

In a 3-D workspace (``station.workspace.depth`` > 0) every centre and via
point has three coordinates [x, y, z]; an added obstacle may be a box
(``size``), and a moved one keeps its shape.

Obstacle ``i`` is the i-th obstacle ever defined: the scenario's
``obstacles`` first, then every ``add_obstacle`` in time order. An index
never changes meaning, so a removed obstacle leaves a gap and one put back
is a new obstacle with the next index.

Events take effect at segment boundaries: an event at time t changes the
world from the first boundary at or after t (a multiple of the segment
duration, 0.8 s by default), before that segment is executed; both backends
do the same. The plan of that segment was made before the change (the
planner never sees obstacles anyway).
"""

import dataclasses as dc
from collections.abc import Mapping, Sequence
from typing import Optional

import numpy as np

from srnn_drake.core.errors import ConfigError
from srnn_drake.core.geometry import Obstacle, surface_distance
from srnn_drake.core.task import TaskState

# Note: no ``from __future__ import annotations`` here, since Drake's
# yaml_load_typed reads the field types of ``Event`` at run time.

#: The keys of which an event holds exactly one.
ACTIONS = ("move_obstacle", "resize_obstacle", "remove_obstacle", "add_obstacle", "via_points",
           "joint_fault")
#: The kinds of joint fault (``JointFault.kind``).
FAULT_KINDS = ("lock", "limit", "repaired")


@dc.dataclass
class JointFault:
    """A joint of the arm that locks, loses range, or is repaired (angles in rad)."""

    # The joint's name in the arm model (joint_1 ... joint_7 for the LWR).
    joint: str = ""
    # "lock" (frozen where it is), "limit" (range [lower, upper]) or "repaired".
    kind: str = "lock"
    # The new range (rad), with kind: limit only; inside the joint's own limits.
    lower: Optional[float] = None
    upper: Optional[float] = None


@dc.dataclass
class Event:
    """One change of the world at ``time`` (s); positions in normalized units."""

    # When the change happens (s, in [0, simulation_duration)); it takes
    # effect at the first segment boundary at or after this time.
    time: float = 0.0
    # Index of an obstacle to move to ``center`` (and to ``radius``, if given).
    move_obstacle: Optional[int] = None
    # New centre [x, y] ([x, y, z] in 3-D) (with move_obstacle).
    center: Optional[list[float]] = None
    # Index of an obstacle to give the new ``radius``.
    resize_obstacle: Optional[int] = None
    # New radius (with resize_obstacle, or with move_obstacle).
    radius: Optional[float] = None
    # Index of an obstacle to take away.
    remove_obstacle: Optional[int] = None
    # A new obstacle; it gets the next obstacle index.
    add_obstacle: Optional[Obstacle] = None
    # The via points that replace the current ones from this time on.
    via_points: Optional[list[list[float]]] = None
    # A joint fault (or its repair); Drake backend only.
    joint_fault: Optional[JointFault] = None


@dc.dataclass
class Phase:
    """The world between two changes.

    Attributes:
        start: time (s) from which it holds (a segment boundary).
        obstacles: every obstacle index ever defined -> the obstacle, or None
            while it is absent.
        via_points: (N, 2) the via-point loop in force.
        via_offset: index of ``via_points[0]`` in ``Timeline.all_via_points``.
    """

    start: float
    obstacles: list[Optional[Obstacle]]
    via_points: np.ndarray
    via_offset: int = 0
    # Indices (in the scenario's ``events``) of the events that made it.
    events: list[int] = dc.field(default_factory=list)
    # The joint faults in force: joint name -> its fault (kind lock or limit).
    faults: dict[str, JointFault] = dc.field(default_factory=dict)

    def present(self) -> list[Obstacle]:
        """The obstacles in force (indices are lost; see ``present_indices``)."""
        return [o for o in self.obstacles if o is not None]

    def present_indices(self) -> list[int]:
        """The indices of the obstacles in force."""
        return [i for i, o in enumerate(self.obstacles) if o is not None]


class Timeline:
    """The phases of a run, in time order; the first starts at 0."""

    def __init__(self, phases: Sequence[Phase], all_via_points=None) -> None:
        self.phases = list(phases)
        #: Every via point of every distinct loop, one block per loop at its
        #: ``via_offset`` (the network's context neurons are made for all).
        self.all_via_points = _points(self.phases[0].via_points if all_via_points is None
                                      else all_via_points)
        #: How many obstacle indices the run ever has (Drake geometry slots).
        self.slots = len(self.phases[-1].obstacles)

    @classmethod
    def static(cls, obstacles: Sequence[Obstacle], via_points) -> "Timeline":
        """A timeline without events."""
        return cls([Phase(0.0, list(obstacles), _points(via_points))])

    @classmethod
    def from_events(cls, obstacles: Sequence[Obstacle], via_points,
                    events: Sequence[Event], segment_duration: float,
                    simulation_duration: float, tool_radius: float, *,
                    depth: float = 0.0,
                    joint_limits: Optional[Mapping[str, tuple[float, float]]] = None
                    ) -> "Timeline":
        """The phases that ``events`` make; ConfigError naming the first bad event field.

        The first phase (t = 0) is checked by the scenario's own validation;
        the events at t = 0 are folded into it. ``depth``: the workspace's
        depth (normalized units; 0: the plane), which every position must fit.
        ``joint_limits`` (joint name -> (lower, upper) rad, the arm model's) is
        needed for joint faults.
        """
        last_start = (np.floor(simulation_duration / segment_duration + 1e-9) - 1) \
            * segment_duration
        order = sorted(range(len(events)), key=lambda i: events[i].time)
        obstacles = [dc.replace(o, center=list(o.center)) for o in obstacles]
        phases = [Phase(0.0, list(obstacles), _points(via_points))]
        loops = [phases[0].via_points]
        for i in order:
            event = events[i]
            start = _effective_time(f"events[{i}]", event, segment_duration, last_start,
                                    simulation_duration)
            current = phases[-1]
            if start > current.start:
                _check_phase(current, tool_radius)
                current = Phase(start, list(current.obstacles), current.via_points,
                                current.via_offset, faults=dict(current.faults))
                phases.append(current)
            if _apply(f"events[{i}]", event, current, depth, joint_limits):
                current.via_offset = _loop_offset(loops, current.via_points)
            current.events.append(i)
        _check_phase(phases[-1], tool_radius)
        return cls(phases, np.concatenate(loops))

    @property
    def change_times(self) -> list[float]:
        """The times (s) at which the world changes, after the start."""
        return [p.start for p in self.phases[1:]]

    def index_at(self, time: float) -> int:
        """Index of the phase in force at ``time`` (s)."""
        starts = np.array([p.start for p in self.phases])
        return int(np.searchsorted(starts, time + 1e-9, side="right") - 1)

    def at(self, time: float) -> Phase:
        """The phase in force at ``time`` (s)."""
        return self.phases[self.index_at(time)]

    def slots_at(self, time: float) -> list[Optional[Obstacle]]:
        """Every obstacle index of the run -> the obstacle at ``time``, or None (absent)."""
        obstacles = self.at(time).obstacles
        return obstacles + [None] * (self.slots - len(obstacles))

    def faults_at(self, time: float) -> dict[str, JointFault]:
        """The joint faults in force at ``time``: joint name -> fault (lock or limit)."""
        return dict(self.at(time).faults)

    @property
    def has_faults(self) -> bool:
        """Whether any phase has a joint fault in force."""
        return any(p.faults for p in self.phases)

    def first_fault_time(self) -> Optional[float]:
        """The start (s) of the first phase with a joint fault in force, or None."""
        return next((p.start for p in self.phases if p.faults), None)

    def repair_time(self) -> Optional[float]:
        """The start (s) of the first phase without faults after one with, or None."""
        seen = False
        for phase in self.phases:
            if phase.faults:
                seen = True
            elif seen:
                return phase.start
        return None

    def every_obstacle(self) -> list[Obstacle]:
        """Every distinct obstacle placement of the run (for evaluation only)."""
        seen: list[Obstacle] = []
        for phase in self.phases:
            seen += [o for o in phase.present() if o not in seen]
        return seen


def restart_loop(state: TaskState, time: float) -> TaskState:
    """The task after its via points were replaced at ``time``: the first one is active."""
    return TaskState(active=0, reached=state.reached, activated_at=float(time),
                     skipped=state.skipped)


def _points(via_points) -> np.ndarray:
    points = np.asarray(via_points, dtype=float)
    return points.reshape(-1, points.shape[-1] if points.ndim == 2 else 2)


def _loop_offset(loops: list[np.ndarray], via_points: np.ndarray) -> int:
    """Where ``via_points`` starts among the known loops (appended when new)."""
    offset = 0
    for loop in loops:
        if loop.shape == via_points.shape and np.array_equal(loop, via_points):
            return offset
        offset += len(loop)
    loops.append(via_points)
    return offset


def effective_time(time: float, segment: float) -> float:
    """The segment boundary at which an event at ``time`` takes effect: the first at or after it."""
    return float(np.ceil(time / segment - 1e-9) * segment)


def _effective_time(name: str, event: Event, segment: float, last_start: float,
                    duration: float) -> float:
    """The segment boundary at which ``event`` takes effect."""
    if not 0 <= event.time < duration:  # NaN fails too
        raise ConfigError(f"{name}.time must be in [0, simulation_duration = {duration:g}) s, "
                          f"got {event.time}")
    start = effective_time(event.time, segment)
    if start > last_start + 1e-9:
        raise ConfigError(f"{name}.time = {event.time:g} s takes effect at the segment boundary "
                          f"{start:g} s, after the last segment starts ({last_start:g} s); "
                          f"allowed: [0, {last_start:g}]")
    return start


def _apply(name: str, event: Event, phase: Phase, depth: float = 0.0,
           joint_limits: Optional[Mapping[str, tuple[float, float]]] = None) -> bool:
    """Applies one event to ``phase`` in place; True when it replaced the via points."""
    given = [key for key in ACTIONS if getattr(event, key) is not None]
    if len(given) != 1:
        raise ConfigError(f"{name} must hold exactly one of {', '.join(ACTIONS)}; "
                          f"got {', '.join(given) or 'none'}")
    (action,) = given
    if action == "joint_fault":
        _apply_fault(f"{name}.joint_fault", event.joint_fault, phase, joint_limits)
        return False
    if event.center is not None and action != "move_obstacle":
        raise ConfigError(f"{name}.center goes only with move_obstacle, not {action}")
    if event.radius is not None and action not in ("move_obstacle", "resize_obstacle"):
        raise ConfigError(f"{name}.radius goes only with move_obstacle or resize_obstacle, "
                          f"not {action}")
    if action == "via_points":
        if len(event.via_points) < 1:
            raise ConfigError(f"{name}.via_points must hold at least 1 via point")
        for j, via in enumerate(event.via_points):
            check_point(f"{name}.via_points[{j}]", via, depth)
        phase.via_points = _points(event.via_points)
        return True
    if action == "add_obstacle":
        new = event.add_obstacle
        check_obstacle(f"{name}.add_obstacle", new, depth)
        phase.obstacles.append(Obstacle(center=list(new.center), radius=float(new.radius),
                                        size=None if new.size is None else list(new.size)))
        return False
    index = getattr(event, action)
    present = phase.present_indices()
    if isinstance(index, bool) or index not in present:
        raise ConfigError(f"{name}.{action} = {index}: no obstacle {index} at t = "
                          f"{phase.start:g} s (present: {present})")
    if action == "remove_obstacle":
        phase.obstacles[index] = None
        return False
    old = phase.obstacles[index]
    center, radius = list(old.center), old.radius
    if action == "move_obstacle":
        if event.center is None:
            raise ConfigError(f"{name}.center is needed with move_obstacle")
        check_point(f"{name}.center", event.center, depth)
        center = list(event.center)
    elif event.radius is None:
        raise ConfigError(f"{name}.radius is needed with resize_obstacle")
    if event.radius is not None:
        _check_radius(f"{name}.radius", event.radius)
        radius = float(event.radius)
    phase.obstacles[index] = Obstacle(center=center, radius=radius, size=old.size)
    return False


def _apply_fault(name: str, fault: JointFault, phase: Phase,
                 joint_limits: Optional[Mapping[str, tuple[float, float]]]) -> None:
    """Checks one joint fault and puts it in force in ``phase`` (a repair removes it)."""
    if joint_limits is None:
        raise ConfigError(f"{name}: joint faults need the arm model's joint limits "
                          "(the drake backend)")
    if fault.joint not in joint_limits:
        raise ConfigError(f"{name}.joint = {fault.joint!r}: no such joint; allowed: "
                          f"{', '.join(joint_limits)}")
    if fault.kind not in FAULT_KINDS:
        raise ConfigError(f"{name}.kind = {fault.kind!r}; allowed: {', '.join(FAULT_KINDS)}")
    bounds = [b for b in (fault.lower, fault.upper) if b is not None]
    if fault.kind != "limit" and bounds:
        raise ConfigError(f"{name}.lower and .upper go only with kind: limit, not "
                          f"{fault.kind}")
    if fault.kind == "repaired":
        if fault.joint not in phase.faults:
            raise ConfigError(f"{name}: kind repaired for {fault.joint}, which has no fault "
                              f"at t = {phase.start:g} s (faulted: "
                              f"{', '.join(phase.faults) or 'none'})")
        del phase.faults[fault.joint]
        return
    if fault.kind == "limit":
        low, high = joint_limits[fault.joint]
        if fault.lower is None or fault.upper is None:
            raise ConfigError(f"{name}.lower and .upper (rad) are needed with kind: limit")
        for key in ("lower", "upper"):
            value = getattr(fault, key)
            if not low <= value <= high:  # NaN fails too
                raise ConfigError(f"{name}.{key} = {value} rad must be within the joint's "
                                  f"limits [{low:g}, {high:g}] rad")
        if not fault.lower < fault.upper:
            raise ConfigError(f"{name}.lower = {fault.lower} must be < upper = {fault.upper}")
    phase.faults[fault.joint] = dc.replace(fault)


def _check_phase(phase: Phase, tool_radius: float) -> None:
    """No via point in force lies inside an obstacle in force (grown by the tool)."""
    if not phase.events:
        return
    made_by = ", ".join(f"events[{i}]" for i in phase.events)
    for k, via in enumerate(phase.via_points):
        check_free(f"via_points[{k}] from t = {phase.start:g} s (after {made_by})",
                   via.tolist(), phase.obstacles, tool_radius)


def check_point(name: str, point: Sequence[float], depth: float = 0.0) -> None:
    """A position must be [x, y], finite, within the workspace square; in a 3-D
    workspace of ``depth`` > 0, [x, y, z] with |z| <= depth / 2."""
    if depth <= 0.0:
        if len(point) != 2 or not all(abs(v) <= 1.0 for v in point):  # NaN fails too
            raise ConfigError(f"{name} = {point} must be [x, y] within [-1, 1]")
        return
    half = 0.5 * depth
    if (len(point) != 3 or not all(abs(v) <= 1.0 for v in point[:2])
            or not abs(point[2]) <= half):
        raise ConfigError(f"{name} = {point} must be [x, y, z] within [-1, 1] x [-1, 1] x "
                          f"[{-half:g}, {half:g}] (station.workspace.depth = {depth:g})")


def check_obstacle(name: str, obstacle: Obstacle, depth: float = 0.0) -> None:
    """An obstacle's centre fits the workspace; a radius > 0, a box's ``size`` one
    positive edge per coordinate."""
    check_point(f"{name}.center", obstacle.center, depth)
    _check_radius(f"{name}.radius", obstacle.radius)
    if obstacle.size is not None:
        size = obstacle.size
        if len(size) != len(obstacle.center) or not all(0 < v < np.inf for v in size):
            raise ConfigError(f"{name}.size = {size} must be {len(obstacle.center)} edge "
                              "lengths > 0 (one per coordinate of the centre)")


def check_free(name: str, point: Sequence[float], obstacles: Sequence[Optional[Obstacle]],
               tool_radius: float) -> None:
    """A position must lie outside every obstacle (None: absent) grown by the tool radius."""
    for j, obstacle in enumerate(obstacles):
        if obstacle is None:
            continue
        if obstacle.size is not None or len(point) != 2:
            gap = float(surface_distance(np.asarray(point, dtype=float), obstacle))
            if gap < tool_radius:
                shape = "its surface" if obstacle.size is not None else "its surface (sphere)"
                raise ConfigError(
                    f"{name} = {list(point)} lies inside obstacles[{j}]: it must be at least "
                    f"tool_radius = {tool_radius:.4g} from {shape}, centre {obstacle.center}")
            continue
        clearance = obstacle.radius + tool_radius
        if np.hypot(*np.subtract(point, obstacle.center)) < clearance:
            raise ConfigError(
                f"{name} = {list(point)} lies inside obstacles[{j}]: it must be at least "
                f"radius + tool_radius = {clearance:.4g} from its center {obstacle.center}")


def _check_radius(name: str, radius: float) -> None:
    if not 0 < radius < np.inf:
        raise ConfigError(f"{name} must be > 0, got {radius}")
