"""3-D scenarios on the Drake station (issue 25 item 4): tracking in (u, v, w), spheres and
boxes that stop the arm without contact, obstacles changed in a running 3-D station, and the
packaged 3-D layouts inside the box the arm reaches."""

from pathlib import Path

import numpy as np
import pytest
from pydrake.geometry import Role
from pydrake.systems.analysis import Simulator

from srnn_drake.backends.drake import run_drake
from srnn_drake.backends.live import with_spare_slots
from srnn_drake.builder import BuildOnlineLoop
from srnn_drake.core.geometry import Obstacle, surface_distance
from srnn_drake.core.timeline import Event
from srnn_drake.scenario import load_scenario
from srnn_drake.station.harness import BuildPlanDiagram, ReadLogs
from srnn_drake.station.obstacles import ObstacleSlots
from srnn_drake.station.reach import ReachTools, reach_map
from srnn_drake.systems.plan_source import plans_along

# The checkout's scenario file (an editable install may map the packaged one elsewhere).
SCENARIOS = str(Path(__file__).resolve().parents[2] / "diagrams" / "online_adaptation.yaml")
#: How far (normalized units) the measured tool may be from its plan in any coordinate at a
#: free segment's rows: 2 mm at 0.20 m per unit, the 2-D tracking test's 3 mm scaled down;
#: far below the via tolerance (0.1) and the learner's dissonance threshold.
TRACKING = 0.01


def scenario(name="e1_3d", text="{}", duration=24.0):
    s = load_scenario(filename=SCENARIOS, scenario_name=name, scenario_text=text)
    s.simulation_duration = duration
    return s


@pytest.fixture(scope="module")
def e1_3d():
    """A 24 s Drake run of e1_3d (30 segments; about 1.3 loops of the tilted square)."""
    return run_drake(scenario())


def test_the_tool_follows_3d_plans_in_all_three_coordinates(e1_3d):
    free = [r for r in e1_3d.records if r.stop_step is None]
    assert len(free) >= 20
    planned_w = np.concatenate([r.plan[1:, 2] for r in free])
    assert np.ptp(planned_w) > 0.5  # the plans really move along the depth axis
    for r in free:
        error = np.abs(r.executed[1:] - r.plan[1:])  # every row, each of u, v, w
        assert error.max() < TRACKING, (r.index, error.max(axis=0))
        assert abs(r.executed[-1, 2] - r.plan[-1, 2]) < TRACKING  # the segment's end
    tool = e1_3d.extra_logs["tool_position"]
    assert tool.shape[1] == 3 and np.ptp(tool[:, 2]) > 0.5


def test_via_points_at_both_depths_are_reached(e1_3d):
    via = np.asarray(e1_3d.scenario.via_points)
    reached = {r.active_via for r in e1_3d.records if r.reached_rows}
    assert {-0.3, 0.3} <= {via[i, 2] for i in reached}
    for r in e1_3d.records:
        for row in r.reached_rows:  # the tool was within the tolerance in 3-D there
            assert min(np.linalg.norm(via - r.executed[row], axis=1)) < \
                e1_3d.scenario.via_tolerance + TRACKING
    s = e1_3d.summary
    assert s["via_points_reached"] >= 4 and s["max_penetration_mm"] == 0.0


def _station_run(config, obstacles, path, until, change=None, change_at=0.4, steps=16):
    """The station on the scripted ``path`` in plans of ``steps`` rows; ``change`` applied at
    ``change_at``. The logs gain ``distance``: the safety stop's arm-obstacle distance (m) at
    every 5 ms check."""
    run = BuildPlanDiagram(config, obstacles, plans_along(path, steps=steps))
    simulator = Simulator(run.diagram)
    context = simulator.get_mutable_context()
    slots = ObstacleSlots(run.station, config)
    distance = run.station.GetOutputPort("obstacle_distance")
    station_context = run.station.GetMyContextFromRoot(context)
    distances = []
    change_check = int(round(change_at / 0.005))
    for k in range(1, int(round(until / 0.005)) + 1):
        simulator.AdvanceTo(k * 0.005)
        distances.append(distance.Eval(station_context)[0])
        if change is not None and k == change_check:
            slots.apply(context, change)
    logs = ReadLogs(run.loggers, context)
    logs["distance"] = np.array(distances)
    return run, context, logs


@pytest.mark.parametrize("obstacle, start, end", [
    # e1_3d's sphere, the tool running into it along v (its side) ...
    (Obstacle([0.6, 0.0, 0.3], 0.2), [0.6, -0.6, 0.3], [0.6, 0.4, 0.3]),
    # ... and along the depth axis (the tool's own axis: its tip first).
    (Obstacle([0.0, 0.0, 0.2], 0.2), [0.0, 0.0, -0.45], [0.0, 0.0, 0.45]),
    # crowd_corner_3d's box, into its -u face.
    (Obstacle([0.3, 0.6, 0.15], size=[0.26, 0.26, 0.26]), [-0.3, 0.6, 0.15], [0.6, 0.6, 0.15]),
], ids=["sphere side", "sphere along depth", "box face"])
def test_a_3d_obstacle_stops_the_tool_without_contact(obstacle, start, end):
    config = scenario().station_config()
    config.initial_position = list(start)
    # One plan (no segment restarts the latch), 0.45-0.9 units/s (9-18 cm/s).
    run, context, logs = _station_run(config, [obstacle], np.linspace(start, end, 41), 2.4, steps=40)
    stop = logs["stop"][:, 0]
    assert stop.max() == 1.0
    # The arm (the tool stick's side or its end) never touched the obstacle, and it
    # stopped within the margin (the stop, not a miss): SceneGraph's signed distances.
    distance = logs["distance"]
    assert 0.0 < distance.min() < config.safety.margin
    # The logged tip stayed outside, the tool's radius clear of the surface along v (its
    # side) or its end's face clear along w.
    tip = config.workspace.to_metres(surface_distance(logs["tool_position"], obstacle))
    assert tip.min() > 0.0
    station_context = run.station.GetMyContextFromRoot(context)
    point = run.station.GetOutputPort("contact_point").Eval(station_context)
    assert point.shape == (3,)
    assert abs(surface_distance(point, obstacle)) < 1e-6  # on the obstacle's surface


def test_a_sphere_moved_while_running_is_hit_at_its_new_place_in_3d():
    """The timeline's move in 3-D: the same (u, v) but another depth lets the tool pass.

    The old place lies beyond the path (farther from the robot, larger w): one nearer
    than the path would stop the arm behind the tip (the wrist passes through it)."""
    config = scenario().station_config()
    start, end = [-0.6, 0.0, -0.3], [0.6, 0.0, -0.3]
    config.initial_position = start
    old, new = Obstacle([0.3, 0.0, 0.3], 0.15), Obstacle([0.3, 0.0, -0.3], 0.15)
    path = np.linspace(start, end, 61)
    _, _, passed = _station_run(config, [old, None], path, 3.2)
    assert passed["stop"].max() == 0.0  # the old place is off the path (another depth)
    _, _, logs = _station_run(config, [old, None], path, 3.2, change=[None, new])
    stopped = logs["stop"][:, 0] > 0.5
    u_stop = logs["tool_position"][np.argmax(stopped), 0]
    assert stopped.any() and 0.3 - 0.15 - 0.1 < u_stop < 0.3 - 0.15, u_stop


def test_obstacle_changes_keep_the_obstacles_out_of_contact_with_each_other():
    """Three parked spheres share one place; after a change (``ChangeShape`` drops the
    changed geometries' collision filters in Drake 1.51) they still do not touch each
    other, the arm still touches them, and a run with a move does not abort."""
    base = load_scenario(scenario_name="e1_3d")
    loop = BuildOnlineLoop(with_spare_slots(base, 3))
    scene_graph = loop.station.GetSubsystemByName("scene_graph")
    context = loop.diagram.CreateDefaultContext()
    slots = ObstacleSlots(loop.station, base.station_config())
    scene_context = scene_graph.GetMyContextFromRoot(context)
    moved = Obstacle([0.2, 0.0, 0.0], 0.2)
    slots.apply(context, [moved, None, None, None])
    query = scene_graph.get_query_output_port().Eval(scene_context)
    inspector = query.inspector()
    obstacles = [ids[0] for ids in slots._ids]
    assert all(inspector.CollisionFiltered(a, b) for a in obstacles for b in obstacles if a != b)
    assert query.ComputePointPairPenetration() == []  # the parked three share a place
    arm = [g for g in inspector.GetAllGeometryIds(Role.kProximity)
           if inspector.GetName(g).startswith("lwr4plus::")]
    assert arm and not any(inspector.CollisionFiltered(a, obstacles[0]) for a in arm)
    scenario = with_spare_slots(base, 3)
    scenario.simulation_duration = 2.4
    scenario.events.append(Event(time=0.8, move_obstacle=0, center=[0.2, 0.0, 0.0]))
    assert run_drake(scenario).summary["sim_time_s"] == pytest.approx(2.4)


@pytest.mark.parametrize("name", ["e1_3d", "e2_3d", "crowd_corner_3d"])
def test_packaged_3d_via_points_and_obstacles_lie_in_the_reachable_box(name):
    """Every via point is reachable with margin (reach.py's rules, the scenario's own
    station); every obstacle lies inside the box, and so does every point where the stop
    can hold the tool at it (its surface grown by the stop distance, 26 directions),
    which is reachable with margin wherever it lies in the box."""
    s = scenario(name)
    config = s.station_config()
    half = np.array([1.0, 1.0, 0.5 * s.depth])
    points = [np.asarray(v, float) for v in s.via_points]
    directions = np.array([[a, b, c] for a in (-1, 0, 1) for b in (-1, 0, 1)
                           for c in (-1, 0, 1) if (a, b, c) != (0, 0, 0)], float)
    for o in s.obstacles:
        center = np.asarray(o.center, float)
        extent = 0.5 * np.asarray(o.size) if o.is_box else np.full(3, o.radius)
        assert np.all(np.abs(center) + extent <= half + 1e-9), o
        reach = extent + s.stop_distance
        shell = center + directions * reach  # on or beyond the grown surface
        points += [p for p in shell if np.all(np.abs(p) <= half)]
    points = np.array(points)
    tools = ReachTools(config)
    # One map per point: its depth w is the map's offset along the normal.
    ok = np.array([reach_map(np.array([p[2]]), plane=p[None, :2], tools=tools).reachable[0, 0]
                   for p in points])
    assert ok.all(), points[~ok]
