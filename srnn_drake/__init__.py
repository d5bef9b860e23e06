"""srnn_drake: online obstacle learning with a stochastic recurrent spiking network on Drake.

Build the loop from a scenario and simulate it as any Drake Diagram::

    from pydrake.systems.analysis import Simulator
    from srnn_drake import BuildOnlineLoop, load_scenario

    loop = BuildOnlineLoop(load_scenario(scenario_name="e1"))
    simulator = Simulator(loop.diagram)
    simulator.AdvanceTo(60.0)
    simulator.AdvancePendingEvents()  # the events of the segment ending at 60 s
    print(loop.summary(simulator.get_context()))
"""

from __future__ import annotations

import importlib

__version__ = "0.1.0"

# Public name -> defining module. Imported on first use, so that the numpy-only
# ``srnn_drake.core`` stays importable without pydrake.
_EXPORTS = {
    "BuildOnlineLoop": "srnn_drake.builder",
    "OnlineLoop": "srnn_drake.builder",
    "Scenario": "srnn_drake.scenario",
    "load_scenario": "srnn_drake.scenario",
    "MakeStation": "srnn_drake.station.station",
    "StationConfig": "srnn_drake.station.config",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name not in _EXPORTS:
        raise AttributeError(f"module 'srnn_drake' has no attribute {name!r}")
    return getattr(importlib.import_module(_EXPORTS[name]), name)


def __dir__() -> list[str]:
    return sorted([*globals(), *__all__])
