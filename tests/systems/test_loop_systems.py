"""Port tests of the closed-loop systems on bare contexts, and the loop Diagram."""

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (ConstantValueSource, ConstantVectorSource,
                                        TrajectorySource)
from pydrake.trajectories import PiecewisePolynomial

from srnn_drake.builder import BuildOnlineLoop
from srnn_drake.core.params import LearnerParams, NetworkParams, PlannerParams
from srnn_drake.core.plan import MentalPlan
from srnn_drake.core.srnn import Srnn
from srnn_drake.core.timing import SegmentClock
from srnn_drake.scenario import load_scenario
from srnn_drake.systems.segment_scheduler import SegmentScheduler
from srnn_drake.systems.srnn_learner import SrnnLearner
from srnn_drake.core.plan import plan_from_vector, plan_to_vector
from srnn_drake.systems.srnn_planner import SrnnPlanner
from srnn_drake.systems.via_point_task import ViaPointTask

VIA = np.array([[-0.6, -0.6], [0.6, -0.6]])
CLOCK = SegmentClock(step_duration=0.05, steps=16)


def make_srnn(**learner):
    return Srnn(NetworkParams(), PlannerParams(), LearnerParams(**learner), VIA,
                np.random.default_rng(0))


def test_via_point_task_switches_when_reached():
    task = ViaPointTask(VIA, tolerance=0.1, clock=CLOCK)
    context = task.CreateDefaultContext()
    task.GetInputPort("tool_position").FixValue(context, [0.0, 0.0])
    task.ExecuteForcedEvents(context)
    np.testing.assert_array_equal(task.GetOutputPort("task").Eval(context), [0, 0, 0, 0])
    task.GetInputPort("tool_position").FixValue(context, [-0.62, -0.58])
    task.ExecuteForcedEvents(context)
    np.testing.assert_array_equal(task.GetOutputPort("task").Eval(context), [1, 1, 0, 0])
    np.testing.assert_array_equal(task.GetOutputPort("active_via_point").Eval(context), VIA[1])


def test_via_point_task_skips_after_the_timeout():
    task = ViaPointTask(VIA, tolerance=0.1, clock=CLOCK, timeout=2.0)
    context = task.CreateDefaultContext()
    task.GetInputPort("tool_position").FixValue(context, [0.0, 0.0])
    context.SetTime(1.95)
    task.ExecuteForcedEvents(context)
    assert task.GetOutputPort("task").Eval(context)[0] == 0
    context.SetTime(2.0)
    task.ExecuteForcedEvents(context)
    np.testing.assert_array_equal(task.GetOutputPort("task").Eval(context), [1, 0, 2.0, 1])


def test_scheduler_counts_segments_and_records_planning_times_at_segment_starts():
    scheduler = SegmentScheduler(CLOCK, lead=0.04)
    context = scheduler.CreateDefaultContext()
    scheduler.GetInputPort("planning_time").FixValue(context, [1.0, 0.002, 0.0])
    scheduler.ExecuteForcedEvents(context)
    np.testing.assert_allclose(scheduler.GetOutputPort("lead").Eval(context), [1, 0.04, 0.002])
    scheduler.GetInputPort("planning_time").FixValue(context, [2.0, 0.004, 0.0])
    context.SetTime(0.8)
    scheduler.ExecuteForcedEvents(context)
    assert scheduler.GetOutputPort("segment_index").Eval(context)[0] == 1
    plans, lead, needed = scheduler.GetOutputPort("lead").Eval(context)
    # mean + 3 std of 2 and 4 ms; the lead in use stays the fixed one
    assert (plans, lead) == (2, 0.04) and needed == pytest.approx(0.003 + 3 * np.sqrt(2e-6))
    scheduler.ExecuteForcedEvents(context)  # the same plan again: nothing recorded
    assert scheduler.GetOutputPort("lead").Eval(context)[0] == 2


def test_planner_plans_each_segment_once_at_the_lead_before_it_starts():
    srnn = make_srnn()
    planner = SrnnPlanner(srnn, np.random.SeedSequence(3), CLOCK, lead=0.04)
    context = planner.CreateDefaultContext()
    planner.GetInputPort("tool_position").FixValue(context, [-0.6, -0.6])
    planner.GetInputPort("task").FixValue(context, [1.0, 0.0, 0.0, 0.0])
    planner.GetInputPort("weights").FixValue(context, AbstractValue.Make(srnn.initial_weights()))
    planner.ExecuteInitializationEvents(context)
    first = planner.GetOutputPort("mental_plan").Eval(context)
    np.testing.assert_allclose(first.positions[0], [-0.6, -0.6])
    assert first.start_time == 0.0 and first.steps == 16
    assert first.positions[-1, 0] > -0.6  # heads for via point 1 at (0.6, -0.6)
    made = planner.GetOutputPort("planning_time").Eval(context)
    assert made[0] == 1 and made[1] > 0 and made[2] == 1
    context.SetTime(0.75)  # before 0.8 - lead: segment 1 is not due yet
    planner.ExecuteForcedEvents(context)
    assert planner.GetOutputPort("mental_plan").Eval(context).start_time == 0.0
    planner.GetInputPort("tool_position").FixValue(context, [-0.5, -0.6])
    context.SetTime(0.76)
    planner.ExecuteForcedEvents(context)
    second = planner.GetOutputPort("mental_plan").Eval(context)
    assert second.start_time == pytest.approx(0.8)
    np.testing.assert_allclose(second.positions[0], [-0.5, -0.6])
    planner.ExecuteForcedEvents(context)  # made already: a repeat plans nothing
    assert planner.GetOutputPort("planning_time").Eval(context)[0] == 2


def test_planning_event_fires_once_per_segment_at_the_lead():
    planner = SrnnPlanner(make_srnn(), np.random.SeedSequence(3), CLOCK, lead=0.04)
    timing = planner.GetUniquePeriodicDiscreteUpdateAttribute()  # no 10 ms poll any more
    assert (timing.period_sec(), timing.offset_sec()) == pytest.approx((0.8, 0.76))


def test_plan_vector_round_trip():
    plan = MentalPlan(np.arange(10.0).reshape(5, 2), 1.6, 0.05)
    back = plan_from_vector(plan_to_vector(plan))
    np.testing.assert_array_equal(back.positions, plan.positions)
    assert (back.start_time, back.step_duration) == (1.6, 0.05)


def run_learner(executed_offset, stop_time=np.nan):
    """A learner fed a fixed plan and a tool that follows it with an offset."""
    srnn = make_srnn()
    plan = MentalPlan(np.column_stack([np.linspace(-0.5, 0.1, 17), np.zeros(17)]), 0.0, 0.05)
    builder = DiagramBuilder()
    learner = builder.AddSystem(SrnnLearner(srnn, srnn.initial_weights(),
                                            np.random.SeedSequence(0), CLOCK))
    plan_source = builder.AddSystem(ConstantValueSource(AbstractValue.Make(plan)))
    tool = builder.AddSystem(ConstantVectorSource([0.1 + executed_offset, 0.0]))
    stop = builder.AddSystem(ConstantVectorSource([stop_time]))
    builder.Connect(plan_source.get_output_port(), learner.GetInputPort("mental_plan"))
    builder.Connect(tool.get_output_port(), learner.GetInputPort("tool_position"))
    builder.Connect(stop.get_output_port(), learner.GetInputPort("stop_time"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(0.801)
    context = learner.GetMyContextFromRoot(simulator.get_context())
    return (learner.GetOutputPort("experience").Eval(context),
            learner.GetOutputPort("weights").Eval(context), srnn.initial_weights())


def test_learner_samples_each_step_and_learns_from_the_stop():
    experience, weights, initial = run_learner(0.0, stop_time=0.21)
    assert experience.segment == 0
    # The tool sat at (0.1, 0) all along: every row is that position.
    np.testing.assert_allclose(experience.executed, np.tile([0.1, 0.0], (17, 1)))
    assert experience.stop_step == 5  # first row at or after 0.21 s
    assert experience.alpha.max() > 0
    assert np.any(weights != initial)


def test_learner_dissonance_only_where_plan_and_tool_diverge():
    experience, _, _ = run_learner(0.0)
    mismatch = np.linalg.norm(experience.plan[1:] - experience.executed[1:], axis=1)
    assert mismatch.min() < 0.03 < mismatch.max()
    np.testing.assert_array_equal(experience.alpha > 0, mismatch >= 0.03)
    assert experience.stop_step is None


def test_online_loop_diagram_structure():
    scenario = load_scenario(scenario_name="smoke")
    loop = BuildOnlineLoop(scenario)
    for name in ("station", "via_point_task", "segment_scheduler", "srnn_planner",
                 "srnn_learner"):
        assert loop.diagram.HasSubsystemNamed(name), name
    connections = {(out_sys.get_name(), out_sys.get_output_port(out_index).get_name(),
                    in_sys.get_name(), in_sys.get_input_port(in_index).get_name())
                   for (in_sys, in_index), (out_sys, out_index)
                   in loop.diagram.connection_map().items()}
    assert ("srnn_planner", "mental_plan", "station", "mental_plan") in connections
    assert ("srnn_learner", "weights", "srnn_planner", "weights") in connections
    assert ("segment_scheduler", "segment_index", "station", "reset") in connections
    assert ("station", "stop_time", "srnn_learner", "stop_time") in connections


def test_learner_rows_are_the_tool_at_each_plan_step_of_every_segment():
    # The tool moves with time (x = t / 10), so every row shows when it was sampled.
    srnn = make_srnn()
    builder = DiagramBuilder()
    learner = builder.AddSystem(SrnnLearner(srnn, srnn.initial_weights(),
                                            np.random.SeedSequence(0), CLOCK))
    plan = MentalPlan(np.zeros((17, 2)), 0.0, 0.05)
    plan_source = builder.AddSystem(ConstantValueSource(AbstractValue.Make(plan)))
    ramp = builder.AddSystem(TrajectorySource(PiecewisePolynomial.FirstOrderHold(
        [0.0, 100.0], np.array([[0.0, 10.0], [0.0, 0.0]]))))
    stop = builder.AddSystem(ConstantVectorSource([np.nan]))
    builder.Connect(plan_source.get_output_port(), learner.GetInputPort("mental_plan"))
    builder.Connect(ramp.get_output_port(), learner.GetInputPort("tool_position"))
    builder.Connect(stop.get_output_port(), learner.GetInputPort("stop_time"))
    simulator = Simulator(builder.Build())
    context = learner.GetMyContextFromRoot(simulator.get_context())
    for segment in range(15):  # 0.8 + 12 * 0.8 > 16 * 13 * 0.05: segment 12 ends late
        simulator.AdvanceTo(CLOCK.segment_start(segment + 1) + 0.01)
        experience = learner.GetOutputPort("experience").Eval(context)
        assert experience.segment == segment
        times = CLOCK.segment_start(segment) + 0.05 * np.arange(17)
        np.testing.assert_allclose(experience.executed[:, 0], times / 10, atol=1e-12,
                                   err_msg=f"segment {segment}")


def test_learner_forgets_toward_the_prior_while_the_task_stalls_and_spares_the_stops():
    """Drake-side lifelong forgetting: 0.08 per segment once no via point for 10 s."""
    srnn = Srnn(NetworkParams(weight_storage="dense"), PlannerParams(),
                LearnerParams(preset="lifelong"), VIA, np.random.default_rng(0))
    prior = srnn.initial_weights()
    grid = srnn.grid
    far = int(np.argmin(np.linalg.norm(grid.positions - [0.8, 0.8], axis=1)))
    near = int(np.argmin(np.linalg.norm(grid.positions - [-0.8, -0.8], axis=1)))
    learned = prior.copy()
    learned[:, [far, near]] -= 1.0  # inhibition learned earlier
    builder = DiagramBuilder()
    learner = builder.AddSystem(SrnnLearner(
        srnn, learned, np.random.SeedSequence(0), CLOCK,
        stops=grid.positions[[near]]))  # a stop the saved model experienced
    plan = MentalPlan(np.tile([0.1, 0.0], (17, 1)), 0.0, 0.05)  # the tool follows it
    for port, value in (("mental_plan", None), ("tool_position", [0.1, 0.0]),
                        ("stop_time", [np.nan]), ("task", [0.0, 0.0, 0.0, 0.0])):
        source = builder.AddSystem(ConstantValueSource(AbstractValue.Make(plan))
                                   if value is None else ConstantVectorSource(value))
        builder.Connect(source.get_output_port(), learner.GetInputPort(port))
    simulator = Simulator(builder.Build())
    context = learner.GetMyContextFromRoot(simulator.get_context())
    simulator.AdvanceTo(9.61)  # segments ending by 9.6 s: stalled < 10 s, nothing forgotten
    np.testing.assert_array_equal(learner.GetOutputPort("weights").Eval(context), learned)
    simulator.AdvanceTo(12.01)  # the segments ending at 10.4, 11.2 and 12.0 s forget
    weights = learner.GetOutputPort("weights").Eval(context)
    np.testing.assert_allclose(weights[:, far] - prior[:, far], -(0.92 ** 3), rtol=1e-12)
    np.testing.assert_array_equal(weights[:, near], learned[:, near])  # spared
    assert learner.GetOutputPort("experience").Eval(context).alpha.max() == 0.0
    np.testing.assert_allclose(learner.Stops(context), grid.positions[[near]])


def test_a_stopped_segment_is_learned_before_the_next_plan_with_learn_before():
    """``learn_before`` (learner.learn_stopped: before_plan): the segment stopped at 0.21 s
    is learned 41 ms before its end, so the planner's next plan (40 ms before it) sees the
    change; the weights after the end are those of learning it at its end (the tool held)."""
    srnn = Srnn(NetworkParams(weight_storage="dense"), PlannerParams(), LearnerParams(),
                VIA, np.random.default_rng(0))
    learners = {}
    for name, before in (("at_end", None), ("before_plan", 0.04)):
        builder = DiagramBuilder()
        learner = builder.AddSystem(SrnnLearner(srnn, srnn.initial_weights(),
                                                np.random.SeedSequence(0), CLOCK,
                                                learn_before=before))
        plan = MentalPlan(np.column_stack([np.linspace(-0.5, 0.1, 17), np.zeros(17)]),
                          0.0, 0.05)
        for port, value in (("mental_plan", None), ("tool_position", [0.1, 0.0]),
                            ("stop_time", [0.21]), ("task", [0.0, 0.0, 0.0, 0.0])):
            source = builder.AddSystem(ConstantValueSource(AbstractValue.Make(plan))
                                       if value is None else ConstantVectorSource(value))
            builder.Connect(source.get_output_port(), learner.GetInputPort(port))
        simulator = Simulator(builder.Build())
        learners[name] = (learner, simulator, learner.GetMyContextFromRoot(simulator.get_context()))
    prior = srnn.initial_weights()
    for name, (learner, simulator, context) in learners.items():
        simulator.AdvanceTo(0.7605)  # after the early event (0.759 s), before the plan
        changed = not np.array_equal(learner.GetOutputPort("weights").Eval(context), prior)
        assert changed == (name == "before_plan")
        if changed:
            assert learner.GetOutputPort("experience").Eval(context).segment == 0
        simulator.AdvanceTo(0.801)
    weights = {name: learner.GetOutputPort("weights").Eval(context)
               for name, (learner, _, context) in learners.items()}
    assert not np.array_equal(weights["at_end"], prior)
    np.testing.assert_allclose(weights["before_plan"], weights["at_end"], atol=1e-12)


def _tracking_learner(tracking_time: float, clock: str = "reach"):
    """A learner with ``reopen_tracking``: a tool held at (0.1, 0) against a plan away from
    it, one stop at 0.21 s (a tracking stop when ``tracking_time`` equals it), no via point
    ever reached; ``clock``: ``learner.tracking_reopen_clock``."""
    srnn = Srnn(NetworkParams(weight_storage="dense"), PlannerParams(),
                LearnerParams(tracking_reopen_clock=clock), VIA, np.random.default_rng(0))
    builder = DiagramBuilder()
    learner = builder.AddSystem(SrnnLearner(srnn, srnn.initial_weights(),
                                            np.random.SeedSequence(0), CLOCK,
                                            tracking_stops=True, reopen_tracking=True))
    plan = MentalPlan(np.column_stack([np.linspace(-0.5, 0.1, 17), np.zeros(17)]), 0.0, 0.05)
    for port, value in (("mental_plan", None), ("tool_position", [0.1, 0.0]),
                        ("stop_time", [0.21]), ("task", [0.0, 0.0, 0.0, 0.0]),
                        ("tracking_stop_time", [tracking_time])):
        source = builder.AddSystem(ConstantValueSource(AbstractValue.Make(plan))
                                   if value is None else ConstantVectorSource(value))
        builder.Connect(source.get_output_port(), learner.GetInputPort(port))
    simulator = Simulator(builder.Build())
    return learner, simulator, learner.GetMyContextFromRoot(simulator.get_context()), srnn


def test_learner_keeps_what_a_tracking_stop_taught_apart_and_undoes_it_while_stalled():
    learner, simulator, context, srnn = _tracking_learner(0.21)
    simulator.AdvanceTo(0.801)  # segment 0 ends in the tracking stop
    taught = learner.GetOutputPort("weights").Eval(context) - srnn.initial_weights()
    evidence = learner.TrackingEvidence(context)
    assert evidence.nnz > 0
    np.testing.assert_allclose(evidence.dense(), taught, atol=1e-12)
    simulator.AdvanceTo(9.61)  # later segments have no stop; stalled < 10 s: kept whole
    np.testing.assert_allclose(learner.TrackingEvidence(context).dense(), taught, atol=1e-12)
    simulator.AdvanceTo(16.01)  # segments ending at 10.4 ... 16.0 s undo 0.08 x dissonance
    left = np.prod([1 - 0.08 * (0.8 * k / 10.0 - 1.0) for k in range(13, 21)])
    expected = left * taught
    # Around the active via point (-0.6, -0.6) the outcome restoration relaxes the weights
    # by as much again, and the evidence with them.
    goal = np.linalg.norm(srnn.grid.positions - VIA[0], axis=1) <= 0.7 * srnn.grid.spacing
    assert np.any(taught[:, goal])
    expected[:, goal] *= left
    np.testing.assert_allclose(learner.TrackingEvidence(context).dense(), expected,
                               atol=1e-12)
    contact, simulator, context, _ = _tracking_learner(np.nan)  # a contact stop
    simulator.AdvanceTo(16.01)
    assert contact.TrackingEvidence(context).nnz == 0


def test_the_tracking_stop_clock_counts_the_stall_from_the_last_tracking_stop():
    learner, simulator, context, srnn = _tracking_learner(0.21, clock="tracking_stop")
    simulator.AdvanceTo(0.801)
    taught = learner.GetOutputPort("weights").Eval(context) - srnn.initial_weights()
    simulator.AdvanceTo(16.01)
    # The reopening's stall starts at the tracking stop (0.21 s), not at t = 0; the
    # restoration around the via point still counts from t = 0.
    quiet = np.prod([1 - 0.08 * ((0.8 * k - 0.21) / 10.0 - 1.0) for k in range(13, 21)])
    stalled = np.prod([1 - 0.08 * (0.8 * k / 10.0 - 1.0) for k in range(13, 21)])
    expected = quiet * taught
    goal = np.linalg.norm(srnn.grid.positions - VIA[0], axis=1) <= 0.7 * srnn.grid.spacing
    expected[:, goal] *= stalled
    np.testing.assert_allclose(learner.TrackingEvidence(context).dense(), expected,
                               atol=1e-12)
    assert quiet > stalled  # less is undone than with the reach clock


def test_tracking_reopen_acts_only_with_a_tracking_stop():
    """Without joint faults the station has no TrackingStop, and the learner is the
    default's whatever ``learner.tracking_reopen`` says; with them it reads the stop."""
    text = "{learner: {tracking_reopen: true}}"
    plain = BuildOnlineLoop(load_scenario(scenario_name="smoke", scenario_text=text))
    assert not plain.learner.HasInputPort("tracking_stop_time")
    faulty = BuildOnlineLoop(load_scenario(scenario_name="e4_limit", scenario_text=text))
    connections = {(out_sys.get_name(), out_sys.get_output_port(out_index).get_name(),
                    in_sys.get_name(), in_sys.get_input_port(in_index).get_name())
                   for (in_sys, in_index), (out_sys, out_index)
                   in faulty.diagram.connection_map().items()}
    assert ("station", "tracking_stop_time", "srnn_learner",
            "tracking_stop_time") in connections
