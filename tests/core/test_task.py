import numpy as np
import pytest

from srnn_drake.core.task import TaskState, advance, update_task

VIA = np.array([[0.0, 0.0], [1.0, 0.0]])


def test_via_points_switch_in_order_and_loop():
    path = np.array([[0.5, 0.0], [0.05, 0.0], [0.5, 0.0], [0.95, 0.0], [0.0, 0.0]])
    state, rows = advance(TaskState(), path, VIA, tolerance=0.1)
    assert rows == [1, 3, 4]
    assert state.active == 1 and state.reached == 3 and state.laps(2) == 1


def test_nothing_reached_outside_tolerance():
    state, rows = advance(TaskState(active=1, reached=4), np.array([[0.85, 0.0]]), VIA, 0.1)
    assert rows == [] and state == TaskState(active=1, reached=4)


def test_old_positional_state_keeps_its_defaults():
    state = TaskState(1, 4)
    assert state.activated_at == 0.0 and state.skipped == 0


def test_timeout_skips_the_active_via_point_and_moves_on():
    times = np.arange(5) * 1.0
    far = np.full((5, 2), 0.5)
    far[4] = [1.0, 0.0]  # reaches via point 1 right after skipping 0
    update = update_task(TaskState(), far, VIA, 0.1, times=times, timeout=2.5)
    assert update.skipped_rows == [3] and update.reached_rows == [4]
    assert update.state == TaskState(active=0, reached=1, activated_at=4.0, skipped=1)
    # advance() gives the same state with the keyword arguments.
    state, rows = advance(TaskState(), far, VIA, 0.1, times=times, timeout=2.5)
    assert state == update.state and rows == [4]


def test_timeout_counts_from_activation_and_zero_or_none_never_skips():
    far = np.full((3, 2), 0.5)
    times = np.array([10.0, 11.0, 12.0])
    late = TaskState(activated_at=9.5)
    assert update_task(late, far, VIA, 0.1, times, timeout=2.5).skipped_rows == [2]
    for timeout in (None, 0.0):
        update = update_task(late, far, VIA, 0.1, times, timeout=timeout)
        assert update.skipped_rows == [] and update.state == late
    # Reaching restarts the clock.
    path = np.array([[0.0, 0.0], [0.5, 0.0], [0.5, 0.0]])
    update = update_task(TaskState(), path, VIA, 0.1, times, timeout=2.5)
    assert update.reached_rows == [0] and update.skipped_rows == []
    assert update.state.activated_at == 10.0


def test_a_timeout_needs_times():
    with pytest.raises(ValueError, match="needs the times"):
        update_task(TaskState(), np.zeros((1, 2)), VIA, 0.1, timeout=1.0)


def test_last_reach_moves_only_on_a_reach_not_on_a_skip():
    from srnn_drake.core.task import last_reach

    assert last_reach(0.0, 0.0, [0, 0, 0.0, 0]) == (0.0, 0.0)
    assert last_reach(0.0, 0.0, [1, 1, 2.5, 0]) == (1.0, 2.5)  # reached at 2.5 s
    assert last_reach(1.0, 2.5, [2, 1, 9.0, 1]) == (1.0, 2.5)  # a skip at 9 s is no progress
