"""CartesianTracker on a bare context: FixValue, ExecuteForcedEvents, Eval."""

import numpy as np
import pytest
from pydrake.common.value import AbstractValue

from srnn_drake.core.plan import MentalPlan
from srnn_drake.station.station import MakeControlPlant, MakeIk, StationConfig, TOOL_TIP_FRAME
from srnn_drake.systems.cartesian_tracker import CartesianTracker


@pytest.fixture(scope="module")
def setup():
    config = StationConfig()
    plant = MakeControlPlant(config)
    ik = MakeIk(config, plant)
    tracker = CartesianTracker(ik, config.workspace, 7, update_period=0.004,
                               reference_period=0.001, plant_time_step=0.001)
    return config, plant, ik, tracker


def tool_at(plant, q, workspace):
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, q)
    p = plant.GetFrameByName(TOOL_TIP_FRAME).CalcPoseInWorld(ctx).translation()
    return workspace.to_normalized(p)


def make_context(tracker, q0, plan=None, stop=0.0):
    ctx = tracker.CreateDefaultContext()
    tracker.GetInputPort("measured_state").FixValue(ctx, np.concatenate([q0, np.zeros(7)]))
    tracker.GetInputPort("stop").FixValue(ctx, [stop])
    if plan is not None:
        tracker.GetInputPort("mental_plan").FixValue(ctx, AbstractValue.Make(plan))
    return ctx


def sample(tracker, ctx, t):
    """Desired (q, v) after the reference update that serves time t."""
    ctx.SetTime(t - 0.001)  # an update at t - dt samples t (reference_period = dt)
    tracker.ExecuteForcedEvents(ctx)
    return (tracker.GetOutputPort("desired_state").Eval(ctx),
            tracker.GetOutputPort("desired_acceleration").Eval(ctx))


def test_ports(setup):
    _, _, _, tracker = setup
    assert tracker.GetInputPort("mental_plan") is not None
    assert tracker.GetInputPort("stop").size() == 1
    assert tracker.GetInputPort("measured_state").size() == 14
    assert tracker.GetOutputPort("desired_state").size() == 14
    assert tracker.GetOutputPort("desired_acceleration").size() == 7


def test_holds_before_any_plan(setup):
    _, _, ik, tracker = setup
    q0 = ik.q_nominal
    ctx = make_context(tracker, q0)
    tracker.ExecuteForcedEvents(ctx)
    x = tracker.GetOutputPort("desired_state").Eval(ctx)
    np.testing.assert_allclose(x, np.concatenate([q0, np.zeros(7)]))


def test_plan_rows_are_reached_at_their_times(setup):
    config, plant, ik, tracker = setup
    q0 = ik.q_nominal
    rows = np.column_stack([np.linspace(0, 0.3, 9), np.linspace(0, -0.2, 9)])
    plan = MentalPlan(rows, start_time=0.1, step_duration=0.05)
    ctx = make_context(tracker, q0, plan)
    ctx.SetTime(0.09)
    tracker.ExecuteForcedEvents(ctx)  # takes up the plan (IK happens here)
    memory = tracker.get_memory(ctx)
    assert memory.hold_q is None and len(memory.segments) == 1
    assert memory.ik_max_error < 1e-5
    for k in (0, 3, 8):
        x, _ = sample(tracker, ctx, plan.start_time + k * plan.step_duration)
        p = tool_at(plant, x[:7], config.workspace)
        assert np.linalg.norm(p - rows[k]) * config.workspace.half_size < 1e-5
    # After the end: holds the last row with zero velocity and acceleration.
    x, a = sample(tracker, ctx, plan.end_time + 0.2)
    np.testing.assert_allclose(x[7:], 0)
    np.testing.assert_allclose(a, 0)
    assert np.linalg.norm(tool_at(plant, x[:7], config.workspace) - rows[-1]) < 1e-4


def test_velocity_is_continuous_across_plans(setup):
    _, _, ik, tracker = setup
    dt = 0.05
    path = np.column_stack([np.linspace(-0.2, 0.4, 17), np.zeros(17)])
    first = MentalPlan(path[:9], start_time=0.0, step_duration=dt)
    second = MentalPlan(path[8:], start_time=first.end_time, step_duration=dt)
    ctx = make_context(tracker, ik.q_nominal, first)
    tracker.ExecuteForcedEvents(ctx)
    x_before, _ = sample(tracker, ctx, first.end_time - 0.001)
    tracker.GetInputPort("mental_plan").FixValue(ctx, AbstractValue.Make(second))
    ctx.SetTime(first.end_time - 0.005)
    tracker.ExecuteForcedEvents(ctx)
    x_after, _ = sample(tracker, ctx, first.end_time + 0.001)
    assert np.linalg.norm(x_before[7:]) > 0.05  # it is moving
    np.testing.assert_allclose(x_after[7:], x_before[7:], atol=0.02)


def test_stop_holds_measured_position_until_a_new_plan(setup):
    _, _, ik, tracker = setup
    q0 = ik.q_nominal
    rows = np.column_stack([np.linspace(0, 0.3, 9), np.zeros(9)])
    plan = MentalPlan(rows, start_time=0.0, step_duration=0.05)
    ctx = make_context(tracker, q0, plan)
    tracker.ExecuteForcedEvents(ctx)
    q_meas = q0 + 0.01
    tracker.GetInputPort("measured_state").FixValue(ctx, np.concatenate([q_meas,
                                                                          np.ones(7)]))
    tracker.GetInputPort("stop").FixValue(ctx, [1.0])
    x, a = sample(tracker, ctx, 0.2)
    np.testing.assert_allclose(x, np.concatenate([q_meas, np.zeros(7)]))
    np.testing.assert_allclose(a, 0)
    assert tracker.get_memory(ctx).stopped
    # The stop clears but the plan is the old one: keep holding.
    tracker.GetInputPort("stop").FixValue(ctx, [0.0])
    tracker.GetInputPort("measured_state").FixValue(ctx, np.concatenate([q0, np.zeros(7)]))
    x, _ = sample(tracker, ctx, 0.3)
    np.testing.assert_allclose(x[:7], q_meas)
    # A new plan: tracking resumes from the held position.
    new = MentalPlan(rows[::-1], start_time=0.4, step_duration=0.05)
    tracker.GetInputPort("mental_plan").FixValue(ctx, AbstractValue.Make(new))
    ctx.SetTime(0.39)
    tracker.ExecuteForcedEvents(ctx)
    memory = tracker.get_memory(ctx)
    assert memory.hold_q is None and not memory.stopped
    x, _ = sample(tracker, ctx, 0.4)
    np.testing.assert_allclose(x[:7], q_meas, atol=1e-9)


def test_plan_taken_up_before_a_stop_runs_after_it_clears(setup):
    """A plan for the next segment, taken up before a late stop, runs once the stop clears."""
    _, _, ik, tracker = setup
    q0 = ik.q_nominal
    rows = np.column_stack([np.linspace(0, 0.3, 9), np.zeros(9)])
    current = MentalPlan(rows, start_time=0.0, step_duration=0.05)
    ctx = make_context(tracker, q0, current)
    tracker.ExecuteForcedEvents(ctx)
    nxt = MentalPlan(rows[::-1], start_time=0.4, step_duration=0.05)
    tracker.GetInputPort("mental_plan").FixValue(ctx, AbstractValue.Make(nxt))
    ctx.SetTime(0.36)
    tracker.ExecuteForcedEvents(ctx)          # the next plan is taken up (due at 0.4)
    assert tracker.get_memory(ctx).plan_key[0] == 0.4
    q_meas = q0 + 0.01
    tracker.GetInputPort("measured_state").FixValue(ctx, np.concatenate([q_meas, np.zeros(7)]))
    tracker.GetInputPort("stop").FixValue(ctx, [1.0])
    ctx.SetTime(0.38)                          # the stop comes 20 ms before the segment end
    tracker.ExecuteForcedEvents(ctx)
    assert tracker.get_memory(ctx).stopped
    tracker.GetInputPort("stop").FixValue(ctx, [0.0])   # the segment starts: stop reset
    ctx.SetTime(0.4)
    tracker.ExecuteForcedEvents(ctx)
    memory = tracker.get_memory(ctx)
    assert memory.hold_q is None and not memory.stopped  # held through it before the fix
    x, _ = sample(tracker, ctx, 0.4)
    np.testing.assert_allclose(x[:7], q_meas, atol=1e-9)  # resumes from the held position
    x, _ = sample(tracker, ctx, 0.6)
    assert np.linalg.norm(x[7:]) > 0.05                   # and moves


def reference_only(tracker, ctx, t):
    """Runs only the 200 Hz reference update at t (not the slower plan/latch event)."""
    ctx.SetTime(t)
    values = tracker.AllocateDiscreteVariables()
    tracker.CalcForcedDiscreteVariableUpdate(ctx, values)
    ctx.SetDiscreteState(values)
    return tracker.GetOutputPort("desired_state").Eval(ctx)


def test_first_sample_after_a_stop_fixes_the_hold_until_the_latch(setup):
    """The reference holds where the arm was when it first saw the stop, not wherever the
    coasting arm is at later samples; the slower event latches that same position, and
    the first sample without a stop forgets it."""
    _, _, ik, tracker = setup
    q0 = ik.q_nominal
    plan = MentalPlan(np.column_stack([np.linspace(0, 0.3, 9), np.zeros(9)]),
                      start_time=0.0, step_duration=0.05)
    ctx = make_context(tracker, q0, plan)
    tracker.ExecuteForcedEvents(ctx)
    measured = tracker.GetInputPort("measured_state")
    q_first, q_later = q0 + 0.01, q0 + 0.02
    measured.FixValue(ctx, np.concatenate([q_first, np.ones(7)]))
    tracker.GetInputPort("stop").FixValue(ctx, [1.0])
    np.testing.assert_allclose(reference_only(tracker, ctx, 0.101)[:7], q_first)
    measured.FixValue(ctx, np.concatenate([q_later, np.ones(7)]))  # the arm coasts on
    x = reference_only(tracker, ctx, 0.102)
    np.testing.assert_allclose(x, np.concatenate([q_first, np.zeros(7)]))
    ctx.SetTime(0.104)
    tracker.ExecuteForcedEvents(ctx)  # the slower event latches the same position
    np.testing.assert_allclose(tracker.get_memory(ctx).hold_q, q_first)
    tracker.GetInputPort("stop").FixValue(ctx, [0.0])
    reference_only(tracker, ctx, 0.105)
    # A later stop, seen first by the reference, holds the arm's new position.
    tracker.GetInputPort("stop").FixValue(ctx, [1.0])
    ctx2 = make_context(tracker, q0, plan)
    tracker.ExecuteForcedEvents(ctx2)
    ctx2.SetDiscreteState(ctx.get_discrete_state().Clone())
    tracker.GetInputPort("measured_state").FixValue(ctx2, np.concatenate([q_later, np.zeros(7)]))
    tracker.GetInputPort("stop").FixValue(ctx2, [1.0])
    np.testing.assert_allclose(reference_only(tracker, ctx2, 0.3)[:7], q_later)


def test_next_plan_runs_after_a_stop_latched_after_its_start(setup):
    """A stop seen just before a segment boundary but latched by the slower event just
    after it: the next segment's plan, taken up before the stop, has not run and must
    run once the stop clears (not be held through)."""
    _, _, ik, tracker = setup
    q0 = ik.q_nominal
    rows = np.column_stack([np.linspace(0, 0.3, 9), np.zeros(9)])
    ctx = make_context(tracker, q0, MentalPlan(rows, start_time=0.0, step_duration=0.05))
    tracker.ExecuteForcedEvents(ctx)
    nxt = MentalPlan(rows[::-1], start_time=0.4, step_duration=0.05)
    tracker.GetInputPort("mental_plan").FixValue(ctx, AbstractValue.Make(nxt))
    ctx.SetTime(0.36)
    tracker.ExecuteForcedEvents(ctx)  # the next plan is taken up (due at 0.4)
    tracker.GetInputPort("stop").FixValue(ctx, [1.0])
    reference_only(tracker, ctx, 0.395)  # the reference sees the stop before 0.4
    ctx.SetTime(0.4)
    tracker.ExecuteForcedEvents(ctx)  # the latch comes at the segment start
    assert tracker.get_memory(ctx).stopped and tracker.get_memory(ctx).plan_key is None
    tracker.GetInputPort("stop").FixValue(ctx, [0.0])
    ctx.SetTime(0.42)
    tracker.ExecuteForcedEvents(ctx)
    memory = tracker.get_memory(ctx)
    assert not memory.stopped and memory.hold_q is None
    assert memory.plan_key[0] == 0.4
