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

from srnn_drake.core.errors import ConfigError
from srnn_drake.core.geometry import Obstacle
from srnn_drake.core.params import LearnerParams, NetworkParams, PlannerParams, SafetyParams

DEFAULT_SCENARIO_FILE = "online_adaptation.yaml"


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
class VisualizationConfig:
    """Optional outputs that cost time."""

    # Record a Meshcat replay (Drake backend) and export it as HTML.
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
    # Obstacles unknown to the planner (E1: one on the right edge).
    obstacles: list[Obstacle] = dc.field(default_factory=_e1_obstacles)
    # Radius of the tool in the workspace plane: obstacles stop it this early.
    tool_radius: float = 0.03
    # Where the tool starts; null starts at the last via point of the loop.
    start_position: Optional[list[float]] = None
    network: NetworkParams = dc.field(default_factory=NetworkParams)
    planner: PlannerParams = dc.field(default_factory=PlannerParams)
    learner: LearnerParams = dc.field(default_factory=LearnerParams)
    safety: SafetyParams = dc.field(default_factory=SafetyParams)
    kinematic: KinematicConfig = dc.field(default_factory=KinematicConfig)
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
        if not self.simulation_duration > 0:
            raise ConfigError(
                f"simulation_duration must be > 0 s, got {self.simulation_duration}")
        if len(self.via_points) < 1:
            raise ConfigError("via_points must hold at least 1 via point")
        for i, via in enumerate(self.via_points):
            if len(via) != 2 or max(abs(v) for v in via) > 1.0:
                raise ConfigError(f"via_points[{i}] = {via} must be [x, y] within [-1, 1]")
        if not self.via_tolerance > 0:
            raise ConfigError(f"via_tolerance must be > 0, got {self.via_tolerance}")
        for i, obstacle in enumerate(self.obstacles):
            if len(obstacle.center) != 2 or max(abs(c) for c in obstacle.center) > 1.0:
                raise ConfigError(
                    f"obstacles[{i}].center = {obstacle.center} must be [x, y] within [-1, 1]")
            if not obstacle.radius > 0:
                raise ConfigError(f"obstacles[{i}].radius must be > 0, got {obstacle.radius}")
        if self.tool_radius < 0:
            raise ConfigError(f"tool_radius must be >= 0, got {self.tool_radius}")
        if self.kinematic.lag < 0 or self.kinematic.noise < 0:
            raise ConfigError("kinematic.lag and kinematic.noise must be >= 0")
        self.network.validate()
        self.planner.validate()
        self.learner.validate()
        self.safety.validate()


def default_scenario_file() -> Path:
    """The scenario file shipped with the package."""
    return Path(str(importlib.resources.files("srnn_drake.diagrams") / DEFAULT_SCENARIO_FILE))


def scenario_names(path: Path) -> list[str]:
    """The named scenarios (top-level keys) of a scenario file."""
    try:
        data = yaml_load_file(str(path))
    except Exception as exc:  # the YAML parser raises several types
        raise ConfigError(f"cannot read scenario file {path}: {exc}") from None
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
    if not path.is_file():
        raise ConfigError(f"scenario file {path} does not exist")
    if scenario_name is not None:
        names = scenario_names(path)
        if scenario_name not in names:
            raise ConfigError(f"no scenario named {scenario_name!r} in {path}; "
                              f"available: {', '.join(names)}")
    try:
        scenario = yaml_load_typed(schema=Scenario, filename=str(path),
                                   child_name=scenario_name, defaults=Scenario())
        if scenario_text:
            scenario = yaml_load_typed(schema=Scenario, data=scenario_text, defaults=scenario)
    except (RuntimeError, ValueError, TypeError, AssertionError, KeyError) as exc:
        where = f"{path}" + (f" [{scenario_name}]" if scenario_name else "")
        message = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ConfigError(f"cannot load scenario {where}: {message}") from None
    scenario.validate()
    return scenario
