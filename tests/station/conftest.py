"""Shared set-up of the station tests."""

import dataclasses as dc

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from srnn_drake.station.harness import BuildPlanDiagram
from srnn_drake.station.station import StationConfig
from srnn_drake.systems.plan_source import plans_along

#: Where the bare station's commanded step goes (normalized units).
TARGET = np.array([0.5, 0.5])


def _step_station(tracking: bool = False, hold: str = "last_good",
                  ik_seed: str = "reference"):
    """A bare station following a held start, a 2.4 s step to TARGET, then a hold (at 0.8 s)."""
    config = StationConfig()
    config = dc.replace(config, tracking_stop=dc.replace(config.tracking_stop,
                                                         enabled=tracking, hold=hold),
                        tracker=dc.replace(config.tracker, ik_seed=ik_seed))
    start = np.array(config.initial_position)
    # Hold 0.8 s, then a straight 2.4 s step to TARGET, then hold.
    path = [start] * 16 + [start + (TARGET - start) * min(1.0, k / 48) for k in range(81)]
    run = BuildPlanDiagram(config, [], plans_along(np.array(path)))
    simulator = Simulator(run.diagram)
    simulator.Initialize()
    simulator.AdvanceTo(0.8)
    plant = run.station.GetSubsystemByName("plant")
    return run, simulator, plant


@pytest.fixture
def step_station():
    """``step_station(tracking=False, hold="last_good", ik_seed="reference")``: (run,
    simulator, plant) of a bare
    station at 0.8 s, before a 2.4 s step from its start to TARGET."""
    return _step_station
