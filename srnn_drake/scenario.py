"""Scenarios: everything a run needs, loaded from YAML with Drake's typed loader.

A scenario file holds several named scenarios as top-level keys (Drake's
hardware_sim style); ``--scenario-text`` overrides are applied on top.
Note: this module must not use ``from __future__ import annotations``, since
``yaml_load_typed`` reads the field types at run time.
"""

import dataclasses as dc
import importlib.resources
from pathlib import Path
from typing import Optional

import numpy as np
from pydrake.common.yaml import yaml_load_file, yaml_load_typed

from srnn_drake.core.astar import AstarParams
from srnn_drake.core.errors import ConfigError
from srnn_drake.core.geometry import Obstacle
from srnn_drake.core.params import LearnerParams, NetworkParams, PlannerParams, SafetyParams
from srnn_drake.station.config import StationConfig

DEFAULT_SCENARIO_FILE = "online_adaptation.yaml"
# Planners a scenario can select with ``method`` (docs/baseline.md).
METHODS = ("srnn", "astar")


def _e1_via_points() -> list[list[float]]:
    return [[-0.6, -0.6], [0.6, -0.6], [0.6, 0.6], [-0.6, 0.6]]


def _e1_obstacles() -> list[Obstacle]:
    return [Obstacle(center=[0.6, 0.0], radius=0.2)]


@dc.dataclass
class KinematicConfig:
    """The 2-D stand-in robot of the kinematic backend."""

    # Time constant (s) of a first-order lag of the tool behind the plan;
    # 0 follows the plan exactly.
    lag: float = 0.0
    # Std (normalized units) of i.i.d. execution noise added per step.
    noise: float = 0.0


@dc.dataclass
class SchedulerConfig:
    """Segment timing of the Drake loop (DESIGN §3)."""

    # Period (s) at which the scheduler and the planner look at the clock.
    tick: float = 0.01
    # Smallest planning lead (s). The tracker takes a new plan up within its
    # update period, so a plan must exist a little before its start; and
    # with a floor above the measured mean + 3 std (a few ms here) the lead,
    # hence the run, does not depend on wall-clock noise: one plan step.
    min_lead: float = 0.05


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

    # Seed of every random draw in the run.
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
    # Radius of the tool in the workspace plane: obstacles stop it this early.
    tool_radius: float = 0.03
    # Where the tool starts; null starts at the last via point of the loop.
    start_position: Optional[list[float]] = None
    # The planner: "srnn" (the spiking network and its learner) or "astar"
    # (the classical baseline: occupancy grid from contacts + A*).
    method: str = "srnn"
    network: NetworkParams = dc.field(default_factory=NetworkParams)
    planner: PlannerParams = dc.field(default_factory=PlannerParams)
    learner: LearnerParams = dc.field(default_factory=LearnerParams)
    safety: SafetyParams = dc.field(default_factory=SafetyParams)
    # The baseline planner's parameters (used when method is "astar").
    astar: AstarParams = dc.field(default_factory=AstarParams)
    kinematic: KinematicConfig = dc.field(default_factory=KinematicConfig)
    # The Drake station: arm, controller, tracker, safety stop, workspace plane.
    # Its initial_position is replaced by start_position (or the last via point).
    station: StationConfig = dc.field(default_factory=StationConfig)
    scheduler: SchedulerConfig = dc.field(default_factory=SchedulerConfig)
    # A saved model (.npz) to start from instead of the initial weights.
    initial_model: Optional[str] = None
    visualization: VisualizationConfig = dc.field(default_factory=VisualizationConfig)

    def start(self) -> np.ndarray:
        """The tool's start position."""
        if self.start_position is not None:
            return np.asarray(self.start_position, dtype=float)
        return np.asarray(self.via_points[-1], dtype=float)

    def validate(self) -> None:
        """Raise ConfigError naming the first field outside its allowed range."""
        if not 0 < self.simulation_duration < np.inf:
            raise ConfigError(
                f"simulation_duration must be > 0 s (finite), got {self.simulation_duration}")
        if len(self.via_points) < 1:
            raise ConfigError("via_points must hold at least 1 via point")
        for i, via in enumerate(self.via_points):
            _check_point(f"via_points[{i}]", via)
        if not 0 < self.via_tolerance < np.inf:
            raise ConfigError(f"via_tolerance must be > 0, got {self.via_tolerance}")
        if self.via_timeout is not None and not 0 <= self.via_timeout < np.inf:
            raise ConfigError(
                f"via_timeout must be >= 0 s (0 or null: never skip), got {self.via_timeout}")
        for i, obstacle in enumerate(self.obstacles):
            _check_point(f"obstacles[{i}].center", obstacle.center)
            if not 0 < obstacle.radius < np.inf:
                raise ConfigError(f"obstacles[{i}].radius must be > 0, got {obstacle.radius}")
        if not 0 <= self.tool_radius < np.inf:
            raise ConfigError(f"tool_radius must be >= 0, got {self.tool_radius}")
        for i, via in enumerate(self.via_points):
            _check_free(f"via_points[{i}]", via, self.obstacles, self.tool_radius)
        if self.start_position is not None:
            _check_point("start_position", self.start_position)
            _check_free("start_position", self.start_position, self.obstacles,
                        self.tool_radius)
        for name in ("lag", "noise"):
            value = getattr(self.kinematic, name)
            if not 0 <= value < np.inf:
                raise ConfigError(f"kinematic.{name} must be >= 0, got {value}")
        if not (self.scheduler.tick > 0 and self.scheduler.min_lead >= self.scheduler.tick):
            raise ConfigError("scheduler.tick must be > 0 and scheduler.min_lead >= tick, got "
                              f"{self.scheduler.tick} and {self.scheduler.min_lead}")
        self.station.validate()
        self.network.validate()
        self.planner.validate()
        self.learner.validate()
        self.safety.validate()
        if self.method not in METHODS:
            raise ConfigError(f"method must be one of {list(METHODS)}, got {self.method!r}")
        self.astar.validate()
        segment = self.planner.steps * self.planner.step_duration
        if self.simulation_duration < segment - 1e-9:
            raise ConfigError(
                f"simulation_duration must be at least one segment (planner.steps * "
                f"planner.step_duration = {segment:g} s), got {self.simulation_duration}")


def _check_point(name: str, point: list[float]) -> None:
    """A position must be [x, y], finite, within the workspace square."""
    if len(point) != 2 or not all(abs(v) <= 1.0 for v in point):  # NaN fails too
        raise ConfigError(f"{name} = {point} must be [x, y] within [-1, 1]")


def _check_free(name: str, point: list[float], obstacles: list[Obstacle],
                tool_radius: float) -> None:
    """A position must lie outside every obstacle grown by the tool radius."""
    for j, obstacle in enumerate(obstacles):
        clearance = obstacle.radius + tool_radius
        if np.hypot(*np.subtract(point, obstacle.center)) < clearance:
            raise ConfigError(
                f"{name} = {point} lies inside obstacles[{j}]: it must be at least "
                f"radius + tool_radius = {clearance:g} from its center {obstacle.center}")


def _one_line(exc: Exception) -> str:
    """An exception's message on one line (YAML parser messages span several)."""
    problem = getattr(exc, "problem", None)
    mark = getattr(exc, "problem_mark", None)
    if problem and mark is not None:
        return f"{problem} at line {mark.line + 1}, column {mark.column + 1}"
    return " ".join(str(exc).split()) or type(exc).__name__


def default_scenario_file() -> Path:
    """The scenario file shipped with the package."""
    return Path(str(importlib.resources.files("srnn_drake.diagrams") / DEFAULT_SCENARIO_FILE))


def scenario_names(path: Path) -> list[str]:
    """The named scenarios (top-level keys) of a scenario file."""
    try:
        data = yaml_load_file(str(path))
    except Exception as exc:  # the YAML parser raises several types
        raise ConfigError(f"cannot read scenario file {path}: {_one_line(exc)}") from None
    if not isinstance(data, dict):
        raise ConfigError(f"scenario file {path} must be a mapping of named scenarios")
    return list(data)


def load_scenario(*, filename: Optional[str] = None, scenario_name: Optional[str] = None,
                  scenario_text: Optional[str] = None) -> Scenario:
    """Load a named scenario from a file, then apply YAML overrides.

    Args:
        filename: scenario file; the packaged ``online_adaptation.yaml`` when None.
        scenario_name: top-level key in the file; when None, the file is read
            as one scenario.
        scenario_text: YAML mapping applied on top (e.g. from the command line).

    Raises:
        ConfigError: unreadable file, unknown scenario or field, or a bad value.
    """
    path = Path(filename) if filename else default_scenario_file()
    if not path.exists():
        raise ConfigError(f"scenario file {path} does not exist")
    if not path.is_file():
        raise ConfigError(f"scenario file {path} is not a file")
    if scenario_name is not None:
        names = scenario_names(path)
        if scenario_name not in names:
            raise ConfigError(f"no scenario named {scenario_name!r} in {path}; "
                              f"available: {', '.join(names)}")
    # The typed loader and the YAML parser raise several exception types.
    try:
        scenario = yaml_load_typed(schema=Scenario, filename=str(path),
                                   child_name=scenario_name, defaults=Scenario())
    except Exception as exc:
        where = f"{path}" + (f" [{scenario_name}]" if scenario_name else "")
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
            scenario = yaml_load_typed(schema=Scenario, data=text, defaults=scenario)
        except Exception as exc:
            raise ConfigError(f"cannot apply the scenario overrides {text!r}: "
                              f"{_one_line(exc)}") from None
    return scenario
