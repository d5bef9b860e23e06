"""The scenario timeline: phases from events, their validation, metrics per phase."""

import numpy as np
import pytest

from srnn_drake.core.errors import ConfigError
from srnn_drake.core.geometry import Obstacle
from srnn_drake.core.metrics import SegmentRecord, summarize
from srnn_drake.core.task import TaskState
from srnn_drake.core.timeline import Event, Timeline, restart_loop

SQUARE = [[-0.6, -0.6], [0.6, -0.6], [0.6, 0.6], [-0.6, 0.6]]
SEGMENT, DURATION, TOOL = 0.8, 100.0, 0.03


def timeline(*events: Event, obstacles=None) -> Timeline:
    obstacles = [Obstacle([0.6, 0.0], 0.2)] if obstacles is None else obstacles
    return Timeline.from_events(obstacles, SQUARE, list(events), SEGMENT, DURATION, TOOL)


def test_events_make_phases_at_segment_boundaries_with_stable_indices():
    tl = timeline(Event(time=50.0, remove_obstacle=0),
                  Event(time=10.1, move_obstacle=0, center=[0.0, 0.6], radius=0.1),
                  Event(time=50.0, add_obstacle=Obstacle([0.0, 0.0], 0.15)),
                  Event(time=70.0, resize_obstacle=1, radius=0.05))
    assert tl.change_times == pytest.approx([10.4, 50.4, 70.4])  # next boundary at or after
    assert tl.slots == 2
    moved = tl.at(20.0).obstacles
    assert moved == [Obstacle([0.0, 0.6], 0.1)]
    assert tl.at(50.4).obstacles == [None, Obstacle([0.0, 0.0], 0.15)]
    assert tl.at(50.39).obstacles == moved
    assert tl.at(99.0).present() == [Obstacle([0.0, 0.0], 0.05)]
    assert tl.at(99.0).present_indices() == [1]
    assert tl.at(0.0).obstacles == [Obstacle([0.6, 0.0], 0.2)]  # the input is not changed


def test_replaced_via_points_get_their_own_context_block_and_reuse_a_known_loop():
    five = SQUARE[:2] + [[0.6, 0.0]] + SQUARE[2:]
    tl = timeline(Event(time=8.0, remove_obstacle=0), Event(time=8.0, via_points=five),
                  Event(time=16.0, via_points=SQUARE))
    assert [p.via_offset for p in tl.phases] == [0, 4, 0]
    np.testing.assert_array_equal(tl.all_via_points, np.array(SQUARE + five))
    assert restart_loop(TaskState(3, 7, 1.0, 2), 8.0) == TaskState(0, 7, 8.0, 2)


@pytest.mark.parametrize("event, field", [
    (Event(time=DURATION, remove_obstacle=0), "events[0].time must be in"),
    (Event(time=-1.0, remove_obstacle=0), "events[0].time must be in"),
    (Event(time=99.9, remove_obstacle=0), "after the last segment starts"),
    (Event(time=1.0, remove_obstacle=1), "events[0].remove_obstacle = 1: no obstacle 1"),
    (Event(time=1.0, move_obstacle=0, center=[1.2, 0.0]), "events[0].center = [1.2, 0.0]"),
    (Event(time=1.0, move_obstacle=0), "events[0].center is needed"),
    (Event(time=1.0, resize_obstacle=0, radius=0.0), "events[0].radius must be > 0"),
    (Event(time=1.0, add_obstacle=Obstacle([0.0, 0.0], -1.0)),
     "events[0].add_obstacle.radius must be > 0"),
    (Event(time=1.0, remove_obstacle=0, via_points=SQUARE), "exactly one of"),
    (Event(time=1.0), "exactly one of"),
    (Event(time=1.0, remove_obstacle=0, center=[0.0, 0.0]), "events[0].center goes only"),
    (Event(time=1.0, via_points=[]), "events[0].via_points must hold"),
    (Event(time=1.0, move_obstacle=0, center=[0.6, 0.5]),
     "via_points[2] from t = 1.6 s (after events[0]) = [0.6, 0.6] lies inside obstacles[0]"),
    (Event(time=1.0, via_points=[[0.6, 0.1]]), "lies inside obstacles[0]"),
])
def test_bad_events_are_one_line_errors_naming_the_field(event, field):
    with pytest.raises(ConfigError, match=None) as error:
        timeline(event)
    assert field in str(error.value) and "\n" not in str(error.value)


def test_an_index_removed_earlier_does_not_exist_later():
    with pytest.raises(ConfigError, match=r"events\[1\].move_obstacle = 0: no obstacle 0 at "
                                          r"t = 4 s \(present: \[\]\)"):
        timeline(Event(time=1.0, remove_obstacle=0),
                 Event(time=4.0, move_obstacle=0, center=[0.0, 0.0]))


def test_changes_at_one_time_are_checked_together():
    """Removing an obstacle and putting a via point where it was, at the same time, is fine."""
    tl = timeline(Event(time=4.0, via_points=[[0.6, 0.0], [-0.6, 0.0]]),
                  Event(time=4.0, remove_obstacle=0))
    assert tl.at(4.0).present() == []


def _record(index: int, plan: np.ndarray, stop: bool = False, obstacle=None) -> SegmentRecord:
    return SegmentRecord(index=index, start_time=index * SEGMENT, plan=plan, executed=plan,
                         alpha=np.zeros(len(plan) - 1), active_via=0,
                         stop_step=3 if stop else None,
                         stop_time=index * SEGMENT + 0.1 if stop else None,
                         collided_obstacle=obstacle)


def test_metrics_use_the_obstacles_in_force_at_each_segment():
    """The same plan through (0, 0) is a planned hit only while the obstacle is there."""
    through = np.stack([np.linspace(-0.3, 0.3, 17), np.zeros(17)], axis=1)
    tl = timeline(Event(time=1.6, move_obstacle=0, center=[0.0, 0.0], radius=0.1),
                  Event(time=3.2, remove_obstacle=0), obstacles=[Obstacle([0.0, 0.7], 0.1)])
    records = [_record(i, through, stop=i in (2, 3), obstacle=0 if i in (2, 3) else None)
               for i in range(6)]
    summary = summarize(records, SQUARE, [], TOOL, np.zeros(2), 4.8, 1.0, 0.05, timeline=tl)
    assert summary["planned_hits"] == 2  # segments 2 and 3 only
    assert summary["per_obstacle"][0]["planned_hits"] == 2
    assert summary["per_obstacle"][0]["collisions"] == 2
    assert [p["start_s"] for p in summary["phases"]] == pytest.approx([0.0, 1.6, 3.2])
    assert [p["planned_hits"] for p in summary["phases"]] == [0, 2, 0]
    assert [p["collisions"] for p in summary["phases"]] == [0, 2, 0]
    assert summary["phases"][1]["per_obstacle"][0]["collisions"] == 2
    static = summarize(records, SQUARE, [Obstacle([0.0, 0.0], 0.1)], TOOL, np.zeros(2),
                       4.8, 1.0, 0.05)
    assert static["planned_hits"] == 6 and "phases" not in static
