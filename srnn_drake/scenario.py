"""Scenarios: everything a run needs, loaded from YAML with Drake's typed loader.

A scenario file holds several named scenarios as top-level keys (Drake's
hardware_sim style); ``--scenario-text`` overrides are applied on top.
Note: this module must not use ``from __future__ import annotations``, since
``yaml_load_typed`` reads the field types at run time.
"""

import dataclasses as dc
from pathlib import Path
from typing import Optional

import numpy as np
from pydrake.common.yaml import yaml_load_data, yaml_load_file, yaml_load_typed

from srnn_drake.core.astar import AstarParams
from srnn_drake.core.errors import ConfigError
from srnn_drake.core.geometry import Obstacle
from srnn_drake.core.params import LearnerParams, NetworkParams, PlannerParams
from srnn_drake.core.timeline import Event, Timeline, check_free, check_obstacle, check_point
from srnn_drake.packaged import packaged_folder
from srnn_drake.schema import check_fields
from srnn_drake.station.config import StationConfig
from srnn_drake.station.joints import lwr_joint_limits

DEFAULT_SCENARIO_FILE = "online_adaptation.yaml"
# Planners a scenario can select with ``method`` (docs/baseline.md).
METHODS = ("srnn", "astar")
# Where the kinematic point tool stops (KinematicConfig.stop_at).
KINEMATIC_STOPS = ("contact", "margin")
# The longest run (s): every segment's record is kept in memory (about 1 kB each)
# and the longest packaged run is 1200 s; 1e12 s would run for ever.
MAX_DURATION = 100_000.0
# Seeds are stored as int64 in logs; numpy's SeedSequence takes any of them.
MAX_SEED = 2 ** 63
# Top-level keys of older scenario files and the one field that replaced each.
MOVED_KEYS = {
    "tool_radius": "station.tool_radius (metres; normalized units are derived from it)",
    "start_position": "station.initial_position (normalized units)",
    "safety": "station.safety (post_stop; retract_distance and retract_speed now in m, m/s)",
    "scheduler.min_lead": "scheduler.lead (a fixed lead in s; no measured lead in simulation)",
    "scheduler.tick": "scheduler.lead (the planners run once per segment, not on a tick)",
}


def _e1_via_points() -> list[list[float]]:
    return [[-0.6, -0.6], [0.6, -0.6], [0.6, 0.6], [-0.6, 0.6]]


def _e1_obstacles() -> list[Obstacle]:
    return [Obstacle(center=[0.6, 0.0], radius=0.2)]


def _scenario_station() -> StationConfig:
    # In a scenario the start defaults to the last via point (Scenario.start).
    return StationConfig(initial_position=None)


@dc.dataclass
class KinematicConfig:
    """The 2-D stand-in robot of the kinematic backend."""

    # Time constant (s) of a first-order lag of the tool behind the plan;
    # 0 follows the plan exactly.
    lag: float = 0.0
    # Std (normalized units) of i.i.d. execution noise added per step.
    noise: float = 0.0
    # Where the point tool is stopped: "contact" (the tool touches the
    # obstacle: radius + tool radius, the default) or "margin" (where the
    # Drake station's safety stop latches: radius + tool radius +
    # station.safety.margin, Scenario.stop_distance; docs/station.md).
    stop_at: str = "contact"


@dc.dataclass
class SchedulerConfig:
    """Segment timing of the Drake loop: when the next segment is planned."""

    # Planning lead (s): segment k + 1 is planned this long before it starts,
    # from the arm's position then. Simulated time stands still while the
    # planner runs, so the lead is fixed, not measured (runs do not depend
    # on the machine's load); the lead a real-time arm would need (mean + 3
    # std of the measured planning times, a few ms here) is logged beside it.
    # It must exceed the tracker's update period, which takes the plan up.
    lead: float = 0.04


@dc.dataclass
class VisualizationConfig:
    """Optional outputs that cost time."""

    # Record a Meshcat replay (Drake backend) into the run folder's
    # replay.html, as --html does.
    meshcat: bool = False
    # Write the paper-style figures into the run folder.
    figures: bool = True


@dc.dataclass
class Scenario:
    """One online-adaptation run. All positions are normalized workspace units."""

    # One line saying what the scenario is for (``srnn-drake run --help`` lists it).
    description: str = ""
    # Seed of every random draw in the run, in [0, 2^63).
    random_seed: int = 0
    # Simulated time (s).
    simulation_duration: float = 400.0
    # Via points [x, y], visited in order and looped (E1: corners of a square).
    via_points: list[list[float]] = dc.field(default_factory=_e1_via_points)
    # A via point is reached when the tool is closer than this.
    via_tolerance: float = 0.1
    # A via point not reached within this many seconds of becoming active is
    # recorded as skipped and the next one becomes active (so an unreachable
    # one never stalls a run); 0 or null: never skip.
    via_timeout: Optional[float] = 30.0
    # Obstacles unknown to the planner (E1: one on the right edge).
    obstacles: list[Obstacle] = dc.field(default_factory=_e1_obstacles)
    # The timeline: obstacles moved, resized, removed or added and via points
    # replaced while the run goes on, each at the first segment boundary at
    # or after its time (schema in srnn_drake/core/timeline.py), e.g.
    # [{time: 300.0, move_obstacle: 0, center: [0.0, 0.6]}].
    events: list[Event] = dc.field(default_factory=list)
    # The planner: "srnn" (the spiking network and its learner) or "astar"
    # (the classical baseline: occupancy grid from contacts + A*).
    method: str = "srnn"
    network: NetworkParams = dc.field(default_factory=NetworkParams)
    planner: PlannerParams = dc.field(default_factory=PlannerParams)
    learner: LearnerParams = dc.field(default_factory=LearnerParams)
    # The baseline planner's parameters (used when method is "astar").
    astar: AstarParams = dc.field(default_factory=AstarParams)
    kinematic: KinematicConfig = dc.field(default_factory=KinematicConfig)
    # The robot: workspace plane, tool (its radius and start position, used
    # by both backends), safety stop and what follows a stop (both backends),
    # controller, tracker and scene (Drake backend).
    station: StationConfig = dc.field(default_factory=_scenario_station)
    scheduler: SchedulerConfig = dc.field(default_factory=SchedulerConfig)
    # A saved model (.npz) to start from instead of the initial weights.
    initial_model: Optional[str] = None
    visualization: VisualizationConfig = dc.field(default_factory=VisualizationConfig)

    @property
    def depth(self) -> float:
        """The workspace depth (normalized units, ``station.workspace.depth``); 0: the plane."""
        return float(self.station.workspace.depth)

    @property
    def dim(self) -> int:
        """2 (the plane) or 3 (a 3-D workspace box): coordinates of every position."""
        return 3 if self.depth > 0.0 else 2

    def bounds(self) -> np.ndarray | None:
        """Half-extents of the 3-D box the kinematic tool stays in; None in 2-D ([-1, 1]^2)."""
        return None if self.dim == 2 else np.array([1.0, 1.0, 0.5 * self.depth])

    @property
    def tool_radius(self) -> float:
        """The tool radius in normalized units, derived from ``station.tool_radius`` (m)."""
        return self.station.tool_radius / self.station.workspace.half_size

    @property
    def stop_distance(self) -> float:
        """Tool-centre clearance (normalized units) from an obstacle's surface at which the
        Drake station's safety stop latches: tool radius + ``station.safety.margin``."""
        return ((self.station.tool_radius + self.station.safety.margin)
                / self.station.workspace.half_size)

    def kinematic_stop_clearance(self) -> float:
        """Clearance at which the kinematic point tool stops (``kinematic.stop_at``)."""
        return self.stop_distance if self.kinematic.stop_at == "margin" else self.tool_radius

    def start(self) -> np.ndarray:
        """The tool's start position: ``station.initial_position``, else the last via point."""
        if self.station.initial_position is not None:
            return np.asarray(self.station.initial_position, dtype=float)
        return np.asarray(self.via_points[-1], dtype=float)

    def station_config(self) -> StationConfig:
        """The station's config with the start position filled in (for ``MakeStation``),
        and the tracking stop on when the scenario has joint faults (unless set)."""
        tracking = self.station.tracking_stop
        if tracking.enabled is None:
            faults = any(e.joint_fault is not None for e in self.events)
            tracking = dc.replace(tracking, enabled=faults)
        return dc.replace(self.station, initial_position=[float(v) for v in self.start()],
                          tracking_stop=tracking)

    def retract(self) -> tuple[float, float]:
        """(distance, speed) of the post-stop retract in normalized units; distance 0: hold."""
        safety, metres = self.station.safety, self.station.workspace.half_size
        distance = safety.retract_distance if safety.post_stop == "retract" else 0.0
        return distance / metres, safety.retract_speed / metres

    def timeline(self) -> Timeline:
        """The obstacles and via points in force over time (ConfigError for a bad event)."""
        segment = self.planner.steps * self.planner.step_duration
        limits = lwr_joint_limits() if any(e.joint_fault is not None for e in self.events) \
            else None
        return Timeline.from_events(self.obstacles, self.via_points, self.events, segment,
                                    self.simulation_duration, self.tool_radius,
                                    depth=self.depth, joint_limits=limits)

    def check_backend(self, backend: str) -> None:
        """Raise ConfigError for an option that ``backend`` cannot honour."""
        safety = self.station.safety
        if backend == "live" and any(o.size is not None for o in self.obstacles):
            raise ConfigError("obstacles[].size: live mode has no box obstacles in this "
                              "version (allowed: circles, or the drake backend)")
        if backend == "drake" and safety.post_stop != "hold":
            raise ConfigError(f"station.safety.post_stop = {safety.post_stop!r} needs the "
                              "kinematic backend; the drake backend allows only 'hold'")
        if backend == "kinematic" and not safety.enabled:
            raise ConfigError("station.safety.enabled = false needs the drake backend; the "
                              "kinematic tool always stops at obstacles (allowed: true)")
        if backend == "kinematic":
            faults = [i for i, e in enumerate(self.events) if e.joint_fault is not None]
            if faults:
                raise ConfigError(f"events[{faults[0]}].joint_fault needs the drake backend "
                                  "(the kinematic point tool has no joints)")
        if backend == "kinematic" and self.visualization.meshcat:
            raise ConfigError("visualization.meshcat = true needs the drake backend (the "
                              "kinematic backend has no 3-D scene; allowed: false)")

    def validate(self) -> None:
        """Raise ConfigError naming the first field outside its allowed range."""
        seed = self.random_seed
        if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < MAX_SEED:
            raise ConfigError(f"random_seed must be an integer in [0, {MAX_SEED - 1}], "
                              f"got {seed!r}")
        if not 0 < self.simulation_duration <= MAX_DURATION:
            raise ConfigError(
                f"simulation_duration must be > 0 s and at most {MAX_DURATION:g} s, "
                f"got {self.simulation_duration:g}")
        if len(self.via_points) < 1:
            raise ConfigError("via_points must hold at least 1 via point")
        self.station.workspace.validate()
        for i, via in enumerate(self.via_points):
            check_point(f"via_points[{i}]", via, self.depth)
        if not 0 < self.via_tolerance < np.inf:
            raise ConfigError(f"via_tolerance must be > 0, got {self.via_tolerance}")
        if self.via_timeout is not None and not 0 <= self.via_timeout < np.inf:
            raise ConfigError(
                f"via_timeout must be >= 0 s (0 or null: never skip), got {self.via_timeout}")
        for i, obstacle in enumerate(self.obstacles):
            check_obstacle(f"obstacles[{i}]", obstacle, self.depth)
        if not 0 < self.station.tool_radius < np.inf:
            raise ConfigError(
                f"station.tool_radius must be > 0 m, got {self.station.tool_radius}")
        for i, via in enumerate(self.via_points):
            check_free(f"via_points[{i}]", via, self.obstacles, self.tool_radius)
        start = self.station.initial_position
        if start is not None:
            check_point("station.initial_position", start, self.depth)
            check_free("station.initial_position", start, self.obstacles, self.tool_radius)
        for name in ("lag", "noise"):
            value = getattr(self.kinematic, name)
            if not 0 <= value < np.inf:
                raise ConfigError(f"kinematic.{name} must be >= 0, got {value}")
        if self.kinematic.stop_at not in KINEMATIC_STOPS:
            raise ConfigError(f"kinematic.stop_at must be one of {list(KINEMATIC_STOPS)}, "
                              f"got {self.kinematic.stop_at!r}")
        self.station_config().validate()
        self.network.validate()
        self.planner.validate()
        self.learner.validate()
        if self.method not in METHODS:
            raise ConfigError(f"method must be one of {list(METHODS)}, got {self.method!r}")
        self.astar.validate()
        update = self.station.tracker.update_period
        segment = self.planner.steps * self.planner.step_duration
        if not update < self.scheduler.lead < segment:
            raise ConfigError(
                f"scheduler.lead must be in ({update:g}, {segment:g}) s (above "
                f"station.tracker.update_period, below one segment), got {self.scheduler.lead}")
        if self.simulation_duration < segment - 1e-9:
            raise ConfigError(
                f"simulation_duration must be at least one segment (planner.steps * "
                f"planner.step_duration = {segment:g} s), got {self.simulation_duration}")
        self.timeline()


def _one_line(exc: Exception) -> str:
    """An exception's message on one line (YAML parser messages span several)."""
    problem = getattr(exc, "problem", None)
    mark = getattr(exc, "problem_mark", None)
    if problem and mark is not None:
        return f"{problem} at line {mark.line + 1}, column {mark.column + 1}"
    return " ".join(str(exc).split()) or type(exc).__name__


def _check_moved_keys(data: object, where: str) -> None:
    """Name the new field when a scenario mapping uses a key that has moved."""
    if isinstance(data, dict):
        for key, new in MOVED_KEYS.items():
            section, _, field = key.rpartition(".")
            mapping = data.get(section) if section else data
            if isinstance(mapping, dict) and field in mapping:
                raise ConfigError(f"{where}: {key} was replaced by {new}")
        station = data.get("station")
        if isinstance(station, dict) and "time_step" in station:
            raise ConfigError(f"{where}: station.time_step was replaced by "
                              "station.plant.time_step (s)")


def _check_schema(data: object, where: str) -> None:
    """ConfigError naming the field path of the first unknown key or mistyped value."""
    try:
        check_fields(data, Scenario)
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from None


def default_scenario_file() -> Path:
    """The scenario file shipped with the package (or the checkout's diagrams/)."""
    return packaged_folder("diagrams") / DEFAULT_SCENARIO_FILE


def _read_mapping(path: Path) -> dict:
    """The top-level mapping of a scenario file (ConfigError if unreadable or not one)."""
    if not path.exists():
        raise ConfigError(f"scenario file {path} does not exist")
    if not path.is_file():
        raise ConfigError(f"scenario file {path} is not a file")
    try:
        data = yaml_load_file(str(path))
    except Exception as exc:  # the YAML parser raises several types
        raise ConfigError(f"cannot read scenario file {path}: {_one_line(exc)}") from None
    if not isinstance(data, dict):
        raise ConfigError(f"scenario file {path} must be a mapping of named scenarios "
                          "or one scenario")
    return data


def _is_one_scenario(data: dict) -> bool:
    """True for a file holding one scenario (as a run folder's scenario.yaml does).

    A file of named scenarios maps names to mappings; one that has a scenario
    field as a key, or a value that is not a mapping, is one scenario (whose
    unknown keys ``check_fields`` then names).
    """
    fields = {f.name for f in dc.fields(Scenario)} | set(MOVED_KEYS)
    return bool(data) and (bool(set(data) & fields)
                           or any(not isinstance(v, dict) for v in data.values()))


def scenario_names(path: Path) -> list[str]:
    """The named scenarios (top-level keys) of a scenario file; [] for a one-scenario file."""
    data = _read_mapping(Path(path))
    return [] if _is_one_scenario(data) else list(data)


def scenario_descriptions(path: Path) -> dict[str, str]:
    """Each named scenario's ``description`` (empty where it has none)."""
    data = _read_mapping(Path(path))
    return {name: " ".join(str(body.get("description") or "").split())
            for name, body in data.items() if isinstance(body, dict)}


def pick_scenario(filename: Optional[str], name: Optional[str],
                  default: str = "e1") -> Optional[str]:
    """The scenario to load from ``filename``: ``name``, or None for a one-scenario file.

    Without a name, a file of named scenarios gives ``default`` when it has one
    of that name, and is a ConfigError listing its scenarios otherwise.
    """
    path = Path(filename) if filename else default_scenario_file()
    names = scenario_names(path)
    if name:
        if not names:
            raise ConfigError(f"--scenario {name!r}: {path} holds one scenario, not named "
                              "ones; leave --scenario out")
        return name
    if not names:
        return None
    if default in names:
        return default
    raise ConfigError(f"{path} holds several scenarios and none is named {default!r}: "
                      f"choose one with --scenario (available: {', '.join(names)})")


def load_scenario(*, filename: Optional[str] = None, scenario_name: Optional[str] = None,
                  scenario_text: Optional[str] = None) -> Scenario:
    """Load a named scenario from a file, then apply YAML overrides.

    Args:
        filename: scenario file; the packaged ``online_adaptation.yaml`` when None.
        scenario_name: top-level key in the file; when None, the file is read
            as one scenario (a run folder's ``scenario.yaml``).
        scenario_text: YAML mapping applied on top (e.g. from the command line).

    Raises:
        ConfigError: unreadable file, unknown scenario or field, or a bad value.
    """
    path = Path(filename) if filename else default_scenario_file()
    data = _read_mapping(path)
    if scenario_name is not None:
        if scenario_name not in data or _is_one_scenario(data):
            names = scenario_names(path)
            raise ConfigError(f"no scenario named {scenario_name!r} in {path}; available: "
                              f"{', '.join(names) or 'none (it holds one scenario)'}")
        data = data[scenario_name]
    where = f"{path}" + (f" [{scenario_name}]" if scenario_name else "")
    _check_moved_keys(data, f"scenario {where}")
    _check_schema(data, f"scenario {where}")
    # The typed loader and the YAML parser raise several exception types.
    try:
        scenario = yaml_load_typed(schema=Scenario, filename=str(path),
                                   child_name=scenario_name, defaults=Scenario())
    except Exception as exc:
        raise ConfigError(f"cannot load scenario {where}: {_one_line(exc)}") from None
    if scenario_text:
        scenario = apply_overrides(scenario, [scenario_text])
    scenario.validate()
    return scenario


def apply_overrides(scenario: Scenario, texts: list[str]) -> Scenario:
    """A copy of ``scenario`` with YAML override mappings applied in order (not validated)."""
    for text in texts:
        # The typed loader and the YAML parser raise several exception types.
        try:
            data = yaml_load_data(text)
        except Exception as exc:
            raise ConfigError(f"cannot apply the scenario overrides {text!r}: "
                              f"{_one_line(exc)}") from None
        _check_moved_keys(data, f"scenario overrides {text!r}")
        _check_schema(data, f"scenario overrides {text!r}")
        try:
            scenario = yaml_load_typed(schema=Scenario, data=text, defaults=scenario)
        except Exception as exc:
            raise ConfigError(f"cannot apply the scenario overrides {text!r}: "
                              f"{_one_line(exc)}") from None
    return scenario
