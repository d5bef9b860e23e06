"""ContactSafetyStop: on a bare diagram (plant + SceneGraph, no simulation)."""

import numpy as np
import pytest
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder

from srnn_drake.core.geometry import Obstacle
from srnn_drake.station.station import (AddLwr, AddScene, FilterWristCollisions, MakeIk,
                                StationConfig, TOOL_BODY)
from srnn_drake.systems.contact_safety_stop import ContactSafetyStop

OBSTACLE = Obstacle(center=[0.3, 0.0], radius=0.2)  # left edge at x = 0.1


def build_rig(watch_tool: bool, max_tool_speed: float = 0.0):
    """Plant + SceneGraph + a ContactSafetyStop on the board and OBSTACLE."""
    config = StationConfig()
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=0.001)
    arm = AddLwr(plant, config)
    board, obstacles = AddScene(plant, config, [OBSTACLE])
    plant.Finalize()
    FilterWristCollisions(plant, scene_graph, arm)
    watched = (plant.GetCollisionGeometriesForBody(plant.GetBodyByName(TOOL_BODY))
               if watch_tool else None)
    stop = builder.AddSystem(ContactSafetyStop(
        [board] + obstacles, watched_ids=watched, margin=0.01,
        max_tool_speed=max_tool_speed, workspace=config.workspace))
    builder.Connect(scene_graph.get_query_output_port(), stop.GetInputPort("query_object"))
    builder.ExportInput(stop.GetInputPort("reset"), "reset")
    return config, builder.Build(), plant, stop, MakeIk(config)


@pytest.fixture(scope="module", params=[True, False], ids=["tool_pairs", "all_pairs"])
def rig(request):
    return build_rig(request.param)


def place_tool(rig, x_normalized, context):
    config, diagram, plant, _, ik = rig
    q = ik.solve(config.workspace.to_world([x_normalized, 0.0]), ik.q_nominal).q
    plant.SetPositions(plant.GetMyMutableContextFromRoot(context), q)


def check(rig, context, t):
    _, diagram, _, stop, _ = rig
    context.SetTime(t)
    stop_ctx = stop.GetMyMutableContextFromRoot(context)
    stop.ExecuteForcedEvents(stop_ctx)
    return (stop.GetOutputPort("stop").Eval(stop_ctx)[0],
            stop.GetOutputPort("distance").Eval(stop_ctx)[0], stop_ctx)


def edge_gap(config, x):
    """Metres between the tool surface and the obstacle at tool x (normalized)."""
    return config.workspace.to_metres(0.1 - x) - config.tool_radius


def test_free_space_does_not_stop(rig):
    config, diagram, _, _, _ = rig
    ctx = diagram.CreateDefaultContext()
    diagram.GetInputPort("reset").FixValue(ctx, [0.0])
    for t, x in enumerate([-0.8, -0.4, 0.0, 0.02]):  # last: 14 mm gap
        place_tool(rig, x, ctx)
        stopped, distance, _ = check(rig, ctx, 0.01 * t)
        assert stopped == 0.0
        assert distance >= 0.01


def test_latches_within_margin_and_holds_until_reset(rig):
    config, diagram, _, stop, _ = rig
    ctx = diagram.CreateDefaultContext()
    diagram.GetInputPort("reset").FixValue(ctx, [0.0])
    x = 0.1 - config.workspace.to_units(config.tool_radius + 0.006)  # 6 mm gap
    assert edge_gap(config, x) == pytest.approx(0.006)
    place_tool(rig, -0.5, ctx)
    assert check(rig, ctx, 0.0)[0] == 0.0
    place_tool(rig, x, ctx)
    stopped, distance, stop_ctx = check(rig, ctx, 0.5)
    assert stopped == 1.0
    assert distance == pytest.approx(0.006, abs=5e-4)
    assert stop.GetOutputPort("stop_time").Eval(stop_ctx)[0] == 0.5
    point = stop.GetOutputPort("contact_point").Eval(stop_ctx)
    np.testing.assert_allclose(point, [0.1, 0.0], atol=1e-3)  # obstacle edge
    # Moving away does not clear the latch ...
    place_tool(rig, -0.5, ctx)
    assert check(rig, ctx, 0.6)[0] == 1.0
    assert stop.GetOutputPort("stop_time").Eval(stop_ctx)[0] == 0.5
    # ... a reset (new segment) does.
    diagram.GetInputPort("reset").FixValue(ctx, [1.0])
    assert check(rig, ctx, 0.7)[0] == 0.0
    assert np.isnan(stop.GetOutputPort("stop_time").Eval(stop_ctx)[0])


def test_reset_inside_margin_lets_the_arm_leave_but_not_approach(rig):
    config, diagram, _, _, _ = rig
    ctx = diagram.CreateDefaultContext()
    diagram.GetInputPort("reset").FixValue(ctx, [0.0])
    near = 0.1 - config.workspace.to_units(config.tool_radius + 0.006)
    nearer = 0.1 - config.workspace.to_units(config.tool_radius + 0.003)
    place_tool(rig, -0.5, ctx)
    assert check(rig, ctx, 0.0)[0] == 0.0
    place_tool(rig, near, ctx)
    assert check(rig, ctx, 0.05)[0] == 1.0
    diagram.GetInputPort("reset").FixValue(ctx, [1.0])
    assert check(rig, ctx, 0.1)[0] == 0.0  # still 6 mm away: re-armed lower
    place_tool(rig, near - 0.02, ctx)  # moving away
    assert check(rig, ctx, 0.2)[0] == 0.0
    place_tool(rig, nearer, ctx)  # approaching further than at the reset
    assert check(rig, ctx, 0.3)[0] == 1.0


@pytest.fixture(scope="module")
def skipping_rig():
    """The tool-pair rig with checks that skip at a 1 m/s speed bound."""
    return build_rig(True, max_tool_speed=1.0)


def test_checks_skip_while_the_tool_cannot_reach_the_margin(skipping_rig):
    """A far tool lets the next checks skip for (gap - query distance) / speed; a
    tool that moved faster than the bound is caught at the next full check, counted,
    and from then on every check queries."""
    _, diagram, _, stop, _ = skipping_rig
    ctx = diagram.CreateDefaultContext()
    diagram.GetInputPort("reset").FixValue(ctx, [0.0])
    place_tool(skipping_rig, -0.5, ctx)
    stopped, _, stop_ctx = check(skipping_rig, ctx, 0.0)
    assert stopped == 0.0
    skip_until, nearest, _ = stop_ctx.get_discrete_state(stop._internal).value()[3:]
    # The nearest pair is the board or the obstacle, some centimetres away.
    assert 0.02 < nearest < 0.3
    assert skip_until == pytest.approx(nearest - 0.012, abs=1e-12)  # 1 m/s
    place_tool(skipping_rig, 0.0, ctx)  # teleported next to the obstacle: too fast
    assert check(skipping_rig, ctx, 0.5 * skip_until)[0] == 0.0  # skipped
    assert stop.GetOutputPort("speed_violations").Eval(stop_ctx)[0] == 0
    x_near = 0.1 - StationConfig().workspace.to_units(StationConfig().tool_radius + 0.006)
    place_tool(skipping_rig, x_near, ctx)
    assert check(skipping_rig, ctx, skip_until)[0] == 1.0  # the full check latches
    assert stop.GetOutputPort("speed_violations").Eval(stop_ctx)[0] == 1
    # After a violation no check skips, however far the tool is.
    diagram.GetInputPort("reset").FixValue(ctx, [1.0])
    place_tool(skipping_rig, -0.5, ctx)
    assert check(skipping_rig, ctx, 1.0)[0] == 0.0
    place_tool(skipping_rig, x_near, ctx)
    assert check(skipping_rig, ctx, 1.005)[0] == 1.0


def test_reset_skipping_makes_the_next_check_a_full_one(skipping_rig):
    config, diagram, _, stop, _ = skipping_rig
    ctx = diagram.CreateDefaultContext()
    diagram.GetInputPort("reset").FixValue(ctx, [0.0])
    place_tool(skipping_rig, -0.5, ctx)
    _, _, stop_ctx = check(skipping_rig, ctx, 0.0)
    place_tool(skipping_rig, 0.1 - config.workspace.to_units(config.tool_radius + 0.006), ctx)
    stop.ResetSkipping(stop_ctx)  # e.g. an obstacle was moved next to the tool
    assert check(skipping_rig, ctx, 0.005)[0] == 1.0
    assert stop.GetOutputPort("speed_violations").Eval(stop_ctx)[0] == 0
