"""Banded weights through the Drake learner and planner (issue 7)."""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantValueSource, ConstantVectorSource

from srnn_drake.core.params import LearnerParams, NetworkParams, PlannerParams
from srnn_drake.core.plan import MentalPlan
from srnn_drake.core.srnn import Srnn
from srnn_drake.core.timing import SegmentClock
from srnn_drake.core.weights import BandedWeights
from srnn_drake.systems.srnn_learner import SrnnLearner
from srnn_drake.systems.srnn_planner import SrnnPlanner

CLOCK = SegmentClock(step_duration=0.05, steps=16)


def make_srnn():
    return Srnn(NetworkParams(grid_size=20), PlannerParams(), LearnerParams(),
                [[0.6, -0.6]], np.random.default_rng(0))


def test_learner_updates_banded_weights_and_the_planner_plans_from_them():
    srnn = make_srnn()
    initial = srnn.initial_weights()
    assert isinstance(initial, BandedWeights)
    plan = MentalPlan(np.column_stack([np.linspace(-0.5, 0.1, 17), np.zeros(17)]), 0.0, 0.05)
    builder = DiagramBuilder()
    learner = builder.AddSystem(SrnnLearner(srnn, initial, np.random.SeedSequence(0), CLOCK))
    plan_source = builder.AddSystem(ConstantValueSource(AbstractValue.Make(plan)))
    tool = builder.AddSystem(ConstantVectorSource([0.1, 0.0]))
    stop = builder.AddSystem(ConstantVectorSource([0.21]))
    builder.Connect(plan_source.get_output_port(), learner.GetInputPort("mental_plan"))
    builder.Connect(tool.get_output_port(), learner.GetInputPort("tool_position"))
    builder.Connect(stop.get_output_port(), learner.GetInputPort("stop_time"))
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(0.801)
    context = learner.GetMyContextFromRoot(simulator.get_context())
    weights = learner.GetOutputPort("weights").Eval(context)
    assert isinstance(weights, BandedWeights) and weights != initial
    assert initial == srnn.initial_weights()  # the caller's copy is untouched

    planner = SrnnPlanner(srnn, np.random.SeedSequence(3), CLOCK, lead=0.04)
    planner_context = planner.CreateDefaultContext()
    planner.GetInputPort("tool_position").FixValue(planner_context, [-0.6, -0.6])
    planner.GetInputPort("task").FixValue(planner_context, [0.0, 0.0, 0.0, 0.0])
    planner.GetInputPort("weights").FixValue(planner_context, AbstractValue.Make(weights))
    planner.ExecuteInitializationEvents(planner_context)
    first = planner.GetOutputPort("mental_plan").Eval(planner_context)
    np.testing.assert_allclose(first.positions[0], [-0.6, -0.6])
    assert first.positions[-1, 0] > -0.6  # heads for the via point at (0.6, -0.6)
