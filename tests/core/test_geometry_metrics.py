import numpy as np
import pytest

from srnn_drake.core.geometry import Obstacle, first_entry, inside_any
from srnn_drake.core.metrics import SegmentRecord, pass_side, planned_hits, summarize

OBSTACLE = Obstacle(center=[0.0, 0.0], radius=0.2)


def test_first_entry():
    c = np.zeros(2)
    assert first_entry(np.array([-1.0, 0]), np.array([1.0, 0]), c, 0.5) == pytest.approx(0.25)
    assert first_entry(np.array([-1.0, 1]), np.array([1.0, 1]), c, 0.5) is None
    # On the boundary: moving out or along is free, moving in stops at once.
    assert first_entry(np.array([-0.5, 0]), np.array([-1.0, 0]), c, 0.5) is None
    assert first_entry(np.array([-0.5, 0]), np.array([0.0, 0]), c, 0.5) == 0.0


def test_planned_hit_includes_tool_radius():
    plan = np.array([[-0.5, 0.22], [0.5, 0.22]])
    assert not planned_hits(plan, [OBSTACLE], 0.0)
    dense = np.column_stack([np.linspace(-0.5, 0.5, 51), np.full(51, 0.22)])
    assert planned_hits(dense, [OBSTACLE], 0.03)
    assert not inside_any(dense, [], 1.0).any()


def test_pass_side():
    a, b = np.array([-1.0, 0.0]), np.array([1.0, 0.0])
    above = np.column_stack([np.linspace(-1, 1, 21), np.full(21, 0.4)])
    assert pass_side(above, a, b, np.zeros(2), 0.2) == "left"
    assert pass_side(-above, a, b, np.zeros(2), 0.2) == "right"
    assert pass_side(above, b, a, np.zeros(2), 0.2) == "right"
    assert pass_side(np.array([[-1.0, 0.0]]), a, b, np.zeros(2), 0.2) is None


def make_record(index, executed, stop=None, reached=(), active=0):
    executed = np.asarray(executed, dtype=float)
    alpha = np.zeros(len(executed) - 1)
    if stop is not None:
        alpha[stop - 1:] = 0.1
    return SegmentRecord(index=index, start_time=float(index), plan=executed.copy(),
                         executed=executed, alpha=alpha, active_via=active,
                         stop_step=stop, stop_time=None if stop is None else index + 0.5,
                         collided_obstacle=None if stop is None else 0,
                         reached_rows=list(reached))


def test_summary_counts():
    via = np.array([[-0.6, 0.0], [0.6, 0.0]])
    around = [[-0.6, 0.0], [-0.3, 0.4], [0.0, 0.4], [0.3, 0.4], [0.6, 0.0]]
    records = [
        make_record(0, [[-0.6, 0.0], [-0.25, 0.0], [-0.25, 0.0]], stop=1),
        make_record(1, [[-0.25, 0.0], [-0.25, 0.0], [-0.25, 0.0]], stop=1),
        make_record(2, around, reached=[4], active=1),
    ]
    records[0].reached_rows = [0]
    summary = summarize(records, via, [OBSTACLE], 0.03, np.array([-0.6, 0.0]),
                        sim_time=60.0, wall_time=1.0, step_duration=0.25)
    assert summary["segments"] == 3
    assert summary["collisions"] == 2 and summary["learning_segments"] == 2
    assert summary["first_collision_time_s"] == 0.5
    assert summary["adaptation_time_s"] == 1.0
    assert summary["via_points_reached"] == 2 and summary["laps"] == 1
    assert summary["throughput_per_min"] == 2.0
    assert summary["detours"] == {"left": 1, "right": 0}
    assert summary["per_obstacle"][0]["collisions"] == 2
    assert summary["per_obstacle"][0]["first_collision_segment"] == 0
    assert summary["last_via_point_time_s"] == 2.0 + 4 * 0.25


def test_skipped_via_points_are_counted_per_via_and_end_the_leg_unscored():
    via = np.array([[-0.6, 0.0], [0.6, 0.0], [0.9, 0.9]])
    around = [[-0.6, 0.0], [-0.3, 0.4], [0.0, 0.4], [0.3, 0.4], [0.6, 0.0]]
    # Via point 1 is skipped at row 2 (after passing above the obstacle);
    # via point 2 is reached at row 4 of the next segment.
    first = make_record(0, around, active=1)
    first.skipped_rows = [2]
    second = make_record(1, [[0.6, 0.0], [0.7, 0.3], [0.8, 0.6], [0.9, 0.8], [0.9, 0.9]],
                         reached=[4], active=2)
    summary = summarize([first, second], via, [OBSTACLE], 0.03, np.array([-0.6, 0.0]),
                        sim_time=60.0, wall_time=1.0, step_duration=0.25)
    assert summary["via_points_skipped"] == 1
    assert summary["via_points_skipped_per_via"] == [0, 1, 0]
    assert summary["via_points_reached"] == 1
    assert summary["detours"] == {"left": 0, "right": 0}
    # Without the skip the same path counts as a detour past the obstacle.
    first.skipped_rows, first.reached_rows = [], [4]
    redo = summarize([first], via, [OBSTACLE], 0.03, np.array([-0.6, 0.0]),
                     sim_time=60.0, wall_time=1.0, step_duration=0.25)
    assert redo["detours"] == {"left": 1, "right": 0} and redo["via_points_skipped"] == 0


def test_planned_stops_count_plans_inside_the_station_margin_that_planned_hits_miss():
    """A plan grazing the obstacle 0.25 from its centre: clear of radius + tool radius
    (0.2 + 0.03), inside radius + tool radius + margin (0.2 + 0.07), where the
    station's safety stop latches."""
    via = np.array([[-0.6, 0.25], [0.6, 0.25]])
    graze = np.column_stack([np.linspace(-0.6, 0.6, 13), np.full(13, 0.25)])
    far = graze + [0.0, 0.3]
    records = [make_record(0, [[-0.6, 0.25], [-0.3, 0.25], [-0.3, 0.25]], stop=1),
               make_record(1, far), make_record(2, graze)]
    kwargs = dict(sim_time=60.0, wall_time=1.0, step_duration=0.25)
    summary = summarize(records, via, [OBSTACLE], 0.03, via[0], stop_clearance=0.07,
                        **kwargs)
    assert summary["planned_hits"] == 0
    assert summary["planned_stops"] == 1 and summary["planned_stops_after_adaptation"] == 1
    assert "planned_stops" not in summarize(records, via, [OBSTACLE], 0.03, via[0], **kwargs)


def test_a_plan_leaving_the_margin_from_a_stop_is_no_planned_stop():
    """After a stop the tool starts inside the margin; moving away (or along at the same
    distance) is free, as the station re-arms at the tool's distance."""
    from srnn_drake.core.metrics import planned_stop
    away = np.array([[-0.26, 0.0], [-0.27, 0.0], [-0.4, 0.0]])
    assert not planned_stop(away, OBSTACLE, 0.07)
    assert planned_stop(away[::-1], OBSTACLE, 0.07)
    assert not planned_stop(away + [-0.2, 0.0], OBSTACLE, 0.07)  # never within 0.07
