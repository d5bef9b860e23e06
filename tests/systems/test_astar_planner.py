"""AstarPlanner on a bare context, and the baseline's Diagram and a short closed-loop run."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from srnn_drake.builder import BuildOnlineLoop
from srnn_drake.core.astar import AstarParams, OccupancyGrid, initial_grid
from srnn_drake.core.timing import SegmentClock
from srnn_drake.backends.drake import run_drake
from srnn_drake.scenario import load_scenario
from srnn_drake.systems.astar_planner import AstarPlanner

VIA = np.array([[-0.6, -0.6], [0.6, -0.6]])
STEP, STEPS, LEAD = 0.05, 16, 0.04
CLOCK = SegmentClock(STEP, STEPS)


def make_context(tool=(-0.6, -0.6), via=1):
    planner = AstarPlanner(OccupancyGrid(AstarParams(), 0.03), VIA, CLOCK, lead=LEAD,
                           max_contacts=4)
    context = planner.CreateDefaultContext()
    planner.GetInputPort("tool_position").FixValue(context, list(tool))
    planner.GetInputPort("task").FixValue(context, [float(via), 0.0, 0.0, 0.0])
    planner.GetInputPort("stop_time").FixValue(context, [np.nan])
    planner.ExecuteInitializationEvents(context)
    return planner, context


def test_plans_from_the_tool_position_at_the_lead_before_each_segment():
    planner, context = make_context()
    first = planner.GetOutputPort("mental_plan").Eval(context)
    np.testing.assert_allclose(first.positions[0], [-0.6, -0.6])
    assert first.start_time == 0.0 and first.steps == STEPS
    # Straight at via point 1, at the configured speed.
    np.testing.assert_allclose(first.positions[:, 1], -0.6)
    np.testing.assert_allclose(np.diff(first.positions[:, 0]), AstarParams().speed)
    made = planner.GetOutputPort("planning_time").Eval(context)
    assert made[0] == 1 and made[1] > 0 and made[2] == 1
    context.SetTime(0.75)
    planner.ExecuteForcedEvents(context)  # segment 1 not due before 0.8 - lead
    assert planner.GetOutputPort("mental_plan").Eval(context).start_time == 0.0
    context.SetTime(0.76)
    planner.GetInputPort("tool_position").FixValue(context, [0.0, -0.6])
    planner.ExecuteForcedEvents(context)
    second = planner.GetOutputPort("mental_plan").Eval(context)
    assert second.start_time == pytest.approx(0.8)
    np.testing.assert_allclose(second.positions[0], [0.0, -0.6])


def test_a_safety_stop_is_marked_once_and_the_next_plan_goes_around():
    planner, context = make_context()
    assert not planner.GetOutputPort("occupancy").Eval(context).any()
    simulator = Simulator(planner, context)
    simulator.AdvanceTo(0.4)  # segment 0 (heading +x) is executing
    assert not planner.GetOutputPort("occupancy").Eval(context).any()
    # Stopped at (0.0, -0.6) at t = 0.4: marked by the plan step at 0.4, once.
    planner.GetInputPort("tool_position").FixValue(context, [0.0, -0.6])
    planner.GetInputPort("stop_time").FixValue(context, [0.4])
    simulator.AdvanceTo(0.405)
    depth = planner.GetOutputPort("occupancy").Eval(context)
    grid = planner.Grid(context)
    assert grid.contacts and len(grid.contacts) == 1
    np.testing.assert_allclose(grid.contacts[0], [0.03, -0.6], atol=1e-9)  # touched ahead
    blocked_centres = grid.centers[depth > 0]
    assert blocked_centres[:, 0].mean() > 0.05  # the disc lies beyond the contact (+x)
    planner.ExecuteForcedEvents(context)  # the same stop again: not marked twice
    assert len(planner.Grid(context).contacts) == 1
    np.testing.assert_array_equal(planner.GetOutputPort("occupancy").Eval(context), depth)
    # The next plan backs off, then detours instead of heading straight on.
    simulator.AdvanceTo(0.77)
    plan = planner.GetOutputPort("mental_plan").Eval(context)
    assert plan.positions[1, 0] < 0.0
    assert np.abs(plan.positions[:, 1] + 0.6).max() > 0.1
    assert planner.BlockedPlans(context) == 0


def test_astar_diagram_has_no_learner_and_runs_the_closed_loop():
    scenario = load_scenario(scenario_name="smoke", scenario_text="{method: astar}")
    loop = BuildOnlineLoop(scenario)
    assert loop.diagram.HasSubsystemNamed("astar_planner")
    assert not loop.diagram.HasSubsystemNamed("srnn_learner")
    connections = {(out_sys.get_name(), out_sys.get_output_port(out_index).get_name(),
                    in_sys.get_name(), in_sys.get_input_port(in_index).get_name())
                   for (in_sys, in_index), (out_sys, out_index)
                   in loop.diagram.connection_map().items()}
    assert ("astar_planner", "mental_plan", "station", "mental_plan") in connections
    assert ("station", "stop_time", "astar_planner", "stop_time") in connections
    # 4 s on the arm: from the last via point along the left edge, no obstacle there.
    scenario.simulation_duration = 4.0
    result = run_drake(scenario)
    s = result.summary
    assert s["method"] == "astar" and s["segments"] == 5 and s["collisions"] == 0
    assert s["via_points_reached"] >= 1
    assert result.weights is None and result.occupancy is not None
    for record in result.records:  # the tool tracked the A* plan within a few mm
        assert np.abs(record.plan[1:] - record.executed[1:]).max() < 0.03


def test_starts_from_a_saved_occupancy_grid(tmp_path):
    grid = OccupancyGrid(AstarParams(), 0.03)
    grid.mark_contact([0.0, -0.6], [1.0, 0.0])
    np.savez(tmp_path / "occupancy.npz", **grid.arrays())
    params = AstarParams(initial_occupancy=str(tmp_path / "occupancy.npz"))
    planner = AstarPlanner(initial_grid(params, 0.03), VIA, CLOCK, lead=LEAD,
                           max_contacts=4)
    context = planner.CreateDefaultContext()
    np.testing.assert_array_equal(planner.GetOutputPort("occupancy").Eval(context), grid.depth)
    assert len(planner.Grid(context).contacts) == 1 and planner.ContactsMarked(context) == 0


def test_clear_after_clears_the_marks_at_the_segment_end_of_a_long_stall():
    planner = AstarPlanner(OccupancyGrid(AstarParams(clear_after=2.0), 0.03), VIA, CLOCK,
                           lead=LEAD, max_contacts=4)
    context = planner.CreateDefaultContext()
    planner.GetInputPort("tool_position").FixValue(context, [0.0, -0.6])
    planner.GetInputPort("task").FixValue(context, [1.0, 0.0, 0.0, 0.0])  # never reached
    planner.GetInputPort("stop_time").FixValue(context, [0.3])
    planner.ExecuteInitializationEvents(context)
    simulator = Simulator(planner, context)
    simulator.AdvanceTo(2.39)  # stalled 1.6 s at the last segment end: marks kept
    assert planner.GetOutputPort("occupancy").Eval(context).any()
    simulator.AdvanceTo(2.41)  # the segment end at 2.4 s: stalled 2.4 >= 2 s
    assert not planner.GetOutputPort("occupancy").Eval(context).any()
    assert planner.ContactsMarked(context) == 1  # cleared cells, the contact still counted
