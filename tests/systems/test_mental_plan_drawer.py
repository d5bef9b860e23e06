"""MentalPlanDrawer: one Meshcat line per new plan, none for a plan seen already."""

import numpy as np
import pytest
from pydrake.geometry import Meshcat, MeshcatParams
from pydrake.systems.analysis import Simulator

from srnn_drake.core.plan import MentalPlan
from srnn_drake.core.workspace import Workspace
from srnn_drake.systems.mental_plan_drawer import MentalPlanDrawer


@pytest.fixture
def meshcat(monkeypatch):
    monkeypatch.setenv("DRAKE_ALLOW_NETWORK", "meshcat")  # a localhost server, no downloads
    return Meshcat(MeshcatParams(host="localhost", port=0))


def test_each_new_plan_becomes_one_line(meshcat):
    drawer = MentalPlanDrawer(meshcat, Workspace(), period=0.01)
    simulator = Simulator(drawer)
    context = simulator.get_mutable_context()
    port = drawer.GetInputPort("mental_plan")
    simulator.AdvanceTo(0.02)  # no plan connected yet: nothing drawn
    assert not meshcat.HasPath("/plans/0")
    first = MentalPlan(np.linspace([0.0, 0.0], [0.2, 0.1], 17), start_time=0.0)
    port.FixValue(context, first)
    simulator.AdvanceTo(0.05)  # several publishes of the same plan
    assert meshcat.HasPath("/plans/0") and not meshcat.HasPath("/plans/1")
    port.FixValue(context, MentalPlan(first.positions + 0.1, start_time=0.8))
    simulator.AdvanceTo(0.08)
    assert meshcat.HasPath("/plans/1") and not meshcat.HasPath("/plans/2")
