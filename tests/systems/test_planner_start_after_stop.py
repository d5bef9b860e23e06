"""SrnnPlanner with planner.start_after_stop: a stop in the executing segment shapes the next plan."""

import numpy as np
from pydrake.common.value import AbstractValue

from srnn_drake.core.params import LearnerParams, NetworkParams, PlannerParams
from srnn_drake.core.rng import segment_seed
from srnn_drake.core.srnn import Srnn
from srnn_drake.core.timing import SegmentClock
from srnn_drake.systems.srnn_planner import SrnnPlanner

VIA = np.array([[0.6, 0.0], [-0.6, 0.0]])
CLOCK = SegmentClock(step_duration=0.05, steps=16)
SEED = np.random.SeedSequence(3)


def plan_after_stop(mode, stop_time):
    """Plan 0 from (-0.03, 0.01) toward (0.6, 0); a stop at ``stop_time``; then plan 1."""
    srnn = Srnn(NetworkParams(), PlannerParams(start_after_stop=mode), LearnerParams(), VIA,
                np.random.default_rng(0))
    planner = SrnnPlanner(srnn, SEED, CLOCK, lead=0.04)
    context = planner.CreateDefaultContext()
    tool = np.array([-0.03, 0.01])
    planner.GetInputPort("tool_position").FixValue(context, tool)
    planner.GetInputPort("task").FixValue(context, [0.0, 0.0, 0.0, 0.0])
    planner.GetInputPort("weights").FixValue(context, AbstractValue.Make(srnn.initial_weights()))
    planner.GetInputPort("stop_time").FixValue(context, [stop_time])
    planner.ExecuteInitializationEvents(context)
    executing = planner.GetOutputPort("mental_plan").Eval(context)
    context.SetTime(0.76)  # plan 1 is due: its segment starts at 0.8 s, lead 0.04 s
    planner.ExecuteForcedEvents(context)
    return srnn, tool, executing, planner.GetOutputPort("mental_plan").Eval(context)


def test_not_ahead_plans_with_the_direction_of_the_stopped_step():
    srnn, tool, executing, plan = plan_after_stop("not_ahead", stop_time=0.48)
    k = 10  # the row the stop at 0.48 s halted
    expected, _, _ = srnn.plan(srnn.initial_weights(), tool, 0,
                               np.random.default_rng(segment_seed(SEED, 1)), start_time=0.8,
                               stopped=executing.positions[k] - tool)
    np.testing.assert_array_equal(plan.positions, expected.positions)
    _, _, _, same = plan_after_stop("same", stop_time=0.48)
    assert not np.array_equal(plan.positions, same.positions)


def test_no_stop_or_same_plans_as_without_the_port():
    srnn, tool, _, free = plan_after_stop("not_ahead", stop_time=np.nan)
    plain, _, _ = srnn.plan(srnn.initial_weights(), tool, 0,
                            np.random.default_rng(segment_seed(SEED, 1)), start_time=0.8)
    np.testing.assert_array_equal(free.positions, plain.positions)
    _, _, _, same = plan_after_stop("same", stop_time=0.48)
    np.testing.assert_array_equal(same.positions, plain.positions)
