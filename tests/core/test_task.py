import numpy as np

from srnn_drake.core.task import TaskState, advance

VIA = np.array([[0.0, 0.0], [1.0, 0.0]])


def test_via_points_switch_in_order_and_loop():
    path = np.array([[0.5, 0.0], [0.05, 0.0], [0.5, 0.0], [0.95, 0.0], [0.0, 0.0]])
    state, rows = advance(TaskState(), path, VIA, tolerance=0.1)
    assert rows == [1, 3, 4]
    assert state.active == 1 and state.reached == 3 and state.laps(2) == 1


def test_nothing_reached_outside_tolerance():
    state, rows = advance(TaskState(active=1, reached=4), np.array([[0.85, 0.0]]), VIA, 0.1)
    assert rows == [] and state == TaskState(active=1, reached=4)
